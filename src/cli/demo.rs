//! `sonnplan demo`.

/// Arguments of `sonnplan demo`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `sonnplan demo`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`sonnplan demo` is not built yet in this version")
}
