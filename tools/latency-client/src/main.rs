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
    /// Write a synthetic 6-joint benchmark graph (JSON) to this file and exit.
    #[arg(long)]
    write_synthetic_graph: Option<std::path::PathBuf>,
    /// Neurons of the synthetic graph.
    #[arg(long, default_value_t = 10_000)]
    neurons: usize,
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    if let Some(p) = &cli.write_synthetic_graph {
        // Random neurons in [-3, 3]^6, each joined to its 8 nearest neighbours.
        let g =
            sonnplan::service::bench::synthetic_graph(cli.neurons, 6, 8, -3.0, 3.0, cli.bench.seed);
        std::fs::write(p, serde_json::to_vec(&g)?)?;
        println!(
            "wrote {} ({} neurons, {} edges)",
            p.display(),
            g.n_neurons(),
            g.n_edges()
        );
        return Ok(());
    }
    let r = run_args(&cli.bench)?;
    if cli.bench.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!("{}", r.summary());
    }
    Ok(())
}
