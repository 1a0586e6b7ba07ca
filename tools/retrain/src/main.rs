//! `sonnplan-retrain`: the hot-swap retraining tool as its own program. It
//! is `sonnplan retrain` exactly: the arguments and the run are
//! `src/cli/retrain.rs`, included here. Reads new trajectories, trains (from
//! scratch or continuing a checkpoint), reduces, exports a new graph version
//! into the graph directory, announces it, waits for the service's verdict.

use clap::Parser;

#[path = "../../../src/cli/retrain.rs"]
mod retrain;

/// Retrain on new trajectories and hot-swap the graph into the running service.
#[derive(Parser)]
#[command(name = "sonnplan-retrain", version, about)]
#[command(mut_arg("graph_dir", |a| a.help(retrain::RETRAIN_GRAPH_DIR_HELP)))]
struct Cli {
    #[command(flatten)]
    args: retrain::Args,
}

fn main() -> anyhow::Result<()> {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .try_init();
    retrain::run(Cli::parse().args)
}
