//! `latency-client`: N plan requests against a running `sonnplan serve`,
//! closed loop or at a fixed rate; prints p50/p90/p99/p99.9/max of round
//! trip and server compute. A thin binary over `sonnplan::service::bench`
//! (the same code as `sonnplan bench`).

use clap::Parser;
use sonnplan::service::bench::{run_args, BenchArgs};

#[derive(Parser)]
#[command(name = "latency-client", version, about)]
struct Cli {
    #[command(flatten)]
    bench: BenchArgs,
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    let r = run_args(&cli.bench)?;
    if cli.bench.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!("{}", r.summary());
    }
    Ok(())
}
