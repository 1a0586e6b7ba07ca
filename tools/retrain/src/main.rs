//! `sonnplan-retrain`: the hot-swap retraining tool as its own program (the
//! same code as `sonnplan retrain`). Reads new trajectories, trains (from
//! scratch or continuing a checkpoint), reduces, exports a new graph version
//! into the graph directory, announces it, waits for the service's verdict.

use clap::Parser;
use sonnplan::service::publish::Outcome;
use sonnplan::service::retrain::{run, RetrainArgs};

/// Retrain on new trajectories and hot-swap the graph into the running service.
#[derive(Parser)]
#[command(name = "sonnplan-retrain", version, about)]
struct Cli {
    #[command(flatten)]
    args: RetrainArgs,
}

fn main() -> anyhow::Result<()> {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
    let cli = Cli::parse();
    let r = run(&cli.args)?;
    if cli.args.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!("{}", r.summary());
    }
    match &r.result {
        Outcome::Refused { code, reason } => anyhow::bail!("refused ({code}): {reason}"),
        Outcome::Timeout { .. } => {
            anyhow::bail!("the service did not take version {} in time", r.version)
        }
        _ => Ok(()),
    }
}
