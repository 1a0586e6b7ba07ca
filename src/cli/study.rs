//! `sonnplan study`: the paper's GNG parameter study and SONN comparison as one run:
//! train every row, evaluate it like `eval`, and write checkpoints, JSON, Markdown and
//! a picture, ours beside the paper's numbers.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;

use sonnplan::data::{generate, interpolate, read_csv, write_csv, GenerateConfig, Style};
use sonnplan::robot::Robot;
use sonnplan::scene::Scene;
use sonnplan::study::shard::{self, Item};
use sonnplan::study::{
    self, DataInfo, DataSet, MachineInfo, Progress, ShardConfig, ShardFile, ShardSpec,
    StudyOptions, StudyReport, TableChoice,
};

/// Arguments of `sonnplan study`.
#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Args {
    /// `merge`: build the report from shards.
    #[command(subcommand)]
    pub command: Option<super::study_merge::Command>,
    /// Run only shard I of N (`--shard I/N`): a deterministic part of the row × seed
    /// grid (and of the qualitative experiments), written as OUT/shard.cbor for
    /// `study merge`; every shard must be run with the same options and binary.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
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
    /// Training seeds per verdict row (the rows H1–H4 use); the verdicts' intervals
    /// are over seeds × data seeds.
    #[arg(long, default_value_t = 3)]
    pub seeds: u32,
    /// Generated data sets per style (generator seeds 1, 2, …) for the verdict rows;
    /// the tables show the first. Default 2 (1 with `--data`).
    #[arg(long)]
    pub data_seeds: Option<u32>,
    /// A quick look (CI): 300 generated trajectories per set (20 held out), #R = 1 for
    /// every row, at most 2 seeds and 2 data seeds, 20 queries, no CM. Not the paper's
    /// setting: its numbers only show that the study runs.
    #[arg(long)]
    pub quick: bool,
    /// Generate at most N trajectories per data set (a seeded subset; default: all
    /// feasible, about 1,300). The SOM lattices need 10,000 samples: N ≥ 300.
    #[arg(long)]
    pub trajectories: Option<usize>,
    /// Continue a stopped run: a row whose result in --out (its .row.cbor) was written by this build
    /// under the same settings (row, training, data, evaluation) is read back, not
    /// trained again; every other row is trained.
    #[arg(long)]
    pub resume: bool,
}

/// Generator seed of data replicate `k` (the generator's default seed for `k = 0`).
fn data_seed(k: u32) -> u64 {
    GenerateConfig::default().seed + k as u64
}

/// Held-out samples for data replicate `k`: trajectories of another generator seed,
/// interpolated twice (denser than any row trains on).
const HELDOUT_SEED_OFFSET: u64 = 1000;

/// Generates data replicate `k` of `style` (all feasible trajectories, or `limit`)
/// and its held-out set of `heldout` trajectories.
fn generate_set(
    style: Style,
    k: u32,
    limit: Option<usize>,
    heldout: usize,
    out: &std::path::Path,
) -> anyhow::Result<DataSet> {
    let (robot, scene) = (Robot::ur3(), Scene::table_and_barrier());
    let seed = data_seed(k);
    let path = if k == 0 {
        out.join(format!("data-{}.csv", style.name()))
    } else {
        out.join(format!("data-{}-seed{seed}.csv", style.name()))
    };
    eprintln!("generating the {} data set (seed {seed}) ...", style.name());
    let cfg = GenerateConfig {
        style,
        seed,
        trajectories: limit,
        ..GenerateConfig::default()
    };
    let (d, rep) = generate(&cfg, &robot, &scene)?;
    write_csv(&path, &d)?;
    eprintln!(
        "  {} trajectories, {} samples in {:.1} s -> {}",
        rep.kept,
        rep.samples,
        rep.elapsed.as_secs_f64(),
        path.display()
    );
    let (h, _) = generate(
        &GenerateConfig {
            seed: seed + HELDOUT_SEED_OFFSET,
            trajectories: Some(heldout),
            ..cfg
        },
        &robot,
        &scene,
    )?;
    let mut info = DataInfo::of(&d, &path, true);
    info.style = Some(style.name().to_string());
    Ok(DataSet {
        name: style.name().to_string(),
        data: d,
        info,
        replicate: k,
        seed: Some(seed),
        heldout: Some(interpolate(&h, 2)),
    })
}

