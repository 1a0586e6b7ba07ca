//! `sonnplan bench`.

/// Arguments of `sonnplan bench`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `sonnplan bench`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`sonnplan bench` is not built yet in this version")
}
