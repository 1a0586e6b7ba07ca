//! `latency-client`: N plan requests against a running `sonnplan serve`,
//! closed loop or at a fixed rate; prints p50/p90/p99/p99.9/max of round
//! trip and server compute. It is `sonnplan bench` (the arguments and the
//! run are `src/cli/bench.rs`, included here, over `sonnplan::client::bench`)
//! plus `--write-synthetic-graph`.

use clap::Parser;

#[path = "../../../src/cli/bench.rs"]
mod bench;

#[derive(Parser)]
#[command(name = "latency-client", version, about)]
struct Cli {
    #[command(flatten)]
    bench: bench::Args,
    /// Write a synthetic 6-joint benchmark graph (`.json`, or `.sonn` with tool sweeps) and exit.
    #[arg(long)]
    write_synthetic_graph: Option<std::path::PathBuf>,
    /// Neurons of the synthetic graph.
    #[arg(long, default_value_t = 10_000)]
    neurons: usize,
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    if let Some(p) = &cli.write_synthetic_graph {
        let sonn = p.extension().and_then(|e| e.to_str()) == Some("sonn");
        // Random neurons, each joined to its 8 nearest neighbours: in [-3, 3]^6
        // for JSON; for `.sonn`, within ±0.4 rad of the UR3's upright pose
        // (clear of the table), with the UR3's tool-sweep bounds per edge.
        let (lo, hi) = if sonn { (-0.4, 0.4) } else { (-3.0, 3.0) };
        let g = sonnplan::client::bench::synthetic_graph(cli.neurons, 6, 8, lo, hi, cli.bench.seed);
        if sonn {
            use sonnplan::graph::file::GraphMeta;
            use sonnplan::plan::export::{write_graph, WriteOptions};
            let h = std::f64::consts::FRAC_PI_2;
            let up = [0.0, -h, 0.0, -h, 0.0, 0.0];
            let w: Vec<f64> = g
                .weights()
                .iter()
                .enumerate()
                .map(|(i, x)| x + up[i % 6])
                .collect();
            let g = sonnplan::graph::Graph::new(6, w, g.edges().to_vec())?;
            let meta = GraphMeta {
                model_kind: "synthetic".into(),
                graph_version: 1,
                ..Default::default()
            };
            write_graph(
                p,
                &g,
                &meta,
                &sonnplan::robot::Robot::ur3(),
                &WriteOptions::default(),
            )?;
        } else {
            std::fs::write(p, serde_json::to_vec(&g)?)?;
        }
        println!(
            "wrote {} ({} neurons, {} edges)",
            p.display(),
            g.n_neurons(),
            g.n_edges()
        );
        return Ok(());
    }
    bench::run(cli.bench)
}
