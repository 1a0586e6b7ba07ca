//! `sonnplan eval`: quality and path measures of a trained network, as JSON.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use serde_json::json;

use sonnplan::data::read_csv;
use sonnplan::metrics::{c_measure, path_metrics, quantization_error, topographic_error, Query};
use sonnplan::plan::reduction::{reduce, DEFAULT_THRESHOLD};
use sonnplan::plan::{BiWavefront, IndexedGraph, Wavefront};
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
    /// Number of start/goal queries (first sample of one trajectory → last of another).
    #[arg(long, default_value_t = 200)]
    pub queries: usize,
    /// Seed of the query set.
    #[arg(long, default_value_t = 7)]
    pub query_seed: u64,
    /// Snap limit for start/goal (radians).
    #[arg(long, default_value_t = sonnplan::plan::wavefront::DEFAULT_MAX_SNAP)]
    pub max_snap: f64,
    /// Skip the C-measure (it costs one BFS per neuron).
    #[arg(long)]
    pub no_cm: bool,
    /// Print one compact JSON line (default: pretty JSON).
    #[arg(long)]
    pub json: bool,
}

/// Runs `sonnplan eval`.
pub fn run(a: Args) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let ck = Checkpoint::load(&a.model_file, None)?;
    let data = read_csv(&a.data, None).with_context(|| format!("reading {}", a.data.display()))?;
    ck.check_data(&data)?;
    let m = ck.model.model();
    let g = m.graph();
    let (red, rep) = reduce(&g, DEFAULT_THRESHOLD);
    let qe = quantization_error(&g, &data);
    let te = topographic_error(&g, &data);
    let cm = (!a.no_cm).then(|| c_measure(&g));
    let cm_red = (!a.no_cm).then(|| c_measure(&red));
    let queries = Query::from_trajectories(&data, a.queries, a.query_seed);
    let ig_red = IndexedGraph::new(red.clone());
    let ig = IndexedGraph::new(g.clone());
    let mut wf = Wavefront::new(g.n_neurons()).with_max_snap(a.max_snap);
    let paths = path_metrics(&ig_red, &queries, &mut wf);
    let paths_unreduced = path_metrics(&ig, &queries, &mut wf);
    // The bidirectional planner on the reduced graph: same paths, timed.
    let (bidir_same, bidir_us) = {
        let mut bi = BiWavefront::new(g.n_neurons()).with_max_snap(a.max_snap);
        let (mut p1, mut p2) = (Vec::new(), Vec::new());
        let mut same = 0usize;
        let mut t_ref = Vec::new();
        let mut t_bi = Vec::new();
        for q in &queries {
            let t0 = Instant::now();
            let r1 = wf.plan(&ig_red, &q.start, &q.goal, &[], &mut p1).is_ok();
            t_ref.push(t0.elapsed().as_secs_f64() * 1e6);
            let t0 = Instant::now();
            let r2 = bi.plan(&ig_red, &q.start, &q.goal, &[], &mut p2).is_ok();
            t_bi.push(t0.elapsed().as_secs_f64() * 1e6);
            same += usize::from(r1 == r2 && (!r1 || p1 == p2));
        }
        t_bi.sort_by(f64::total_cmp);
        t_ref.sort_by(f64::total_cmp);
        let med = |v: &[f64]| {
            if v.is_empty() {
                f64::NAN
            } else {
                v[v.len() / 2]
            }
        };
        (same, (med(&t_ref), med(&t_bi)))
    };
    let comps = sonnplan::metrics::components(&g.csr()).1;
    let out = json!({
        "model": m.kind().name(),
        "steps": m.steps(),
        "same_data_as_training": ck.data_digest == data.digest(),
        "train": { "runs": ck.train.runs, "interpolate": ck.train.interpolate, "seed": ck.train.seed },
        "neurons": g.n_neurons(),
        "deleted_neurons": m.deleted_neurons(),
        "edges": g.n_edges(),
        "edges_reduced": red.n_edges(),
        "reduction": {
            "threshold_deg": DEFAULT_THRESHOLD.to_degrees(),
            "candidates": rep.candidates,
            "removed": rep.removed,
            "remaining_long": rep.remaining_long.len(),
            "remaining_are_bridges": rep.remaining_are_bridges,
        },
        "qe": qe,
        "te": te,
        "cm": cm.map(|c| c.cm),
        "cm_reduced": cm_red.map(|c| c.cm),
        "components": comps,
        "unreachable_pairs": cm.map(|c| c.unreachable_pairs),
        "paths": paths,
        "paths_unreduced": paths_unreduced,
        "bidirectional": {
            "same_paths": bidir_same,
            "queries": queries.len(),
            "reference_us_median": bidir_us.0,
            "bidirectional_us_median": bidir_us.1,
        },
        "eval_seconds": t0.elapsed().as_secs_f64(),
    });
    if a.json {
        println!("{out}");
    } else {
        println!("{}", serde_json::to_string_pretty(&out)?);
    }
    Ok(())
}
