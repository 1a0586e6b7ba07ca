//! Retraining (`sonnplan retrain`, `tools/retrain`): read new trajectories,
//! train (from scratch or continuing a checkpoint), reduce, export a new
//! graph version into the graph directory, announce it, wait for the service
//! to take or refuse it, and report. The command-line arguments are
//! `src/cli/retrain.rs`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::Serialize;
use thiserror::Error;

use super::publish::{
    describe, next_version, versioned_path, Announcer, Outcome, PublishError, Target,
};
use crate::data::{read_csv, CsvError};
use crate::graph::file::{provenance_name, WriteError};
use crate::plan::export::{write_graph, WriteOptions};
use crate::plan::reduction::reduce;
use crate::robot::Robot;
use crate::sonn::checkpoint::{AnyModel, BuildError, Checkpoint, CheckpointError};
use crate::sonn::preset::{Preset, PresetError};
use crate::sonn::trainer::{interpolate, train, TrainError, TrainOptions};
use crate::sonn::{Init, ModelKind};

/// What a retraining run does ([`run`]).
#[derive(Debug, Clone)]
pub struct RetrainOptions {
    /// New training trajectories (CSV, radians).
    pub data: PathBuf,
    /// More trajectories appended to `data` (e.g. the service's bridged-path
    /// log, `bridged.csv` in the graph directory).
    pub also_data: Vec<PathBuf>,
    /// Model type of a fresh model (not used when resuming).
    pub model: ModelKind,
    /// Preset TOML; `None` = the model's paper preset.
    pub preset: Option<PathBuf>,
    /// A checkpoint to continue on the new data instead of starting afresh.
    pub resume: Option<PathBuf>,
    /// Where to save the trained checkpoint, if anywhere.
    pub checkpoint_out: Option<PathBuf>,
    /// Runs over the new data; `None` = the preset's / checkpoint's.
    pub runs: Option<u32>,
    /// Seed of a fresh model; `None` = the preset's.
    pub seed: Option<u64>,
    /// Whether to apply connection reduction before publishing.
    pub reduce: bool,
    /// Reduction threshold (degrees, Chebyshev edge length).
    pub threshold_deg: f64,
    /// Where to publish, and which service to announce to.
    pub target: Target,
    /// Robot URDF; `None` = the built-in UR3.
    pub urdf: Option<PathBuf>,
    /// Tip frame of the URDF chain.
    pub tip: String,
    /// How long to wait for the service's verdict.
    pub wait: Duration,
    /// Whether to show a progress bar while training.
    pub progress: bool,
}

