//! `sonnplan export`.

/// Arguments of `sonnplan export`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `sonnplan export`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`sonnplan export` is not built yet in this version")
}
