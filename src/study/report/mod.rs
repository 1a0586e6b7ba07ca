//! `study.md`: the two tables, ours beside the paper's ([`markdown`], with the shared
//! cell formats here), then the sections [`readings`], [`hypotheses`] and [`qualitative`].

mod hypotheses;
mod qualitative;
mod readings;
mod sampling;

use std::fmt::Write;

use super::{paper, RowResult, StudyReport, TableId};
use crate::sonn::ModelKind;
use hypotheses::hypotheses;
use qualitative::qualitative;
use readings::readings;
use sampling::sampling;

/// How the paper (and this report) writes a model's name.
pub fn display_name(kind: ModelKind) -> &'static str {
    match kind {
        ModelKind::Som => "SOM",
        ModelKind::Ng => "NG",
        ModelKind::Mng => "MNG",
        ModelKind::Msom => "MSOM",
        ModelKind::GammaSom => "γ-SOM",
        ModelKind::Gng => "GNG",
        ModelKind::Mgng => "MGNG",
        ModelKind::GammaGng => "γ-GNG",
        ModelKind::Sgng => "SGNG",
    }
}

fn num(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.digits$}"),
        _ => "–".into(),
    }
}

fn con_cm(edges: Option<u32>, cm: Option<f64>) -> String {
    match edges {
        Some(e) => format!("{e} / {}", num(cm, 2)),
        None => "–".into(),
    }
}

fn train_time(r: &RowResult) -> String {
    format!("{:.1} ({:.1})", r.train_seconds, r.train_cpu_seconds)
}

/// The path measures of the graph the service would serve: the reduced graph, but the
/// SOM family's lattice unreduced (SPEC §11 and the paper reduce grown and ranked
/// networks only).
fn served(r: &RowResult) -> &crate::metrics::PathStats {
    if matches!(
        r.model,
        ModelKind::Som | ModelKind::Msom | ModelKind::GammaSom
    ) {
        &r.evaluation.paths_unreduced
    } else {
        &r.evaluation.paths
    }
}

fn paths(r: &RowResult) -> String {
    let p = served(r);
    format!(
        "{:.0} % · {} · {}° · {} µs",
        p.success_rate * 100.0,
        num(Some(p.resolution_median), 0),
        num(Some(p.max_jump_deg_median), 1),
        num(Some(p.plan_us_median), 0)
    )
}

fn ours(r: &RowResult) -> [String; 4] {
    let e = &r.evaluation;
    [
        e.neurons.to_string(),
        num(Some(e.qe), 4),
        con_cm(Some(e.edges as u32), e.cm),
        con_cm(e.edges_reduced.map(|r| r as u32), e.cm_reduced),
    ]
}

fn theirs(r: &RowResult) -> [String; 4] {
    match &r.paper {
        Some(p) => [
            p.neurons.to_string(),
            num(Some(p.qe), 4),
            con_cm(Some(p.edges), Some(p.cm)),
            con_cm(p.edges_reduced, p.cm_reduced),
        ],
        None => std::array::from_fn(|_| "–".to_string()),
    }
}

fn param(r: &RowResult, key: &str) -> String {
    match r.params.get(key) {
        Some(serde_json::Value::String(s)) => s.clone(),
        Some(v) => v.to_string(),
        None => "–".into(),
    }
}

fn pct(v: f64) -> String {
    if v.is_finite() {
        format!("{:.1} %", v * 100.0)
    } else {
        "–".into()
    }
}

/// Share of the edges the 10° reduction removed.
fn removed(r: &RowResult) -> f64 {
    let e = &r.evaluation;
    match e.edges_reduced {
        Some(red) if e.edges > 0 => (e.edges - red) as f64 / e.edges as f64,
        _ => f64::NAN,
    }
}

fn per_neuron(edges: f64, neurons: f64) -> f64 {
    if neurons > 0.0 {
        edges / neurons
    } else {
        f64::NAN
    }
}

/// The four shape figures of a row: QE, edges per neuron, removed share, CM.
fn shape(r: &RowResult) -> [f64; 4] {
    let e = &r.evaluation;
    [
        e.qe,
        per_neuron(e.edges as f64, e.neurons as f64),
        removed(r),
        e.cm.unwrap_or(f64::NAN),
    ]
}

fn paper_shape(p: &paper::PaperRow) -> [f64; 4] {
    [
        p.qe,
        per_neuron(p.edges as f64, p.neurons as f64),
        p.edges_reduced
            .map_or(f64::NAN, |red| (p.edges - red) as f64 / p.edges as f64),
        p.cm,
    ]
}

