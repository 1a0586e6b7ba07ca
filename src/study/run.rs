//! Training and measuring the rows: one row, the whole study, progress and timing.

use std::path::PathBuf;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::info::{DataInfo, MachineInfo};
use super::measure::{edge_median, measure, VerdictMeasures};
use super::paper::PaperRow;
use super::qualitative;
use super::rows::{is_verdict_row, Plan, ReadingInfo, RowSpec, Skipped};
use super::{write_json, StudyError, TableId};
use crate::data::Dataset;
use crate::metrics::{evaluate_model, EvalOptions, Evaluation};
use crate::sonn::checkpoint::{AnyModel, Checkpoint};
use crate::sonn::trainer::{interpolate, train, TrainConfig, TrainOptions};
use crate::sonn::{Init, ModelKind};

/// How rows are trained and measured.
#[derive(Debug, Clone)]
pub struct StudyOptions {
    /// Evaluation settings (queries, seed, snap limit, CM).
    pub eval: EvalOptions,
    /// Override every preset's `#R` (quick runs; the paper's values when `None`).
    pub runs: Option<u32>,
    /// Where checkpoints and per-row JSON go.
    pub out_dir: PathBuf,
    /// Rows trained at the same time (each training is single-threaded; the
    /// evaluation's QE/CM use the rayon pool as well).
    pub jobs: usize,
    /// Training seeds per verdict row ([`super::rows::VERDICT_ROWS`]): the preset's
    /// seed, seed + 1, …; other rows train once, with the preset's seed.
    pub seeds: u32,
    /// Read back a row whose result in `out_dir` (its `.row.cbor`) was written
    /// under the same [`RowResult::settings`] (a stopped run continues where it was).
    pub resume: bool,
}

/// The measured result of one row. A shard file carries it (CBOR); what its row
/// spec gives (`paper`, `reading`) is not read back but re-attached from the plan.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RowResult {
    /// The data set's name (`paper`, `planner`, or `given` for `--data`).
    pub data: String,
    /// Its table.
    pub table: TableId,
    /// The row label.
    pub id: String,
    /// The model.
    pub model: ModelKind,
    /// The preset's description.
    pub description: String,
    /// How it was trained (after `--runs`).
    pub train: TrainConfig,
    /// The preset's `[params]` as JSON (norm, #B, ... for the table).
    pub params: serde_json::Value,
    /// Samples per run after interpolation.
    pub samples_per_run: usize,
    /// Adaptation steps `R·N`.
    pub steps: u64,
    /// Neurons deleted during training.
    pub deleted_neurons: u64,
    /// Why the model has no edges, when it has none by design (NG/MNG without CHL).
    pub no_edges_reason: Option<String>,
    /// Training wall time (s).
    pub train_seconds: f64,
    /// Training CPU time of the training thread (s); the fair figure on a shared machine.
    pub train_cpu_seconds: f64,
    /// The checkpoint's file name inside the out directory.
    pub checkpoint: String,
    /// `metrics::evaluate` on the data set as given.
    pub evaluation: Evaluation,
    /// The paper's numbers for the row.
    #[serde(skip_deserializing)]
    pub paper: Option<PaperRow>,
    /// For a reading: its question and baseline.
    #[serde(skip_deserializing)]
    pub reading: Option<ReadingInfo>,
    /// The replicate: `[data seed index, training seed index]` (`[0, 0]` is the row the
    /// tables show; the others only feed the verdicts' intervals).
    pub replicate: [u32; 2],
    /// The generator seed of its data set (`None` for `--data`).
    pub data_seed: Option<u64>,
    /// Median Chebyshev length of the unreduced graph's edges (degrees; the reduction
    /// removes those above 10° that are not bridges).
    pub edge_median_deg: f64,
    /// For a verdict row: what the verdicts measure beyond `evaluation`.
    pub verdict: Option<VerdictMeasures>,
    /// Everything its numbers depend on (build, row, training, data, evaluation
    /// settings), as JSON: `--resume` reuses a row only when this matches.
    #[serde(default)]
    pub settings: String,
    /// Read back from an earlier run (`--resume`), not trained in this one.
    #[serde(skip)]
    pub resumed: bool,
}

