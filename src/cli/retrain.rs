//! `sonnplan retrain`: train on new trajectories, publish the graph, wait for
//! the service to take it (the same program as `tools/retrain`).

use sonnplan::service::publish::Outcome;
use sonnplan::service::retrain::{run as retrain, RetrainArgs};

/// Arguments of `sonnplan retrain`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    retrain: RetrainArgs,
}

/// Runs `sonnplan retrain`.
pub fn run(args: Args) -> anyhow::Result<()> {
    super::status::init_tracing();
    let r = retrain(&args.retrain)?;
    if args.retrain.json {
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
