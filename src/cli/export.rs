//! `sonnplan export`: a trained checkpoint → a memory-mappable `.sonn` graph file.

use std::path::PathBuf;

use anyhow::Context;
use sonnplan::graph::file::{fingerprint, provenance_name};
use sonnplan::plan::export::{write_graph, WriteOptions};
use sonnplan::robot::Robot;
use sonnplan::sonn::checkpoint::Checkpoint;

/// Arguments of `sonnplan export`.
#[derive(clap::Args)]
pub struct Args {
    /// Checkpoint written by `sonnplan train`.
    #[arg(long)]
    pub model_file: PathBuf,
    /// The `.sonn` file to publish (written atomically, replacing an older one).
    #[arg(long)]
    pub out: PathBuf,
    /// Apply connection reduction (SPEC §11) before export.
    #[arg(long)]
    pub reduce: bool,
    /// Reduction threshold in degrees (Chebyshev edge length).
    #[arg(long, default_value_t = 10.0)]
    pub threshold_deg: f64,
    /// Graph version number stored in the file (the trainer's counter).
    #[arg(long, default_value_t = 1)]
    pub version: u64,
    /// File permissions, octal (default: owner read/write only).
    #[arg(long, default_value = "600", value_parser = parse_mode)]
    pub mode: u32,
    /// Robot URDF (default: the built-in UR3).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Tip frame of the URDF chain.
    #[arg(long, default_value = "tool0")]
    pub tip: String,
}

fn parse_mode(s: &str) -> Result<u32, String> {
    u32::from_str_radix(s, 8)
        .ok()
        .filter(|m| *m <= 0o777)
        .ok_or_else(|| format!("`{s}` is not an octal permission mode like 600"))
}

/// Runs `sonnplan export`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let ck = Checkpoint::load(&args.model_file, None)
        .with_context(|| format!("loading checkpoint {}", args.model_file.display()))?;
    // Names the checkpoint by content, so it can be found again on any machine.
    let ck_digest: String = fingerprint(
        &std::fs::read(&args.model_file)
            .with_context(|| format!("reading checkpoint {}", args.model_file.display()))?,
    )
    .iter()
    .map(|b| format!("{b:02x}"))
    .collect();
    let robot = match &args.urdf {
        Some(p) => Robot::from_urdf_file(p, &args.tip)
            .with_context(|| format!("loading robot {}", p.display()))?,
        None => Robot::ur3(),
    };
    let mut graph = ck.model.model().graph();
    let before = graph.n_edges();
    if args.reduce {
        let (g, rep) = sonnplan::plan::reduction::reduce(&graph, args.threshold_deg.to_radians());
        println!(
            "reduced: {} → {} edges ({} of {} long edges removed)",
            before,
            g.n_edges(),
            rep.removed,
            rep.candidates
        );
        graph = g;
    }
    let meta = ck.model.graph_meta(
        robot.name(),
        ck.data_digest,
        args.version,
        args.reduce,
        serde_json::json!({
            "train": { "runs": ck.train.runs, "interpolate": ck.train.interpolate, "seed": ck.train.seed },
            "data_digest_u64": format!("{:016x}", ck.data_digest),
            "reduction_threshold_deg": if args.reduce { Some(args.threshold_deg) } else { None },
            "checkpoint": provenance_name(&args.model_file),
            "checkpoint_digest": ck_digest,
        }),
    );
    let opts = WriteOptions {
        mode: args.mode,
        ..WriteOptions::default()
    };
    let rep = write_graph(&args.out, &graph, &meta, &robot, &opts)
        .with_context(|| format!("writing {}", args.out.display()))?;
    println!(
        "wrote {} ({} bytes, mode {:o}): {} {} neurons, {} edges, graph version {}, max sweep radius {:.4} m, in {:.1} ms (labels {:.1} ms)",
        rep.path.display(),
        rep.bytes,
        args.mode,
        ck.kind,
        rep.n_neurons,
        rep.n_edges,
        args.version,
        rep.max_sweep_radius,
        rep.elapsed.as_secs_f64() * 1e3,
        rep.labels_elapsed.as_secs_f64() * 1e3
    );
    Ok(())
}