/// One data set of a study.
#[derive(Debug, Clone)]
pub struct DataSet {
    /// Its name in the report and in file names (`paper`, `planner`, `given`).
    pub name: String,
    /// The trajectories.
    pub data: Dataset,
    /// Where it came from.
    pub info: DataInfo,
    /// Its index among the data seeds of its style (0: the set the tables show).
    pub replicate: u32,
    /// The generator seed (`None` for `--data`).
    pub seed: Option<u64>,
    /// Held-out dense samples for the verdicts' QE (see [`VerdictMeasures`]).
    pub heldout: Option<Dataset>,
}

/// Reads a CPU-time clock (s); NaN where the OS does not say.
fn cpu_clock(clock: libc::clockid_t) -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime only writes the timespec we pass.
    let rc = unsafe { libc::clock_gettime(clock, &mut ts) };
    if rc == 0 {
        ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
    } else {
        f64::NAN
    }
}

/// CPU time of the whole process so far, user + system, all threads (s).
pub fn process_cpu_seconds() -> f64 {
    cpu_clock(libc::CLOCK_PROCESS_CPUTIME_ID)
}

/// CPU time of the calling thread (s).
fn thread_cpu_seconds() -> f64 {
    cpu_clock(libc::CLOCK_THREAD_CPUTIME_ID)
}

/// The file stem of `spec` on replicate `[d, s]` of data set `data`.
fn stem(spec: &RowSpec, data: &str, [d, s]: [u32; 2]) -> String {
    if d == 0 && s == 0 {
        spec.file_stem(data)
    } else {
        format!("{}-d{d}-s{s}", spec.file_stem(data))
    }
}

/// The extension of a row's result as `--resume` reads it back: CBOR, which
/// keeps the NaN cells the row's JSON writes as `null`.
const RESUME_EXT: &str = "row.cbor";

/// [`RowResult::settings`] of a row.
fn settings(spec: &RowSpec, set: &DataSet, cfg: &TrainConfig, eval: &EvalOptions) -> String {
    serde_json::json!({
        "build": super::info::build_id(),
        "row": [spec.table.name(), spec.label(), format!("{:?}", spec.kind)],
        "params": serde_json::to_value(&spec.preset.params).unwrap_or_default(),
        "train": cfg,
        "data": [set.name.clone(), format!("{:016x}", set.data.digest())],
        "heldout": set.heldout.as_ref().map(|h| format!("{:016x}", h.digest())),
        "replicate": set.replicate,
        "eval": eval,
    })
    .to_string()
}

/// The row's result from an earlier run into the same directory (its
/// [`RESUME_EXT`] file), when it was written under `settings` and its checkpoint is there (anything else: `None`,
/// the row is trained again).
fn resumed(spec: &RowSpec, opts: &StudyOptions, stem: &str, settings: &str) -> Option<RowResult> {
    let bytes = std::fs::read(opts.out_dir.join(format!("{stem}.{RESUME_EXT}"))).ok()?;
    let mut r: RowResult = ciborium::from_reader(&bytes[..]).ok()?;
    if r.settings != settings || !opts.out_dir.join(&r.checkpoint).is_file() {
        return None;
    }
    (r.paper, r.reading, r.resumed) = (spec.paper, spec.reading, true);
    Some(r)
}

