//! `sonnplan serve`.

/// Arguments of `sonnplan serve`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `sonnplan serve`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`sonnplan serve` is not built yet in this version")
}