/// Why retraining failed.
#[derive(Debug, Error)]
pub enum RetrainError {
    /// The service config is unusable.
    #[error(transparent)]
    Config(#[from] crate::service::config::ConfigError),
    /// No graph directory was given.
    #[error(
        "no graph directory: give --graph-dir or set `[swap] graph_dir` in the service config"
    )]
    NoGraphDir,
    /// The trajectories cannot be read.
    #[error(transparent)]
    Csv(#[from] CsvError),
    /// The robot model cannot be loaded.
    #[error("robot: {0}")]
    Robot(#[source] crate::robot::RobotError),
    /// The preset cannot be used.
    #[error(transparent)]
    Preset(#[from] PresetError),
    /// The model cannot be built.
    #[error(transparent)]
    Build(#[from] BuildError),
    /// The checkpoint cannot be read or written.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// Training failed.
    #[error(transparent)]
    Train(#[from] TrainError),
    /// The graph file cannot be written.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// The graph directory cannot be listed, or announcing failed.
    #[error(transparent)]
    Publish(#[from] PublishError),
    /// The graph directory cannot be listed.
    #[error(transparent)]
    Dir(#[from] crate::service::swap::SwapError),
    /// An `--also-data` file has another joint count than `--data`.
    #[error(
        "{path}: {found} joints, but --data has {expected}; give trajectories of the same robot"
    )]
    AlsoDataDof {
        /// The file.
        path: PathBuf,
        /// Joints in `--data`.
        expected: usize,
        /// Joints in the file.
        found: usize,
    },
    /// An `--also-data` trajectory cannot be added.
    #[error("{path}: {source}")]
    AlsoData {
        /// The file.
        path: PathBuf,
        /// Why.
        source: crate::data::DatasetError,
    },
}

/// What a retraining run did (`--json` prints exactly this).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RetrainReport {
    /// Trajectories read.
    pub trajectories: usize,
    /// Samples read.
    pub samples: usize,
    /// Model kind.
    pub model: String,
    /// The checkpoint continued from, if any.
    pub resumed_from: Option<String>,
    /// Global step counter at the end.
    pub steps: u64,
    /// Neurons.
    pub neurons: usize,
    /// Edges before reduction.
    pub edges_trained: usize,
    /// Edges in the published graph.
    pub edges_published: usize,
    /// Training time (s).
    pub train_s: f64,
    /// Reduction + export time (ms).
    pub export_ms: f64,
    /// The published version.
    pub version: u64,
    /// The published file.
    pub path: String,
    /// The checkpoint written, if any.
    pub checkpoint: Option<String>,
    /// The service's verdict.
    pub result: Outcome,
}

impl RetrainReport {
    /// A readable summary.
    pub fn summary(&self) -> String {
        let verdict = self
            .result
            .sentence(Path::new(&self.path).parent().unwrap_or(Path::new(".")));
        format!(
            "trained {} on {} trajectories ({} samples){} in {:.2} s: {} neurons, {} → {} edges\npublished version {} as {} ({:.1} ms to reduce and export)\n{verdict}",
            self.model,
            self.trajectories,
            self.samples,
            self.resumed_from
                .as_ref()
                .map(|p| format!(", continuing {p}"))
                .unwrap_or_default(),
            self.train_s,
            self.neurons,
            self.edges_trained,
            self.edges_published,
            self.version,
            self.path,
            self.export_ms,
        )
    }
}

/// Runs one retraining: train, reduce, export, publish, wait.
pub fn run(a: &RetrainOptions) -> Result<RetrainReport, RetrainError> {
    let cfg = a.target.config()?;
    let dir = a.target.graph_dir(&cfg).ok_or(RetrainError::NoGraphDir)?;
    let robot = match &a.urdf {
        Some(p) => Robot::from_urdf_file(p, &a.tip).map_err(RetrainError::Robot)?,
        None => Robot::ur3(),
    };
    let mut data = read_csv(&a.data, Some(&robot))?;
    for p in &a.also_data {
        let more = read_csv(p, Some(&robot))?;
        if more.dof() != data.dof() {
            return Err(RetrainError::AlsoDataDof {
                path: p.clone(),
                expected: data.dof(),
                found: more.dof(),
            });
        }
        for t in 0..more.n_trajectories() {
            data.push_trajectory(more.trajectory(t))
                .map_err(|source| RetrainError::AlsoData {
                    path: p.clone(),
                    source,
                })?;
        }
    }
    let began = Instant::now();
    let (mut model, mut tcfg, resumed_from) = match &a.resume {
        Some(p) => {
            let ck = Checkpoint::load(p, None)?;
            ck.check_data(&data)?;
            (ck.model, ck.train, Some(p.display().to_string()))
        }
        None => {
            let preset = Preset::resolve(a.model, a.preset.as_deref())?;
            let mut t = preset.train.clone();
            if let Some(s) = a.seed {
                t.seed = s;
            }
            let training = interpolate(&data, t.interpolate);
            let init = Init {
                data: &training,
                total_steps: a.runs.unwrap_or(t.runs) as u64 * training.n_samples() as u64,
                seed: t.seed,
            };
            (AnyModel::build(a.model, &preset.params, &init)?, t, None)
        }
    };
    if let Some(r) = a.runs {
        tcfg.runs = r;
    }
    let training = interpolate(&data, tcfg.interpolate);
    let n = training.n_samples() as u64;
    // Continuing: `runs` more runs over the new data after the model's own
    // step counter (the trainer indexes samples by the global step).
    let start = model.model().steps();
    let runs_total = (start.div_ceil(n.max(1)) + tcfg.runs as u64).min(u32::MAX as u64) as u32;
    let opts = TrainOptions {
        stop_at: Some(start + tcfg.runs as u64 * n),
        progress: a.progress,
    };
    train(model.model_mut(), &training, runs_total, &opts)?;
    let train_s = began.elapsed().as_secs_f64();
    let checkpoint = match &a.checkpoint_out {
        Some(p) => {
            Checkpoint {
                kind: model.kind(),
                data_digest: data.digest(),
                dof: data.dof(),
                train: tcfg.clone(),
                model: model.clone(),
            }
            .save(p)?;
            Some(p.display().to_string())
        }
        None => None,
    };

    let t_export = Instant::now();
    let m = model.model();
    let trained = m.graph();
    let edges_trained = trained.n_edges();
    let graph = if a.reduce {
        reduce(&trained, a.threshold_deg.to_radians()).0
    } else {
        trained
    };
    // The version must be newer than every file here and than what the service serves.
    let mut ann = Announcer::new(a.target.prefix(&cfg), cfg.iceoryx2_config_path())?;
    let active = ann.active_version().unwrap_or(0);
    let version = next_version(&dir, active.saturating_add(1))?;
    let meta = model.graph_meta(
        robot.name(),
        data.digest(),
        version,
        a.reduce,
        serde_json::json!({
            "data": provenance_name(&a.data),
            "resumed_from": a.resume.as_deref().map(provenance_name),
        }),
    );
    let path = versioned_path(&dir, version);
    write_graph(&path, &graph, &meta, &robot, &WriteOptions::default())?;
    let export_ms = t_export.elapsed().as_secs_f64() * 1e3;
    let placed = describe(&path)?;
    let sent = ann.announce(&placed)?;
    let result = ann.wait_outcome(&placed, sent, a.wait);
    Ok(RetrainReport {
        trajectories: data.n_trajectories(),
        samples: data.n_samples(),
        model: model.kind().name().to_string(),
        resumed_from,
        steps: m.steps(),
        neurons: graph.n_neurons(),
        edges_trained,
        edges_published: graph.n_edges(),
        train_s,
        export_ms,
        version,
        path: path.display().to_string(),
        checkpoint,
        result,
    })
}
