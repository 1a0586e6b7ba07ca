//! `sonnplan eval`.

/// Arguments of `sonnplan eval`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `sonnplan eval`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`sonnplan eval` is not built yet in this version")
}