/// Trains, checkpoints and evaluates one row with training seed index `seed_index`
/// (0: the preset's seed); with [`StudyOptions::resume`], reads it back instead
/// when an earlier run wrote it under the same settings.
pub fn run_row(
    spec: &RowSpec,
    set: &DataSet,
    opts: &StudyOptions,
    seed_index: u32,
) -> Result<RowResult, StudyError> {
    let data = &set.data;
    let replicate = [set.replicate, seed_index];
    let row = format!(
        "{} ({}, replicate {}/{})",
        spec.label(),
        set.name,
        replicate[0],
        replicate[1]
    );
    let mut cfg = spec.preset.train.clone();
    if let Some(r) = opts.runs {
        cfg.runs = r;
    }
    cfg.seed += seed_index as u64;
    // CM (costly on the 10,000-neuron lattices) on the first data seed only: the readings'
    // noise needs its spread over training seeds; no verdict uses it.
    let mut eval = opts.eval;
    eval.cm &= replicate[0] == 0;
    let settings = settings(spec, set, &cfg, &eval);
    if opts.resume {
        if let Some(r) = resumed(spec, opts, &stem(spec, &set.name, replicate), &settings) {
            return Ok(r);
        }
    }
    let training = interpolate(data, cfg.interpolate);
    let total = cfg.runs as u64 * training.n_samples() as u64;
    let init = Init {
        data: &training,
        total_steps: total,
        seed: cfg.seed,
    };
    let mut model = AnyModel::build(spec.kind, &spec.preset.params, &init).map_err(|source| {
        StudyError::Build {
            row: row.clone(),
            source,
        }
    })?;
    let (t0, c0) = (Instant::now(), thread_cpu_seconds());
    let report = train(
        model.model_mut(),
        &training,
        cfg.runs,
        &TrainOptions {
            stop_at: None,
            progress: false,
        },
    )
    .map_err(|source| StudyError::Train {
        row: row.clone(),
        source,
    })?;
    let (train_seconds, train_cpu_seconds) =
        (t0.elapsed().as_secs_f64(), thread_cpu_seconds() - c0);
    let checkpoint = format!("{}.ckpt", stem(spec, &set.name, replicate));
    Checkpoint {
        kind: spec.kind,
        data_digest: data.digest(),
        dof: data.dof(),
        train: cfg.clone(),
        model: model.clone(),
    }
    .save(&opts.out_dir.join(&checkpoint))
    .map_err(|source| StudyError::Checkpoint {
        row: row.clone(),
        source,
    })?;
    let m = model.model();
    let evaluation = evaluate_model(m, data, &eval);
    let som = matches!(
        spec.kind,
        ModelKind::Som | ModelKind::Msom | ModelKind::GammaSom
    );
    let verdict = is_verdict_row(&spec.label()).then(|| {
        measure(
            &m.graph(),
            !som,
            &training,
            data,
            set.heldout.as_ref(),
            opts.eval.queries,
            opts.eval.query_seed,
            opts.eval.max_snap,
        )
    });
    let result = RowResult {
        data: set.name.clone(),
        table: spec.table,
        id: spec.id.clone(),
        model: spec.kind,
        description: spec.preset.model.description.clone(),
        train: cfg,
        params: serde_json::to_value(&spec.preset.params).unwrap_or(serde_json::Value::Null),
        samples_per_run: report.samples_per_run,
        steps: report.steps_total,
        deleted_neurons: m.deleted_neurons(),
        no_edges_reason: m.no_edges_reason().map(String::from),
        train_seconds,
        train_cpu_seconds,
        checkpoint,
        evaluation,
        paper: spec.paper,
        reading: spec.reading,
        replicate,
        data_seed: set.seed,
        edge_median_deg: edge_median(&m.graph()).to_degrees(),
        verdict,
        settings,
        resumed: false,
    };
    let stem = stem(spec, &set.name, replicate);
    write_json(&opts.out_dir.join(format!("{stem}.json")), &result)?;
    // Last, so a run stopped before it trains the row again.
    let mut bytes = Vec::new();
    ciborium::into_writer(&result, &mut bytes).expect("study values serialise");
    super::write_bytes(&opts.out_dir.join(format!("{stem}.{RESUME_EXT}")), &bytes)?;
    Ok(result)
}

