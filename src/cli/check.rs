//! `sonnplan check`.

/// Arguments of `sonnplan check`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `sonnplan check`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`sonnplan check` is not built yet in this version")
}