/// Mean |ln(ours / paper)| over the figures both have: 0 = the paper's shape.
/// Where `paper` lies relative to `ours` (the data sets' values): `below both`,
/// `between`, `above both`, or `–` when a value is missing.
fn position(paper: f64, ours: &[f64]) -> &'static str {
    if !paper.is_finite() || ours.len() < 2 || ours.iter().any(|v| !v.is_finite()) {
        return "–";
    }
    let lo = ours.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = ours.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if paper < lo {
        "below both"
    } else if paper > hi {
        "above both"
    } else {
        "between"
    }
}

fn fmt_shape(v: &[f64; 4]) -> String {
    format!(
        "{} · {} · {} · {}",
        num(Some(v[0]), 4),
        num(Some(v[1]), 2),
        pct(v[2]),
        num(Some(v[3]), 1)
    )
}

/// [`fmt_shape`] with QE / span after the QE.
fn fmt_shape_span(v: &[f64; 4], span: f64) -> String {
    format!(
        "{} ({}) · {} · {} · {}",
        num(Some(v[0]), 4),
        num(Some(v[0] / span), 4),
        num(Some(v[1]), 2),
        pct(v[2]),
        num(Some(v[3]), 1)
    )
}

fn label(r: &RowResult) -> String {
    match r.table {
        TableId::GngParams => format!("GNG {}", r.id),
        TableId::Models => display_name(r.model).to_string(),
        TableId::Readings => r.id.clone(),
    }
}

/// The row a reading's ratios are taken against (same data set), and its paper row.
fn reference_of(id: &str) -> &'static str {
    match id {
        "gng-1.6-block-second" => "gng-params/1.4",
        "gng-9.1-block-second" => "gng-params/9.3",
        "gng-9.2-block-second" => "gng-params/9.4",
        "msom-entropy-alpha" => "models/gamma-som",
        _ => "models/gng",
    }
}

fn paper_of(label: &str) -> Option<paper::PaperRow> {
    let (table, id) = label.split_once('/')?;
    match table {
        "gng-params" => paper::gng_param_row(id),
        "models" => id.parse().ok().and_then(paper::comparison_row),
        _ => None,
    }
}

