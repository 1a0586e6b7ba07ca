//! `sonnplan retrain`: train on new trajectories, publish the graph, wait for
//! the service to take it, over `sonnplan::client::retrain`. `tools/retrain`
//! is this file too (it includes it by path), so it names only `sonnplan`,
//! `clap`, `anyhow` and `serde_json`; [`Target`] is also `sonnplan publish`'s.

use std::path::PathBuf;
use std::time::Duration;

use sonnplan::client::publish;
use sonnplan::client::retrain::{self, RetrainOptions};
use sonnplan::sonn::ModelKind;

/// What `--graph-dir` means for `retrain` (the shared [`Target`] says it in
/// `publish`'s words).
pub const RETRAIN_GRAPH_DIR_HELP: &str = "Graph directory the retrained graph is written into as \
graph-v<version>.sonn, the one the service watches (default: `[swap] graph_dir` of --config)";

/// Where to publish and which service to tell (`sonnplan publish` and `retrain`).
#[derive(Debug, Clone, clap::Args)]
pub struct Target {
    /// Graph directory (default: `[swap] graph_dir` of --config; for
    /// `publish`, else the file's directory).
    #[arg(long)]
    pub graph_dir: Option<PathBuf>,
    /// Service settings (prefix, iceoryx2 config, graph directory).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override the service-name prefix (default: `prefix` of --config, else `sonnplan/`).
    #[arg(long)]
    pub prefix: Option<String>,
}

impl From<Target> for publish::Target {
    fn from(t: Target) -> Self {
        publish::Target {
            graph_dir: t.graph_dir,
            config: t.config,
            prefix: t.prefix,
        }
    }
}

/// Arguments of `sonnplan retrain` and `sonnplan-retrain`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// New training trajectories (CSV, radians).
    #[arg(long)]
    pub data: PathBuf,
    /// More trajectories to train on with --data (repeatable), e.g. the
    /// service's bridged-path log `<graph dir>/bridged.csv` (`bridge_log`).
    #[arg(long)]
    pub also_data: Vec<PathBuf>,
    /// Model type to train from scratch (ignored with --resume).
    #[arg(long, default_value = "gng")]
    pub model: ModelKind,
    /// Preset TOML (default: the model's paper preset).
    #[arg(long)]
    pub preset: Option<PathBuf>,
    /// Continue training this checkpoint on the new data instead of starting afresh.
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// Save the trained checkpoint here (to continue from next time).
    #[arg(long)]
    pub checkpoint_out: Option<PathBuf>,
    /// Runs over the new data (default: the preset's / checkpoint's).
    #[arg(long)]
    pub runs: Option<u32>,
    /// Seed of a fresh model (default: the preset's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Skip connection reduction.
    #[arg(long)]
    pub no_reduce: bool,
    /// Reduction threshold (degrees, Chebyshev edge length).
    #[arg(long, default_value_t = 10.0)]
    pub threshold_deg: f64,
    #[command(flatten)]
    pub target: Target,
    /// Robot URDF (default: the built-in UR3).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Tip frame of the URDF chain.
    #[arg(long, default_value = "tool0")]
    pub tip: String,
    /// How long to wait for the service's verdict (ms).
    #[arg(long, default_value_t = 30_000)]
    pub wait_ms: u64,
    /// Print exactly one JSON object.
    #[arg(long)]
    pub json: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs the retraining, prints its report (`--json`: one JSON object), and
/// fails when the service refused the graph or did not take it in time.
pub fn run(a: Args) -> anyhow::Result<()> {
    let opts = RetrainOptions {
        data: a.data,
        also_data: a.also_data,
        model: a.model,
        preset: a.preset,
        resume: a.resume,
        checkpoint_out: a.checkpoint_out,
        runs: a.runs,
        seed: a.seed,
        reduce: !a.no_reduce,
        threshold_deg: a.threshold_deg,
        target: a.target.into(),
        urdf: a.urdf,
        tip: a.tip,
        wait: Duration::from_millis(a.wait_ms),
        progress: !a.quiet && !a.json,
    };
    let r = retrain::run(&opts)?;
    if a.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!("{}", r.summary());
    }
    Ok(r.result.verdict(r.version)?)
}
