//! `sonnplan publish`.

/// Arguments of `sonnplan publish`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `sonnplan publish`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`sonnplan publish` is not built yet in this version")
}
