//! `sonnplan eval`: quality and path measures of a trained network, as JSON.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use serde_json::json;

use sonnplan::data::read_csv;
use sonnplan::metrics::{evaluate_model, EvalOptions};
use sonnplan::sonn::checkpoint::Checkpoint;

/// Arguments of `sonnplan eval`.
#[derive(clap::Args)]
pub struct Args {
    /// Checkpoint written by `sonnplan train`.
    #[arg(long)]
    pub model_file: PathBuf,
    /// Trajectories to measure QE/TE on and to draw queries from (CSV).
    #[arg(long)]
    pub data: PathBuf,
    #[command(flatten)]
    pub measures: Measures,
    /// Print one compact JSON line (default: pretty JSON).
    #[arg(long)]
    pub json: bool,
}

/// The path-measure options `eval` and `study` share.
#[derive(clap::Args)]
pub struct Measures {
    /// Number of start/goal queries (first sample of one trajectory → last of another).
    #[arg(long, default_value_t = 200)]
    pub queries: usize,
    /// Seed of the query set.
    #[arg(long, default_value_t = 7)]
    pub query_seed: u64,
    /// Snap distance for start/goal (radians; default: the service's).
    #[arg(long, default_value_t = sonnplan::plan::planner::SNAP_DISTANCE as f64)]
    pub max_snap: f64,
    /// Skip the C-measure (it costs one BFS per neuron of every graph).
    #[arg(long)]
    pub no_cm: bool,
}

impl Measures {
    /// The library's options for these flags.
    pub fn options(&self) -> EvalOptions {
        EvalOptions {
            queries: self.queries,
            query_seed: self.query_seed,
            max_snap: self.max_snap,
            cm: !self.no_cm,
        }
    }
}

/// Runs `sonnplan eval`.
pub fn run(a: Args) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let ck = Checkpoint::load(&a.model_file, None)?;
    let data = read_csv(&a.data, None).with_context(|| format!("reading {}", a.data.display()))?;
    ck.check_data(&data)?;
    let m = ck.model.model();
    let opts = a.measures.options();
    let e = evaluate_model(m, &data, &opts);
    // Keys as before the evaluation moved into the library (tests and scripts read them).
    let out = json!({
        "model": m.kind().name(),
        "steps": m.steps(),
        "same_data_as_training": ck.data_digest == data.digest(),
        "train": { "runs": ck.train.runs, "interpolate": ck.train.interpolate, "seed": ck.train.seed },
        "neurons": e.neurons,
        "deleted_neurons": m.deleted_neurons(),
        "edges": e.edges,
        "no_edges_reason": m.no_edges_reason(),
        "edges_reduced": e.edges_reduced,
        "reduction": e.reduction,
        "qe": e.qe,
        "te": e.te,
        "cm": e.cm,
        "cm_reduced": e.cm_reduced,
        "components": e.components,
        "unreachable_pairs": e.unreachable_pairs,
        "paths": e.paths,
        "paths_unreduced": e.paths_unreduced,
        "eval_seconds": t0.elapsed().as_secs_f64(),
    });
    if a.json {
        println!("{out}");
    } else {
        print_summary(m.kind().name(), &e, t0.elapsed().as_secs_f64());
    }
    Ok(())
}

/// The figures a reader needs first, with units and which way is good;
/// `--json` has every figure.
fn print_summary(model: &str, e: &sonnplan::metrics::Evaluation, secs: f64) {
    let edges = match e.edges_reduced {
        Some(r) => format!("{} edges, {r} after the 10° connection reduction", e.edges),
        None => format!("{} edges (lattice: not reduced)", e.edges),
    };
    println!("{model}: {} neurons, {edges}", e.neurons);
    println!(
        "  QE  {} rad   mean joint-space distance of a sample to its nearest neuron (lower is better)",
        fmt_qe(e.qe)
    );
    println!(
        "  TE  {:.4}       share of samples whose two nearest neurons share no edge (lower is better)",
        e.te
    );
    if let Some(cm) = e.cm {
        let red = e
            .cm_reduced
            .map(|c| format!(", reduced graph {c:.2}"))
            .unwrap_or_default();
        println!(
            "  CM  {cm:.2}         C-measure: mean weight distance × hops over neuron pairs{red} (compare models on the same data)"
        );
    }
    let p = &e.paths;
    println!(
        "  paths on the served (reduced) graph, {} seeded queries: {:.1} % found; median {:.0} neurons, {:.2} rad, \
largest step {:.1}° (worst {:.1}°), {:.2}× the straight line, {:.1} µs to plan",
        p.queries,
        p.success_rate * 100.0,
        p.resolution_median,
        p.length_median,
        p.max_jump_deg_median,
        p.max_jump_deg_max,
        p.detour_median,
        p.plan_us_median
    );
    println!(
        "  {} connected component{} ({secs:.1} s; --json prints every figure)",
        e.components,
        if e.components == 1 { "" } else { "s" }
    );
}

/// QE printed the same way by `train` (its estimate) and `eval`.
pub fn fmt_qe(qe: f64) -> String {
    format!("{qe:.4}")
}