/// Runs `sonnplan study`.
pub fn run(a: Args) -> anyhow::Result<()> {
    if let Some(super::study_merge::Command::Merge(m)) = a.command {
        return super::study_merge::run(m);
    }
    let began = Instant::now();
    let shard_spec: Option<ShardSpec> = a.shard.as_deref().map(str::parse).transpose()?;
    let table: TableChoice = a.table.parse()?;
    let models = a.models.as_deref().map(study::parse_models).transpose()?;
    let plan = study::plan(table, models.as_deref())?;
    for s in &plan.skipped {
        eprintln!("skip {} {}: {}", s.table.name(), s.model, s.reason);
    }
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("creating the output directory {}", a.out.display()))?;
    let mut machine = MachineInfo::current();
    let data_seeds = match (&a.data, a.quick) {
        (Some(_), _) => 1,
        (None, false) => a.data_seeds.unwrap_or(2).max(1),
        (None, true) => a.data_seeds.unwrap_or(2).clamp(1, 2),
    };
    let sets: Vec<DataSet> = match &a.data {
        Some(p) => {
            if let Some(n) = a.data_seeds.filter(|&n| n > 1) {
                anyhow::bail!("--data-seeds {n} needs generated data: --data gives one data set; drop --data-seeds or --data");
            }
            let d = read_csv(p, None).with_context(|| format!("reading {}", p.display()))?;
            let info = DataInfo::of(&d, p, false);
            vec![DataSet {
                name: "given".into(),
                data: d,
                info,
                replicate: 0,
                seed: None,
                heldout: None,
            }]
        }
        None => {
            let styles: Vec<Style> = match a.data_style.as_str() {
                "both" => vec![Style::Paper, Style::Planner],
                other => vec![other
                    .parse::<Style>()
                    .map_err(|e| anyhow::anyhow!("--data-style: {e} (or both)"))?],
            };
            // 300 trajectories: the SOM lattices (10,000 neurons) need as many samples.
            let (limit, heldout) = if a.quick {
                (Some(a.trajectories.unwrap_or(300)), 20)
            } else {
                (a.trajectories, 150)
            };
            let mut sets = Vec::new();
            for style in styles {
                for k in 0..data_seeds {
                    sets.push(generate_set(style, k, limit, heldout, &a.out)?);
                }
            }
            sets
        }
    };
    let mut eval = a.measures.options();
    if a.quick {
        eval.queries = eval.queries.min(20);
        eval.cm = false;
    }
    let opts = StudyOptions {
        eval,
        // --quick: at most 2 x 2 replicates (CI time).
        seeds: if a.quick {
            a.seeds.clamp(1, 2)
        } else {
            a.seeds.max(1)
        },
        runs: if a.quick { a.runs.or(Some(1)) } else { a.runs },
        out_dir: a.out.clone(),
        jobs: a
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        resume: a.resume,
    };
    eprintln!(
        "study: {} rows x {} data sets ({} seeds x {} data seeds for the verdict rows), {} at a time, out {}",
        plan.rows.len(),
        sets.iter().filter(|s| s.replicate == 0).count(),
        opts.seeds,
        data_seeds,
        opts.jobs,
        a.out.display()
    );
    let bar = std::sync::OnceLock::new();
    let bar_of = |total: usize| bar.get_or_init(|| sonnplan::progress::bar(total as u64, "study"));
    let progress = |p: Progress<'_>| match p {
        Progress::Started {
            index,
            total,
            spec,
            data,
        } => bar_of(total).suspend(|| {
            eprintln!(
                "[{}/{total}] {} ({}, {data} data) ...",
                index + 1,
                spec.label(),
                spec.kind
            )
        }),
        Progress::Finished {
            index,
            total,
            result: r,
        } => {
            let e = &r.evaluation;
            let pb = bar_of(total);
            pb.inc(1);
            let how = if r.resumed { "read back" } else { "done" };
            pb.suspend(|| eprintln!(
                "[{}/{total}] {}/{} ({}) {how}: #N {}, QE {:.4}, {} edges / CM {}, reduced {} / CM {}; train {:.1} s (CPU {:.1} s), eval {:.1} s",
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
            ))
        }
    };
    let with_qualitative = !a.no_qualitative && table == TableChoice::All;
    let grid = shard::grid(&plan, &sets, opts.seeds, with_qualitative);
    let spec = shard_spec.unwrap_or(ShardSpec { index: 1, count: 1 });
    let costs: Vec<f64> = grid.iter().map(|&i| shard::item_cost(i, &plan)).collect();
    let mine: Vec<usize> = shard::assign(&costs, spec.count)
        .into_iter()
        .enumerate()
        .filter(|&(_, s)| s + 1 == spec.index)
        .map(|(i, _)| i)
        .collect();
    if shard_spec.is_some() {
        eprintln!(
            "shard {spec}: {} of {} grid items (rough cost {:.0} of {:.0})",
            mine.len(),
            grid.len(),
            mine.iter().map(|&i| costs[i]).sum::<f64>(),
            costs.iter().sum::<f64>()
        );
    }
    let row_jobs: Vec<study::Job> = mine
        .iter()
        .filter_map(|&i| match grid[i] {
            Item::Row(j) => Some(j),
            _ => None,
        })
        .collect();
    let rows = study::run_jobs(&plan, &sets, &row_jobs, &opts, &progress)?;
    if let Some(pb) = bar.get() {
        pb.finish_and_clear();
    }
    if opts.resume {
        let back = rows.iter().filter(|r| r.resumed).count();
        eprintln!(
            "resumed: {back} of {} rows read back from {}",
            rows.len(),
            a.out.display()
        );
    }
    let mut sampling = Vec::new();
    for &i in &mine {
        if let Item::Sampling(d) = grid[i] {
            let set = &sets[d];
            eprintln!(
                "RRT-Connect on the queries of the {} data (replicate {}) ...",
                set.name, set.replicate
            );
            sampling.push(study::sampling::baseline(
                &set.data,
                &set.name,
                set.replicate,
                opts.eval.queries,
                opts.eval.query_seed,
            ));
        }
    }
    let mut qualitative = Vec::new();
    for &i in &mine {
        if let Item::Qualitative(d) = grid[i] {
            let set = &sets[d];
            eprintln!("qualitative experiment on the {} data ...", set.name);
            qualitative.push(study::qualitative::run(
                &set.name,
                &set.data,
                a.measures.query_seed,
                opts.jobs,
                &a.out,
            )?);
        }
    }
    machine.load_end = study::load_average();
    let report = StudyReport {
        command: std::env::args().collect::<Vec<_>>().join(" "),
        data: sets
            .iter()
            .filter(|s| s.replicate == 0)
            .map(|s| (s.name.clone(), s.info.clone()))
            .collect(),
        data_seeds: match &a.data {
            Some(_) => Vec::new(),
            None => (0..data_seeds).map(data_seed).collect(),
        },
        seeds: opts.seeds,
        qualitative,
        sampling,
        eval: opts.eval,
        runs_override: opts.runs,
        quick: a.quick,
        machine,
        rows,
        skipped: plan.skipped.clone(),
        seconds: began.elapsed().as_secs_f64(),
        cpu_seconds: study::process_cpu_seconds(),
        shards: Vec::new(),
    };
    if let Some(spec) = shard_spec {
        let file = ShardFile {
            format: shard::FORMAT.into(),
            version: shard::VERSION,
            build: shard::build_id().to_string(),
            config: config(&a, &opts, data_seeds, &sets),
            shard: spec,
            grid: grid.iter().map(|&i| shard::key(i, &plan, &sets)).collect(),
            items: mine,
            report,
        };
        let path = file.write(&a.out)?;
        eprintln!(
            "wrote shard {spec} to {} ({:.1} s); when every shard is done: sonnplan study merge DIR... (each shard's --out)",
            path.display(),
            file.report.seconds
        );
        return Ok(());
    }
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

/// What must be equal for shards to merge: every option that changes a result, and the
/// digest of every data set.
fn config(a: &Args, opts: &StudyOptions, data_seeds: u32, sets: &[DataSet]) -> ShardConfig {
    let mut o = std::collections::BTreeMap::new();
    let mut put = |k: &str, v: String| {
        o.insert(k.to_string(), v);
    };
    put("data-style", a.data_style.clone());
    put("seeds", opts.seeds.to_string());
    put("data-seeds", data_seeds.to_string());
    put("quick", a.quick.to_string());
    put("trajectories", format!("{:?}", a.trajectories));
    put("runs", format!("{:?}", opts.runs));
    put("queries", opts.eval.queries.to_string());
    put("query-seed", opts.eval.query_seed.to_string());
    put("max-snap", opts.eval.max_snap.to_string());
    put("cm", opts.eval.cm.to_string());
    put("qualitative", (!a.no_qualitative).to_string());
    for s in sets {
        put(
            &format!("data/{}/d{}", s.name, s.replicate),
            format!("{:016x}", s.data.digest()),
        );
    }
    ShardConfig {
        table: a.table.clone(),
        models: a.models.clone(),
        options: o,
    }
}
