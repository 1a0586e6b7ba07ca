//! `sonnplan train`: train one model on a trajectory CSV and save a checkpoint.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context};

use sonnplan::data::read_csv;
use sonnplan::plan::reduction::{reduce, DEFAULT_THRESHOLD};
use sonnplan::sonn::checkpoint::{AnyModel, Checkpoint};
use sonnplan::sonn::preset::Preset;
use sonnplan::sonn::trainer::{interpolate, train, TrainOptions};
use sonnplan::sonn::{Init, ModelKind};

/// Arguments of `sonnplan train`.
#[derive(clap::Args)]
pub struct Args {
    /// Model type (som, ng, mng, msom, gamma-som, gng, mgng, gamma-gng, sgng).
    #[arg(long)]
    pub model: ModelKind,
    /// Preset TOML (default: the model's built-in paper preset; GNG = test 9.4).
    #[arg(long)]
    pub preset: Option<PathBuf>,
    /// Training trajectories (CSV, radians).
    #[arg(long)]
    pub data: PathBuf,
    /// Where to write the checkpoint.
    #[arg(long)]
    pub out: PathBuf,
    /// Override the preset's number of runs (#R).
    #[arg(long)]
    pub runs: Option<u32>,
    /// Override the preset's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override the preset's interpolation passes.
    #[arg(long)]
    pub interpolate: Option<u32>,
    /// Continue from this checkpoint (same data required) instead of starting afresh.
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// Stop after this many global steps (a later `--resume` continues).
    #[arg(long)]
    pub stop_at: Option<u64>,
    /// Also save the checkpoint every this many steps.
    #[arg(long)]
    pub save_every: Option<u64>,
    /// After training, report the connection reduction (10° Chebyshev threshold).
    #[arg(long)]
    pub reduce: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `sonnplan train`.
pub fn run(a: Args) -> anyhow::Result<()> {
    let data = read_csv(&a.data, None).with_context(|| format!("reading {}", a.data.display()))?;
    let (mut model, mut cfg) = match &a.resume {
        Some(p) => {
            let ck = Checkpoint::load(p, Some(a.model))?;
            ck.check_data(&data)?;
            if ck.data_digest != data.digest() {
                bail!(
                    "{} was trained on other data (digest {:016x}, this file {:016x}): resume with the same CSV",
                    p.display(),
                    ck.data_digest,
                    data.digest()
                );
            }
            if a.interpolate.is_some_and(|i| i != ck.train.interpolate) {
                bail!("--interpolate cannot change when resuming");
            }
            (ck.model, ck.train)
        }
        None => {
            let preset = Preset::resolve(a.model, a.preset.as_deref())?;
            let mut cfg = preset.train.clone();
            if let Some(s) = a.seed {
                cfg.seed = s;
            }
            if let Some(i) = a.interpolate {
                cfg.interpolate = i;
            }
            if let Some(r) = a.runs {
                cfg.runs = r;
            }
            let training = interpolate(&data, cfg.interpolate);
            let init = Init {
                data: &training,
                total_steps: cfg.runs as u64 * training.n_samples() as u64,
                seed: cfg.seed,
            };
            let m = AnyModel::build(a.model, &preset.params, &init)?;
            if !preset.model.description.is_empty() {
                eprintln!("preset: {}", preset.model.description);
            }
            (m, cfg)
        }
    };
    if let Some(r) = a.runs {
        cfg.runs = r;
    }
    let training = interpolate(&data, cfg.interpolate);
    let began = Instant::now();
    let start_steps = model.model().steps();
    let total = cfg.runs as u64 * training.n_samples() as u64;
    let end = a.stop_at.map_or(total, |s| s.min(total));
    let save = |model: &AnyModel, cfg: &sonnplan::sonn::trainer::TrainConfig| {
        Checkpoint {
            kind: model.kind(),
            data_digest: data.digest(),
            dof: data.dof(),
            train: cfg.clone(),
            model: model.clone(),
        }
        .save(&a.out)
    };
    let mut report;
    loop {
        let next = a
            .save_every
            .map_or(end, |k| ((model.model().steps() / k + 1) * k).min(end));
        let opts = TrainOptions {
            stop_at: Some(next),
            progress: !a.quiet,
        };
        report = train(model.model_mut(), &training, cfg.runs, &opts)?;
        save(&model, &cfg)?;
        if model.model().steps() >= end {
            break;
        }
    }
    let secs = began.elapsed().as_secs_f64();
    let m = model.model();
    println!(
        "trained {} on {}: {} trajectories, {} samples{} ; runs {}, steps {}..{} of {}",
        m.kind(),
        a.data.display(),
        data.n_trajectories(),
        data.n_samples(),
        if cfg.interpolate > 0 {
            format!(
                " ({} after {}x interpolation)",
                training.n_samples(),
                cfg.interpolate
            )
        } else {
            String::new()
        },
        cfg.runs,
        start_steps,
        m.steps(),
        total
    );
    println!(
        "neurons {} (deleted {}), edges {}, QE estimate {} rad (last run; `eval` gives the exact QE), time {:.2} s ({:.2} µs/step){}",
        m.n_neurons(),
        m.deleted_neurons(),
        m.n_edges(),
        report
            .qe_estimate
            .map(super::eval::fmt_qe)
            .unwrap_or_else(|| "-".into()),
        secs,
        secs * 1e6 / (m.steps() - start_steps).max(1) as f64,
        if report.finished {
            ""
        } else {
            " [not finished: resume with --resume]"
        }
    );
    println!("checkpoint: {}", a.out.display());
    if a.reduce {
        let (g, rep) = reduce(&m.graph(), DEFAULT_THRESHOLD);
        println!(
            "reduction (L∞ > 10°): {} → {} edges; {} long candidates, {} removed, {} long bridges remain",
            rep.edges_before,
            g.n_edges(),
            rep.candidates,
            rep.removed,
            rep.remaining_long.len()
        );
    }
    Ok(())
}