/// A whole study: what `study.json` holds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StudyReport {
    /// The command line that produced it.
    pub command: String,
    /// The data sets the tables show, by name.
    pub data: Vec<(String, DataInfo)>,
    /// Generator seeds per data style (the first is the set the tables show).
    pub data_seeds: Vec<u64>,
    /// Training seeds per verdict row (indices added to the preset's seed).
    pub seeds: u32,
    /// Evaluation settings.
    pub eval: EvalOptions,
    /// The `--runs` override, if any (the paper's `#R` otherwise).
    pub runs_override: Option<u32>,
    /// `--quick`: a reduced data scale, not the paper's setting.
    pub quick: bool,
    /// The machine.
    pub machine: MachineInfo,
    /// Rows in table order.
    pub rows: Vec<RowResult>,
    /// Rows this build could not run.
    pub skipped: Vec<Skipped>,
    /// The 3-joint, 15-trajectory qualitative experiment, per data set (empty: not run).
    pub qualitative: Vec<qualitative::Qualitative>,
    /// RRT-Connect on every data set's queries ([`super::sampling`]), per data set.
    #[serde(default)]
    pub sampling: Vec<super::sampling::SamplingBaseline>,
    /// Wall time of the whole study (s).
    pub seconds: f64,
    /// CPU time of the whole process, user + system, all threads (s): on a shared
    /// machine, this over the CPU count bounds the wall time on an idle one. Merged
    /// from shards: their sum (and `seconds` the longest shard's wall time).
    pub cpu_seconds: f64,
    /// Merged from shards (`study merge`): each shard's run, by index; empty for one run.
    #[serde(default)]
    pub shards: Vec<super::info::ShardRun>,
}

impl StudyReport {
    /// The rows of one table (the first replicate, which the tables show).
    pub fn table(&self, t: TableId) -> impl Iterator<Item = &RowResult> {
        self.rows
            .iter()
            .filter(move |r| r.table == t && r.replicate == [0, 0])
    }

    /// The row `table/id` on data set `data` (the first replicate).
    pub fn row(&self, data: &str, label: &str) -> Option<&RowResult> {
        self.replicates(data, label)
            .into_iter()
            .find(|r| r.replicate == [0, 0])
    }

    /// Every replicate of row `table/id` on data set `data`, by replicate.
    pub fn replicates(&self, data: &str, label: &str) -> Vec<&RowResult> {
        let mut v: Vec<&RowResult> = self
            .rows
            .iter()
            .filter(|r| r.data == data && format!("{}/{}", r.table.name(), r.id) == label)
            .collect();
        v.sort_by_key(|r| r.replicate);
        v
    }
}

/// What [`run`] reports while it works.
#[derive(Debug)]
pub enum Progress<'a> {
    /// A row starts (`index` of `total`, 0-based).
    Started {
        /// Position in the plan.
        index: usize,
        /// Rows in the plan.
        total: usize,
        /// The row.
        spec: &'a RowSpec,
        /// The data set's name.
        data: &'a str,
    },
    /// A row is done.
    Finished {
        /// Position in the plan.
        index: usize,
        /// Rows in the plan.
        total: usize,
        /// The result.
        result: &'a RowResult,
    },
}

/// A rough cost of a row (CPU s on the paper-scale data), to start the longest first
/// and to balance shards.
pub fn cost(spec: &RowSpec) -> f64 {
    let base = match spec.kind {
        ModelKind::GammaSom => 35.0,
        ModelKind::Mng => 32.0,
        ModelKind::Sgng => 30.0,
        ModelKind::Ng => 26.0,
        ModelKind::Msom => 20.0,
        ModelKind::Som => 12.0,
        _ => 6.0,
    };
    base * spec.preset.train.runs.max(1) as f64 * 4f64.powi(spec.preset.train.interpolate as i32)
}