/// The Markdown report; `png` is the picture's file name (linked, not checked).
pub fn markdown(rep: &StudyReport, png: &str) -> String {
    let mut s = String::new();
    let m = &rep.machine;
    let load = |l: Option<[f64; 3]>| {
        l.map_or("?".into(), |l| {
            format!("{:.2} {:.2} {:.2}", l[0], l[1], l[2])
        })
    };
    let sets: Vec<&str> = rep.data.iter().map(|(n, _)| n.as_str()).collect();
    let _ = writeln!(s, "# The paper's study as one command: `sonnplan study`\n");
    let _ = writeln!(
        s,
        "Generated by `{}` (this page is its `study.md`; every number below comes from that run). \
It trains every row of the paper's two result tables (\"Parameter study for GNG\", \"SONN comparison\") \
and the model readings on every data set, measures each with `sonnplan::metrics::evaluate` (the code of \
`sonnplan eval`), runs the paper's 3-joint, 15-trajectory qualitative experiment, and derives the verdicts \
on the paper's hypotheses H1–H4 from those numbers by the rules stated in each section.\n",
        rep.command
    );
    let _ = writeln!(
        s,
        "```sh\ncargo build --release\n./target/release/sonnplan study --data-style both --seeds 3 --data-seeds 2 --out out/study --docs docs   # regenerates this page\n\
# options: --data F.csv | --data-style paper|planner|both   --table gng-params|models|readings|all\n\
#          --models gng,mgng,..  --queries N  --runs R (not the paper's setting)  --jobs J  --no-cm  --no-qualitative  --json\n\
#          --seeds N (training seeds of the verdict rows)  --data-seeds M (generator seeds)  --trajectories N\n\
#          --quick (CI: 300 trajectories, #R = 1, at most 2 x 2 seeds, 20 queries, no CM)\n\
#          --resume (a stopped run into the same OUT continues: rows written by this build under the same settings are read back)\n```\n\n\
Output in OUT: `data-<set>.csv`, per row `<set>-<table>-<row>.ckpt` (a normal checkpoint for `eval`, `export`, \
`plot`), `.json` and `.row.cbor` (what `--resume` reads back), `study.json` (everything), `study.md` (this page), `study.png`, `qualitative-<set>-*.png`. \
Rows of both data sets run `--jobs` at a time (default: the CPUs), the longest first.\n"
    );
    let _ = writeln!(
        s,
        "**Past one process or machine.** `--shard I/N` (same options otherwise) runs a deterministic \
1/N of the grid — every training (row × data set × training seed), the sampling baseline per data set and \
the qualitative experiment per shown data set, the costliest first to the least loaded shard, computed from the configuration alone — and writes its \
rows as `OUT/shard.cbor` (format `sonnplan-study-shard`, version 1, CBOR (RFC 8949): the build that wrote \
it, every result-changing option and the digest of every data set, its place `I/N`, the whole grid by key, \
the items it ran and their rows; described in `src/study/shard.rs`). `sonnplan study merge DIR...` builds \
`study.json`, this page and the pictures from the shards' directories, and refuses a set of shards that is \
incomplete, names a shard twice, or mixes builds, options, data or split counts (the message names the \
shard and the setting). As a Slurm job array and with GNU parallel (scripts in `scripts/`; neither scheduler \
is installed where this project is tested, so the tests check only the scripts' syntax, `bash -n`, and \
the shard/merge commands themselves on a tiny study):\n\n\
```bash\n\
# Slurm (scripts/study-slurm.sh 8 --data-style both): one array task per shard, the merge after all succeed\n\
array=$(sbatch --parsable --array=1-8 --cpus-per-task=2 \\\n\
  --wrap='./target/release/sonnplan study --data-style both --shard ${{SLURM_ARRAY_TASK_ID}}/8 --jobs 2 --out out/shards/${{SLURM_ARRAY_TASK_ID}}')\n\
sbatch --dependency=afterok:$array --wrap='./target/release/sonnplan study merge $(seq -f out/shards/%g 1 8) --out out/study --docs docs'\n\
\n\
# GNU parallel (scripts/study-parallel.sh 2 --data-style both): N shards here, or over hosts with --sshlogin\n\
parallel --halt now,fail=1 ./target/release/sonnplan study --data-style both --shard {{}}/2 --jobs 1 --out out/shards/{{}} ::: 1 2\n\
./target/release/sonnplan study merge out/shards/1 out/shards/2 --out out/study --docs docs\n\
```\n"
    );
    let _ = writeln!(
        s,
        "Machine: {} CPUs, {}; load average {} at the start, {} at the end (the machine is shared; \
CPU times are the fair figure). Study wall time **{:.0} s**; CPU time of the process {:.0} s \
(user + system, all threads), i.e. at least {:.0} s of wall time on {} idle CPUs.{}\n",
        m.cpus,
        m.cpu_model.as_deref().unwrap_or("unknown CPU"),
        load(m.load_start),
        load(m.load_end),
        rep.seconds,
        rep.cpu_seconds,
        rep.cpu_seconds / m.cpus.max(1) as f64,
        m.cpus,
        rep.runs_override.map_or(String::new(), |r| format!(
            " **#R overridden to {r} for every row** (not the paper's setting)."
        )),
    );
    if !rep.shards.is_empty() {
        let _ = writeln!(
            s,
            "Run as {} shards at the same time, merged by the command above (wall time above: the longest \
shard; CPU time: their sum):\n",
            rep.shards.len()
        );
        for r in &rep.shards {
            let _ = writeln!(
                s,
                "* shard {}: `{}`: {} grid items, wall {:.0} s, CPU {:.0} s, load {} at the start, {} at the end",
                r.shard,
                r.command,
                r.items,
                r.seconds,
                r.cpu_seconds,
                load(r.machine.load_start),
                load(r.machine.load_end)
            );
        }
        s.push('\n');
    }
    if rep.quick {
        let _ = writeln!(
            s,
            "**Quick run** (`--quick`): 300 generated trajectories per data set (20 held out), #R = 1 for \
every row, at most 2 training × 2 data seeds, {} queries, no CM. The tables beside the paper's numbers are \
therefore *not* at the paper's scale (fewer samples, fewer neurons for the grown networks, one run); the \
verdicts' rule, measurements and intervals are the full run's. With #R = 1, GNG 9.3 (2x interpolated) \
gets 4x the adaptation steps of 9.4, so H1's equal-steps comparison does not hold here. The full run is the \
command above without `--quick`.\n",
            rep.eval.queries
        );
    }
    let _ = writeln!(
        s,
        "Columns: QE over all samples of the data set (not interpolated); span = RMS distance of the samples \
to their mean; E/N = edges per neuron; removed = share of edges the 10° Chebyshev reduction removed; \
CM = SPEC §10.3 (mean over reachable neuron pairs of weight distance × hops); \"comp.\" = connected \
components before the reduction; train = wall s (CPU s); paths = {} seeded queries on the served graph (reduced; \
the SOM lattices unreduced): success · median neurons · median largest joint step · median planning time per query. Paper values: `paper.tex`; – = not reported.\n",
        rep.eval.queries
    );

    // Data sets.
    let _ = writeln!(s, "## Data sets\n");
    let _ = writeln!(s, "| set | trajectories | samples | span (rad) | largest sample step | digest | GNG 9.4: QE / span · E/N · removed · CM | GNG 1.1 / 9.4: median edge (Chebyshev) · removed | paper GNG 9.4 |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    let p94 = paper::gng_param_row("9.4").expect("the paper has 9.4");
    for (name, d) in &rep.data {
        let g = rep.row(name, "gng-params/9.4");
        let cell = g.map_or("–".into(), |r| {
            let v = shape(r);
            format!(
                "{} · {} · {} · {}",
                num(Some(v[0] / d.span), 4),
                num(Some(v[1]), 2),
                pct(v[2]),
                num(Some(v[3]), 1)
            )
        });
        let pv = paper_shape(&p94);
        let edge = |l: &str| {
            rep.row(name, l).map_or("–".into(), |r| {
                format!("{}° · {}", num(Some(r.edge_median_deg), 1), pct(removed(r)))
            })
        };
        let _ = writeln!(
            s,
            "| {name} | {} | {} | {:.3} | {}° | `{}` | {} | {} / {} | QE {} · {} · {} · {} |",
            d.trajectories,
            d.samples,
            d.span,
            num(Some(d.max_step_deg), 1),
            d.digest,
            cell,
            edge("gng-params/1.1"),
            edge("gng-params/9.4"),
            num(Some(pv[0]), 4),
            num(Some(pv[1]), 2),
            pct(pv[2]),
            num(Some(pv[3]), 1)
        );
    }
    let _ = writeln!(
        s,
        "\n`paper` = `sonnplan generate --style paper` (lift, via over the barrier, lower; tool down), \
`planner` = `--style planner` (private random vias, varied tool orientation, smoothed piecewise-linear \
joint paths at a constant speed, its own step bound); `given` = `--data`. The paper's span is unknown, so \
its QE / span cannot be formed; QE itself is compared below.\n"
    );
    if sets.len() > 1 {
        let _ = writeln!(
            s,
            "### Per data set, and where the paper's values lie, row by row\n"
        );
        let _ = writeln!(s, "Each cell: QE (QE / span) · E/N · removed · CM; the paper's cell has no span (unknown). \"The paper lies\": for each of QE, E/N, removed and CM, whether the paper's value lies below both data sets' values, between them, or above both; a paper value between the two sets means neither set is \"closer\" as a whole — the paper's data lies between them in that respect.\n");
        let _ = write!(s, "| row | the paper |");
        for n in &sets {
            let _ = write!(s, " data `{n}` |");
        }
        let _ = writeln!(s, " the paper lies: QE · E/N · removed · CM |");
        let _ = writeln!(s, "|---|---|{}---|", "---|".repeat(sets.len()));
        let mut counts = [[0usize; 3]; 4];
        for r in rep
            .table(TableId::GngParams)
            .chain(rep.table(TableId::Models))
            .filter(|r| r.data == sets[0] && r.paper.is_some())
        {
            let p = paper_shape(&r.paper.expect("filtered"));
            let lab = format!("{}/{}", r.table.name(), r.id);
            let _ = write!(s, "| {} | {} |", label(r), fmt_shape(&p));
            let mut ours = Vec::new();
            for n in &sets {
                match rep.row(n, &lab) {
                    Some(o) => {
                        let v = shape(o);
                        ours.push(v);
                        let span = rep
                            .data
                            .iter()
                            .find(|(m, _)| m == n)
                            .map_or(f64::NAN, |(_, i)| i.span);
                        let _ = write!(s, " {} |", fmt_shape_span(&v, span));
                    }
                    None => {
                        let _ = write!(s, " – |");
                    }
                }
            }
            let words: Vec<&str> = (0..4)
                .map(|k| {
                    let vals: Vec<f64> = ours.iter().map(|v| v[k]).collect();
                    let w = position(p[k], &vals);
                    if let Some(i) = ["below both", "between", "above both"]
                        .iter()
                        .position(|x| *x == w)
                    {
                        counts[k][i] += 1;
                    }
                    w
                })
                .collect();
            let _ = writeln!(s, " {} |", words.join(" · "));
        }
        let _ = writeln!(s, "\nThe paper's value lies below both · between · above both sets' values, over these rows:");
        for (k, name) in ["QE", "E/N", "removed", "CM"].iter().enumerate() {
            let c = counts[k];
            let _ = write!(s, " {name} {} · {} · {};", c[0], c[1], c[2]);
        }
        let _ = writeln!(s, "\n");
    }

    for name in &sets {
        let gng: Vec<&RowResult> = rep
            .table(TableId::GngParams)
            .filter(|r| r.data == *name)
            .collect();
        if !gng.is_empty() {
            let _ = writeln!(s, "## Parameter study for GNG — data `{name}`\n");
            let _ = writeln!(s, "| test | #R | norm | #B | int. | #N ours | #N paper | QE ours | QE paper | #Con. / CM ours | #Con. / CM paper | #Red. / CM ours | #Red. / CM paper | removed ours / paper | comp. | train s | paths |");
            let _ = writeln!(
                s,
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
            );
            for r in gng {
                let (o, p) = (ours(r), theirs(r));
                let int = match r.train.interpolate {
                    0 => "no".to_string(),
                    k => format!("{k}x"),
                };
                let pr = r.paper.map_or(f64::NAN, |p| paper_shape(&p)[2]);
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} / {} | {} | {} | {} |",
                    r.id, r.train.runs, param(r, "norm"), param(r, "blocked"), int,
                    o[0], p[0], o[1], p[1], o[2], p[2], o[3], p[3], pct(removed(r)), pct(pr),
                    r.evaluation.components, train_time(r), paths(r)
                );
            }
            s.push('\n');
        }
        let models: Vec<&RowResult> = rep
            .table(TableId::Models)
            .filter(|r| r.data == *name)
            .collect();
        if !models.is_empty() {
            let _ = writeln!(s, "## SONN comparison — data `{name}`\n");
            let _ = writeln!(s, "| model | #N ours | #N paper | QE ours | QE paper | #Con. / CM ours | #Con. / CM paper | #Red. / CM ours | #Red. / CM paper | removed ours / paper | comp. | TE | train s | paths |");
            let _ = writeln!(
                s,
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
            );
            for r in models {
                let (o, p) = (ours(r), theirs(r));
                let pr = r.paper.map_or(f64::NAN, |p| paper_shape(&p)[2]);
                let _ =
                    writeln!(
                    s,
                    "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} / {} | {} | {} | {} | {} |",
                    display_name(r.model), o[0], p[0], o[1], p[1], o[2], p[2], o[3], p[3],
                    pct(removed(r)), pct(pr),
                    r.evaluation.components,
                    num(Some(r.evaluation.te), 3),
                    train_time(r),
                    paths(r)
                );
            }
            s.push('\n');
        }
    }
    if rep
        .rows
        .iter()
        .any(|r| r.model == crate::sonn::ModelKind::Sgng)
    {
        let _ = writeln!(
            s,
            "**SGNG is kept out of every ranking and hypothesis below**: it is SPEC §7's low-confidence \
reconstruction with two private nodes per segment, so it has about twice the other GNG models' nodes \
(paper: fewer, 8968) and a QE that is not comparable. Its rows are reported, not ranked.\n"
        );
    }

    readings(&mut s, rep, &sets);
    hypotheses(&mut s, rep, &sets);
    sampling(&mut s, rep, &sets);
    qualitative(&mut s, rep);

    let no_edges: Vec<&RowResult> = rep
        .rows
        .iter()
        .filter(|r| r.no_edges_reason.is_some() && r.data == sets[0])
        .collect();
    if !no_edges.is_empty() {
        let _ = writeln!(s, "## Notes\n\nNo edges by design:\n");
        for r in no_edges {
            let _ = writeln!(
                s,
                "* {}: {}",
                display_name(r.model),
                r.no_edges_reason.as_deref().unwrap_or_default()
            );
        }
        s.push('\n');
    }
    if !rep.skipped.is_empty() {
        let _ = writeln!(s, "Skipped (not in this build):\n");
        for k in &rep.skipped {
            let _ = writeln!(s, "* {} {}: {}", k.table.name(), k.model, k.reason);
        }
        s.push('\n');
    }
    let _ = writeln!(
        s,
        "![QE, edges and CM per row on the `{}` data, ours (blue) vs the paper (orange)]({png})",
        sets.first().copied().unwrap_or("")
    );
    s
}
