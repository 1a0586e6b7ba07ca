//! `sonnplan retrain`.

/// Arguments of `sonnplan retrain`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `sonnplan retrain`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`sonnplan retrain` is not built yet in this version")
}
