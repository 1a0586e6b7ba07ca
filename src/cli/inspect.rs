//! `sonnplan inspect`.

/// Arguments of `sonnplan inspect`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `sonnplan inspect`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`sonnplan inspect` is not built yet in this version")
}