/// One training of a study: data set index, row index in the plan, training seed index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Job {
    /// Index into the data sets.
    pub set: usize,
    /// Index into [`Plan::rows`].
    pub row: usize,
    /// Training seed index (0: the preset's seed).
    pub seed: u32,
}

/// Every training of `plan` on `sets`, in the order the results are reported (data set ×
/// plan × seed): the verdict rows once per training seed on every data set, the others
/// once, on the first data set of each style.
pub fn jobs(plan: &Plan, sets: &[DataSet], seeds: u32) -> Vec<Job> {
    (0..sets.len())
        .flat_map(|d| (0..plan.rows.len()).map(move |r| (d, r)))
        .flat_map(|(d, r)| {
            let verdict = is_verdict_row(&plan.rows[r].label());
            let n = if verdict { seeds.max(1) } else { 1 };
            let keep = verdict || sets[d].replicate == 0;
            (0..n).filter(move |_| keep).map(move |seed| Job {
                set: d,
                row: r,
                seed,
            })
        })
        .collect()
}

/// Runs every row of `plan` on every data set ([`jobs`]); see [`run_jobs`].
pub fn run(
    plan: &Plan,
    sets: &[DataSet],
    opts: &StudyOptions,
    on_progress: &(dyn Fn(Progress<'_>) + Sync),
) -> Result<Vec<RowResult>, StudyError> {
    run_jobs(plan, sets, &jobs(plan, sets, opts.seeds), opts, on_progress)
}

/// Runs `jobs` (up to `opts.jobs` at a time, longest first); results keep the order of
/// `jobs`. Stops starting rows after the first failure (rows already running finish).
pub fn run_jobs(
    plan: &Plan,
    sets: &[DataSet],
    jobs: &[Job],
    opts: &StudyOptions,
    on_progress: &(dyn Fn(Progress<'_>) + Sync),
) -> Result<Vec<RowResult>, StudyError> {
    std::fs::create_dir_all(&opts.out_dir).map_err(|source| StudyError::Io {
        path: opts.out_dir.display().to_string(),
        source,
    })?;
    let total = jobs.len();
    let mut order: Vec<usize> = (0..total).collect();
    order.sort_by(|&a, &b| cost(&plan.rows[jobs[b].row]).total_cmp(&cost(&plan.rows[jobs[a].row])));
    let next = std::sync::atomic::AtomicUsize::new(0);
    let failed = std::sync::atomic::AtomicBool::new(false);
    let slots: Vec<std::sync::Mutex<Option<Result<RowResult, StudyError>>>> =
        (0..total).map(|_| std::sync::Mutex::new(None)).collect();
    let worker = || loop {
        use std::sync::atomic::Ordering::SeqCst;
        if failed.load(SeqCst) {
            return;
        }
        let k = next.fetch_add(1, SeqCst);
        let Some(&index) = order.get(k) else { return };
        let Job {
            set: d,
            row: r,
            seed: k,
        } = jobs[index];
        let spec = &plan.rows[r];
        on_progress(Progress::Started {
            index,
            total,
            spec,
            data: &sets[d].name,
        });
        let res = run_row(spec, &sets[d], opts, k);
        match &res {
            Ok(result) => on_progress(Progress::Finished {
                index,
                total,
                result,
            }),
            Err(_) => failed.store(true, SeqCst),
        }
        *slots[index]
            .lock()
            .expect("no panics while holding the slot") = Some(res);
    };
    std::thread::scope(|s| {
        for _ in 0..opts.jobs.max(1).min(total.max(1)) {
            s.spawn(worker);
        }
    });
    let mut out = Vec::with_capacity(total);
    for slot in slots {
        match slot.into_inner().expect("no panics while holding the slot") {
            Some(Ok(r)) => out.push(r),
            Some(Err(e)) => return Err(e),
            None => {}
        }
    }
    Ok(out)
}
