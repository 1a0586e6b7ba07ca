//! `sonnplan fk`.

/// Arguments of `sonnplan fk`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `sonnplan fk`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`sonnplan fk` is not built yet in this version")
}
