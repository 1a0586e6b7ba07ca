//! `sonnplan study`: the paper's GNG parameter study and SONN comparison as one run:
//! train every row, evaluate it like `eval`, and write checkpoints, JSON, Markdown and
//! a picture, ours beside the paper's numbers.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;

use sonnplan::data::{generate, read_csv, write_csv, GenerateConfig, Style};
use sonnplan::robot::Robot;
use sonnplan::scene::Scene;
use sonnplan::study::{
    self, DataInfo, DataSet, MachineInfo, Progress, StudyOptions, StudyReport, TableChoice,
};

/// Arguments of `sonnplan study`.
#[derive(clap::Args)]
pub struct Args {
    /// Trajectories (CSV), named `given` in the report. Without it the data sets of
    /// `--data-style` are generated at the paper's scale and saved as OUT/data-STYLE.csv.
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Generated data sets: paper (`generate --style paper`), planner, or both.
    #[arg(long, default_value = "both")]
    pub data_style: String,
    /// Skip the 3-joint, 15-trajectory qualitative experiment.
    #[arg(long)]
    pub no_qualitative: bool,
    /// Also write the report as DIR/study.md with its pictures (e.g. `--docs docs`).
    #[arg(long)]
    pub docs: Option<PathBuf>,
    /// Which table: gng-params (GNG tests 1.1–9.4), models (SONN comparison),
    /// readings (model readings) or all.
    #[arg(long, default_value = "all")]
    pub table: String,
    /// Models of the comparison, comma-separated (default: all nine; those not in this
    /// build are skipped with a note).
    #[arg(long)]
    pub models: Option<String>,
    /// Output directory (checkpoints, one JSON per row, study.json, study.md, study.png).
    #[arg(long, default_value = "out/study")]
    pub out: PathBuf,
    #[command(flatten)]
    pub measures: super::eval::Measures,
    /// Override every row's number of runs #R (quick looks; not the paper's setting).
    #[arg(long)]
    pub runs: Option<u32>,
    /// Rows trained at the same time (default: the number of CPUs).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Print study.json (compact) on stdout instead of the Markdown tables.
    #[arg(long)]
    pub json: bool,
}

/// Runs `sonnplan study`.
pub fn run(a: Args) -> anyhow::Result<()> {
    let began = Instant::now();
    let table: TableChoice = a.table.parse()?;
    let models = a.models.as_deref().map(study::parse_models).transpose()?;
    let plan = study::plan(table, models.as_deref())?;
    for s in &plan.skipped {
        eprintln!("skip {} {}: {}", s.table.name(), s.model, s.reason);
    }
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("creating the output directory {}", a.out.display()))?;
    let mut machine = MachineInfo::current();
    let sets: Vec<DataSet> = match &a.data {
        Some(p) => {
            let d = read_csv(p, None).with_context(|| format!("reading {}", p.display()))?;
            let info = DataInfo::of(&d, p, false);
            vec![DataSet {
                name: "given".into(),
                data: d,
                info,
            }]
        }
        None => {
            let styles: Vec<Style> = match a.data_style.as_str() {
                "both" => vec![Style::Paper, Style::Planner],
                other => vec![other
                    .parse::<Style>()
                    .map_err(|e| anyhow::anyhow!("--data-style: {e} (or both)"))?],
            };
            let mut sets = Vec::new();
            for style in styles {
                let path = a.out.join(format!("data-{}.csv", style.name()));
                eprintln!("generating the {} data set ...", style.name());
                let cfg = GenerateConfig {
                    style,
                    ..GenerateConfig::default()
                };
                let (d, rep) = generate(&cfg, &Robot::ur3(), &Scene::table_and_barrier())?;
                write_csv(&path, &d)?;
                eprintln!(
                    "  {} trajectories, {} samples in {:.1} s -> {}",
                    rep.kept,
                    rep.samples,
                    rep.elapsed.as_secs_f64(),
                    path.display()
                );
                let mut info = DataInfo::of(&d, &path, true);
                info.style = Some(style.name().to_string());
                sets.push(DataSet {
                    name: style.name().to_string(),
                    data: d,
                    info,
                });
            }
            sets
        }
    };
    let opts = StudyOptions {
        eval: a.measures.options(),
        runs: a.runs,
        out_dir: a.out.clone(),
        jobs: a
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
    };
    eprintln!(
        "study: {} rows x {} data sets, {} at a time, out {}",
        plan.rows.len(),
        sets.len(),
        opts.jobs,
        a.out.display()
    );
    let progress = |p: Progress<'_>| match p {
        Progress::Started {
            index,
            total,
            spec,
            data,
        } => {
            eprintln!(
                "[{}/{total}] {} ({}, {data} data) ...",
                index + 1,
                spec.label(),
                spec.kind
            )
        }
        Progress::Finished {
            index,
            total,
            result: r,
        } => {
            let e = &r.evaluation;
            eprintln!(
                "[{}/{total}] {}/{} ({}) done: #N {}, QE {:.4}, {} edges / CM {}, reduced {} / CM {}; train {:.1} s (CPU {:.1} s), eval {:.1} s",
                index + 1,
                r.table.name(),
                r.id,
                r.data,
                e.neurons,
                e.qe,
                e.edges,
                e.cm.map_or("-".into(), |c| format!("{c:.2}")),
                e.edges_reduced.map_or("-".into(), |r| r.to_string()),
                e.cm_reduced.map_or("-".into(), |c| format!("{c:.2}")),
                r.train_seconds,
                r.train_cpu_seconds,
                e.seconds
            )
        }
    };
    let rows = study::run(&plan, &sets, &opts, &progress)?;
    let qualitative = if a.no_qualitative || table != TableChoice::All {
        Vec::new()
    } else {
        let mut q = Vec::new();
        for set in &sets {
            eprintln!("qualitative experiment on the {} data ...", set.name);
            q.push(study::qualitative::run(
                &set.name,
                &set.data,
                a.measures.query_seed,
                opts.jobs,
                &a.out,
            )?);
        }
        q
    };
    machine.load_end = study::load_average();
    let report = StudyReport {
        command: std::env::args().collect::<Vec<_>>().join(" "),
        data: sets
            .iter()
            .map(|s| (s.name.clone(), s.info.clone()))
            .collect(),
        qualitative,
        eval: opts.eval,
        runs_override: a.runs,
        machine,
        rows,
        skipped: plan.skipped,
        seconds: began.elapsed().as_secs_f64(),
        cpu_seconds: study::process_cpu_seconds(),
    };
    study::write_outputs(&report, &a.out)?;
    if let Some(docs) = &a.docs {
        study::write_docs(&report, &a.out, docs)?;
        eprintln!("wrote {}/study.md and its pictures", docs.display());
    }
    if a.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        println!("{}", study::markdown(&report, "study.png"));
    }
    eprintln!(
        "wrote {}/study.json, study.md, study.png and one checkpoint + JSON per row ({:.1} s)",
        a.out.display(),
        report.seconds
    );
    Ok(())
}
