//! `sonnplan train`.

/// Arguments of `sonnplan train`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `sonnplan train`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`sonnplan train` is not built yet in this version")
}
