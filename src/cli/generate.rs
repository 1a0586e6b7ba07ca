//! `sonnplan generate`.

/// Arguments of `sonnplan generate`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `sonnplan generate`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`sonnplan generate` is not built yet in this version")
}
