//! `sonnplan bench`.

use sonnplan::service::bench::{run_args, BenchArgs};

/// Arguments of `sonnplan bench`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    bench: BenchArgs,
}

/// Runs `sonnplan bench`.
pub fn run(args: Args) -> anyhow::Result<()> {
    super::status::init_tracing();
    let r = run_args(&args.bench)?;
    if args.bench.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!("{}", r.summary());
    }
    if let Some(why) = r.failure() {
        anyhow::bail!(why);
    }
    Ok(())
}
