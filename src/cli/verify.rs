//! `sonnplan verify`.

/// Arguments of `sonnplan verify`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `sonnplan verify`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`sonnplan verify` is not built yet in this version")
}
