//! `sonnplan status`.

/// Arguments of `sonnplan status`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `sonnplan status`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`sonnplan status` is not built yet in this version")
}
