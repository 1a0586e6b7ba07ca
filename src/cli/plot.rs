//! `sonnplan plot data|network|path`.

/// What to draw.
#[derive(clap::Subcommand)]
pub enum Command {
    /// Training data: 3-D scatter of three joints, and tool paths over table and barrier.
    Data(DataArgs),
    /// A trained network over three joints: neurons red, edges grey, samples blue.
    Network(super::plot_network::NetworkArgs),
    /// The tool's Cartesian path for one planned query, with table and barrier.
    Path(super::plot_network::PathArgs),
}

/// Arguments of `sonnplan plot data`.
#[derive(clap::Args)]
pub struct DataArgs {}

/// Runs `sonnplan plot ...`.
pub fn run(cmd: Command) -> anyhow::Result<()> {
    match cmd {
        Command::Data(_) => anyhow::bail!("`sonnplan plot data` is not built yet in this version"),
        Command::Network(a) => super::plot_network::network(a),
        Command::Path(a) => super::plot_network::path(a),
    }
}
