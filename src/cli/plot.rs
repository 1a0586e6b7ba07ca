//! `sonnplan plot data|network|path`.

/// What to draw.
#[derive(clap::Subcommand)]
pub enum Command {
    /// Training data: 3-D scatter of three joints, and tool paths over table and barrier.
    Data(DataArgs),
}

/// Arguments of `sonnplan plot data`.
#[derive(clap::Args)]
pub struct DataArgs {}

/// Runs `sonnplan plot ...`.
pub fn run(cmd: Command) -> anyhow::Result<()> {
    match cmd {
        Command::Data(_) => anyhow::bail!("`sonnplan plot data` is not built yet in this version"),
    }
}
