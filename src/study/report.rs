//! `study.md`: the two tables, ours beside the paper's.

use std::fmt::Write;

use super::{paper, RowResult, StudyReport, TableId, READINGS};
use crate::sonn::ModelKind;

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

fn paths(r: &RowResult) -> String {
    let p = &r.evaluation.paths;
    format!(
        "{:.0} % · {} · {}°",
        p.success_rate * 100.0,
        num(Some(p.resolution_median), 0),
        num(Some(p.max_jump_deg_median), 1)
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
fn distance(o: &[f64; 4], p: &[f64; 4]) -> f64 {
    let v: Vec<f64> = o
        .iter()
        .zip(p)
        .filter(|(a, b)| a.is_finite() && b.is_finite() && **a > 0.0 && **b > 0.0)
        .map(|(a, b)| (a / b).ln().abs())
        .collect();
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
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

/// A verdict line and the reason.
struct Verdict {
    word: &'static str,
    why: String,
}

fn verdict(holds: Option<bool>, why: String) -> Verdict {
    Verdict {
        word: match holds {
            Some(true) => "holds",
            Some(false) => "does not hold",
            None => "cannot be tested",
        },
        why,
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
        "```sh\ncargo build --release\n./target/release/sonnplan study --out out/study --docs docs   # regenerates this page\n\
# options: --data F.csv | --data-style paper|planner|both   --table gng-params|models|readings|all\n\
#          --models gng,mgng,..  --queries N  --runs R (not the paper's setting)  --jobs J  --no-cm  --no-qualitative  --json\n```\n\n\
Output in OUT: `data-<set>.csv`, per row `<set>-<table>-<row>.ckpt` (a normal checkpoint for `eval`, `export`, \
`plot`) and `.json`, `study.json` (everything), `study.md` (this page), `study.png`, `qualitative-<set>-*.png`. \
Rows of both data sets run `--jobs` at a time (default: the CPUs), the longest first.\n"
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
    let _ = writeln!(
        s,
        "Columns: QE over all samples of the data set (not interpolated); span = RMS distance of the samples \
to their mean; E/N = edges per neuron; removed = share of edges the 10° Chebyshev reduction removed; \
CM = SPEC §10.3 (mean over reachable neuron pairs of weight distance × hops); \"comp.\" = connected \
components before the reduction; train = wall s (CPU s); paths = {} seeded queries on the reduced graph: \
success · median neurons · median largest joint step. Paper values: `paper.tex`; – = not reported.\n",
        rep.eval.queries
    );

    // Data sets.
    let _ = writeln!(s, "## Data sets\n");
    let _ = writeln!(s, "| set | trajectories | samples | span (rad) | digest | GNG 9.4: QE / span · E/N · removed · CM | paper GNG 9.4 |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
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
        let _ = writeln!(
            s,
            "| {name} | {} | {} | {:.3} | `{}` | {} | QE {} · {} · {} · {} |",
            d.trajectories,
            d.samples,
            d.span,
            d.digest,
            cell,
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
            "### Per data set, and which set is closer to the paper, row by row\n"
        );
        let _ = writeln!(s, "Each cell: QE (QE / span) · E/N · removed · CM; the paper's cell has no span (unknown). Distance = mean |ln(ours / paper)| over QE, E/N, removed and CM (0 = the paper's numbers); the closer set has the smaller distance.\n");
        let _ = write!(s, "| row | the paper |");
        for n in &sets {
            let _ = write!(s, " data `{n}` (distance) |");
        }
        let _ = writeln!(s, " closer |");
        let _ = writeln!(s, "|---|---|{}---|", "---|".repeat(sets.len()));
        let mut wins = vec![0usize; sets.len()];
        for r in rep
            .rows
            .iter()
            .filter(|r| r.data == sets[0] && r.paper.is_some() && r.table != TableId::Readings)
        {
            let p = paper_shape(&r.paper.expect("filtered"));
            let lab = format!("{}/{}", r.table.name(), r.id);
            let mut best = (f64::INFINITY, usize::MAX);
            let _ = write!(s, "| {} | {} |", label(r), fmt_shape(&p));
            for (k, n) in sets.iter().enumerate() {
                match rep.row(n, &lab) {
                    Some(o) => {
                        let v = shape(o);
                        let d = distance(&v, &p);
                        if d < best.0 {
                            best = (d, k);
                        }
                        let span = rep
                            .data
                            .iter()
                            .find(|(m, _)| m == n)
                            .map_or(f64::NAN, |(_, i)| i.span);
                        let _ = write!(s, " {} ({:.2}) |", fmt_shape_span(&v, span), d);
                    }
                    None => {
                        let _ = write!(s, " – |");
                    }
                }
            }
            let c = if best.1 == usize::MAX {
                "–"
            } else {
                wins[best.1] += 1;
                sets[best.1]
            };
            let _ = writeln!(s, " {c} |");
        }
        let _ = writeln!(
            s,
            "\nCloser in {}.\n",
            sets.iter()
                .zip(&wins)
                .map(|(n, w)| format!("{w} rows: {n}"))
                .collect::<Vec<_>>()
                .join("; ")
        );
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
                r.no_edges_reason.unwrap_or_default()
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

fn ratio(a: f64, b: f64) -> f64 {
    if b != 0.0 && a.is_finite() && b.is_finite() {
        a / b
    } else {
        f64::NAN
    }
}

fn closer(ours: f64, base: f64, paper: f64) -> &'static str {
    let d = |x: f64| (x / paper).ln().abs();
    if !(ours > 0.0 && base > 0.0 && paper > 0.0) {
        "–"
    } else if d(ours) + 1e-12 < d(base) {
        "yes"
    } else {
        "no"
    }
}

fn readings(s: &mut String, rep: &StudyReport, sets: &[&str]) {
    if rep.table(TableId::Readings).next().is_none() {
        return;
    }
    let _ = writeln!(s, "## Model readings\n");
    let _ = writeln!(
        s,
        "Each reading changes one rule of a model (preset `configs/presets/<reading>.toml`) and is compared \
with the same model's row as specified (the baseline). Ratios are against a reference row of the same data \
set (GNG for the GNG family, the unblocked GNG test for the blocking rows, γ-SOM for MSOM), so that they \
can be put beside the paper's ratios of the same rows. \"toward paper\" = the reading's ratio is nearer \
the paper's (in |ln|) than the baseline's: edges · CM · QE.\n"
    );
    // Per reading and data set: ratios toward the paper (of 3), distance of the reading's
    // and of the baseline's ratios to the paper's.
    let mut found: Vec<(&str, &str, usize, f64, f64)> = Vec::new();
    for name in sets {
        let _ = writeln!(s, "### Readings — data `{name}`\n");
        let _ = writeln!(s, "| reading | question | #N | QE | #Con. / CM | removed | comp. | TE | ÷ ref: edges · CM · QE | baseline ÷ ref | paper ÷ ref | toward paper |");
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|");
        for r in rep.table(TableId::Readings).filter(|r| r.data == *name) {
            let Some(info) = r.reading else { continue };
            let refl = reference_of(&r.id);
            let (Some(rf), Some(base)) = (rep.row(name, refl), rep.row(name, info.baseline)) else {
                continue;
            };
            let tri = |x: &RowResult| {
                [
                    ratio(x.evaluation.edges as f64, rf.evaluation.edges as f64),
                    ratio(
                        x.evaluation.cm.unwrap_or(f64::NAN),
                        rf.evaluation.cm.unwrap_or(f64::NAN),
                    ),
                    ratio(x.evaluation.qe, rf.evaluation.qe),
                ]
            };
            let (o, b) = (tri(r), tri(base));
            let p = match (paper_of(info.baseline), paper_of(refl)) {
                (Some(pb), Some(pr)) => [
                    ratio(pb.edges as f64, pr.edges as f64),
                    ratio(pb.cm, pr.cm),
                    ratio(pb.qe, pr.qe),
                ],
                _ => [f64::NAN; 3],
            };
            let f = |v: [f64; 3]| {
                format!(
                    "{} · {} · {}",
                    num(Some(v[0]), 2),
                    num(Some(v[1]), 2),
                    num(Some(v[2]), 2)
                )
            };
            let toward = (0..3)
                .filter(|&k| closer(o[k], b[k], p[k]) == "yes")
                .count();
            found.push((r.id.as_str(), name, toward, dist3(&o, &p), dist3(&b, &p)));
            let e = &r.evaluation;
            let _ = writeln!(
                s,
                "| `{}` | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} · {} · {} |",
                r.id,
                info.question,
                e.neurons,
                num(Some(e.qe), 4),
                con_cm(Some(e.edges as u32), e.cm),
                pct(removed(r)),
                e.components,
                num(Some(e.te), 3),
                f(o),
                f(b),
                f(p),
                closer(o[0], b[0], p[0]),
                closer(o[1], b[1], p[1]),
                closer(o[2], b[2], p[2]),
            );
        }
        s.push('\n');
    }
    reading_verdicts(s, sets, &found);
    let _ = writeln!(
        s,
        "Readings run: {}.\n",
        READINGS
            .iter()
            .map(|r| format!("`{}`", r.0))
            .collect::<Vec<_>>()
            .join(", ")
    );
}

/// Mean |ln(a / b)| over the finite, positive pairs (0 = equal ratios).
fn dist3(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let v: Vec<f64> = a
        .iter()
        .zip(b)
        .filter(|(x, y)| x.is_finite() && y.is_finite() && **x > 0.0 && **y > 0.0)
        .map(|(x, y)| (x / y).ln().abs())
        .collect();
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// One verdict per reading over all data sets, then which reading comes closest to the
/// paper's MGNG, and the γ-GNG insertion decision with its evidence.
fn reading_verdicts(s: &mut String, sets: &[&str], found: &[(&str, &str, usize, f64, f64)]) {
    let _ = writeln!(s, "### Readings: verdicts\n");
    let _ = writeln!(s, "Rule: a reading *moves toward the paper* if at least 2 of its 3 ratios (edges, CM, QE, each ÷ the reference row) are nearer the paper's than the baseline's on every data set; it *does not* if at most 1 is on every data set; otherwise the result *depends on the data set*. Distance = mean |ln(ratio / paper's ratio)|, reading vs baseline.\n");
    let _ = write!(s, "| reading | question |");
    for n in sets {
        let _ = write!(s, " data `{n}`: toward · distance (baseline) |");
    }
    let _ = writeln!(s, " verdict |");
    let _ = writeln!(s, "|---|---|{}---|", "---|".repeat(sets.len()));
    for (id, question, _, _) in READINGS {
        let mine: Vec<&(&str, &str, usize, f64, f64)> =
            found.iter().filter(|f| f.0 == id).collect();
        if mine.is_empty() {
            continue;
        }
        let _ = write!(s, "| `{id}` | {question} |");
        for n in sets {
            match mine.iter().find(|f| f.1 == *n) {
                Some(f) => {
                    let _ = write!(s, " {}/3 · {:.2} ({:.2}) |", f.2, f.3, f.4);
                }
                None => {
                    let _ = write!(s, " – |");
                }
            }
        }
        let word = if mine.len() < sets.len() {
            "cannot be judged (not run on every data set)"
        } else if mine.iter().all(|f| f.2 >= 2) {
            "moves toward the paper"
        } else if mine.iter().all(|f| f.2 <= 1) {
            "does not move toward the paper"
        } else {
            "depends on the data set"
        };
        let _ = writeln!(s, " {word} |");
    }
    s.push('\n');
    for n in sets {
        let best = found
            .iter()
            .filter(|f| f.1 == *n && f.0.starts_with("mgng-"))
            .min_by(|a, b| a.3.total_cmp(&b.3));
        if let Some(b) = best {
            let _ = writeln!(
                s,
                "Closest to the paper's MGNG ratios on data `{n}`: `{}` (distance {:.2}, the specified MGNG {:.2}).",
                b.0, b.3, b.4
            );
        }
    }
    s.push('\n');
    // The decision change: γ-GNG inserts by Fritzke errors.
    let rows: Vec<&(&str, &str, usize, f64, f64)> = found
        .iter()
        .filter(|f| f.0 == "gamma-gng-win-counter")
        .collect();
    if rows.len() == sets.len() && !rows.is_empty() {
        let _ = writeln!(
            s,
            "### Spec decision change: γ-GNG inserts by Fritzke errors\n"
        );
        let _ = writeln!(s, "SPEC §6/§13.17 made γ-GNG grow like MGNG (win counters), so that K = 1 is MGNG. The default is now `insertion = \"gng-error\"` (Fritzke's error `e_r += d_r`, §4's insertion); `configs/presets/gamma-gng-win-counter.toml` keeps the former rule. Evidence, from this run: distance of γ-GNG's ratios to GNG (edges, CM, QE) from the paper's γ-GNG ÷ GNG ratios.\n");
        let _ = writeln!(s, "| data | `gng-error` (models/gamma-gng) | `win-counter` (readings/gamma-gng-win-counter) | closer |");
        let _ = writeln!(s, "|---|---|---|---|");
        let mut all = true;
        for f in &rows {
            // f.3 = the reading (win counter), f.4 = its baseline (the new default).
            let better = f.4 < f.3;
            all &= better;
            let _ = writeln!(
                s,
                "| `{}` | {:.2} | {:.2} | {} |",
                f.1,
                f.4,
                f.3,
                if better { "gng-error" } else { "win-counter" }
            );
        }
        let _ = writeln!(
            s,
            "\nDecision: {}\n",
            if all {
                "kept: `gng-error` is closer to the paper's γ-GNG on every data set (ratios in the readings tables above)."
            } else {
                "not supported by this run: `win-counter` is as close or closer on some data set; reconsider the default."
            }
        );
    }
}

const GNG_FAMILY: [&str; 3] = ["models/gng", "models/mgng", "models/gamma-gng"];
const SOM_FAMILY: [&str; 3] = ["models/som", "models/msom", "models/gamma-som"];

fn rows_of<'a>(rep: &'a StudyReport, set: &str, labels: &[&str]) -> Vec<&'a RowResult> {
    labels.iter().filter_map(|l| rep.row(set, l)).collect()
}

fn names(rows: &[&RowResult], v: impl Fn(&RowResult) -> f64, digits: usize) -> String {
    rows.iter()
        .map(|r| format!("{} {}", label(r), num(Some(v(r)), digits)))
        .collect::<Vec<_>>()
        .join(", ")
}

fn all_sets(per_set: &[Option<bool>]) -> Option<bool> {
    if per_set.is_empty() || per_set.iter().any(|v| v.is_none()) {
        None
    } else {
        Some(per_set.iter().all(|v| *v == Some(true)))
    }
}

fn write_verdict(s: &mut String, v: &Verdict) {
    let _ = writeln!(s, "\nVerdict: {}\n\nWhy: {}\n", v.word, v.why);
}

fn hypotheses(s: &mut String, rep: &StudyReport, sets: &[&str]) {
    let _ = writeln!(s, "## The paper's hypotheses\n");
    let _ = writeln!(s, "Each verdict is computed from the tables of this run by the rule given; \"holds\" needs the rule to hold on every data set, so a data-set-dependent result does not hold. SGNG is left out (see above).\n");

    // H1
    let _ = writeln!(s, "### H1\n");
    let _ = writeln!(s, "*Densely sampled input sequences cause clustering as the same BMU is chosen for many iterations. Thus, sparser sampled data should be preferred.* Paper: does not hold (\"any clustering of neurons for denser sampled input data … could not be observed\"; dense data prevents splits; 9.3, 2x interpolated, QE 0.0439 vs 9.4, 4 runs, 0.0436).\n");
    let _ = writeln!(s, "Rule: holds if the dense training is worse in QE than the sparse one with about the same number of steps, in both comparisons: full scale (9.3: 2x interpolation, R = 1, vs 9.4: R = 4) and the 15-trajectory, 3-joint experiment (4 interpolation passes vs none, 70,000 steps each). Components (splits) and the share of consecutive samples with the same BMU are reported.\n");
    let _ = writeln!(s, "| data | 9.4 sparse: QE · comp. · same BMU | 9.3 dense: QE · comp. · same BMU | 15 traj. sparse: QE · comp. · same BMU | 15 traj. dense: QE · comp. · same BMU | dense worse? |");
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    let _ = writeln!(
        s,
        "| the paper (its numbers and claim) | 0.0436 · – · – | 0.0439 · – · – | splits (figure) | no splits (figure) | no |"
    );
    let mut per = Vec::new();
    for name in sets {
        let a = rep.row(name, "gng-params/9.4");
        let b = rep.row(name, "gng-params/9.3");
        let q = rep.qualitative.iter().find(|q| q.data == *name);
        let cell = |r: Option<&RowResult>| {
            r.map_or("–".into(), |r| {
                format!(
                    "{} · {} · {}",
                    num(Some(r.evaluation.qe), 4),
                    r.evaluation.components,
                    pct(r.evaluation.sequence.same)
                )
            })
        };
        let qrow = |input: &str| {
            q.and_then(|q| {
                q.rows
                    .iter()
                    .find(|r| r.model == crate::sonn::ModelKind::Gng && r.input == input)
            })
        };
        let qcell = |input: &str| {
            qrow(input).map_or("–".into(), |r| {
                format!(
                    "{} · {} · {}",
                    num(Some(r.qe), 4),
                    r.components,
                    pct(r.same)
                )
            })
        };
        let full = match (a, b) {
            (Some(a), Some(b)) => Some(b.evaluation.qe > a.evaluation.qe),
            _ => None,
        };
        let small = match (qrow("sparse"), qrow("dense")) {
            (Some(sp), Some(de)) => Some(de.qe > sp.qe),
            _ => None,
        };
        let v = match (full, small) {
            (Some(x), Some(y)) => Some(x && y),
            _ => None,
        };
        per.push(v);
        let _ = writeln!(
            s,
            "| data `{name}` | {} | {} | {} | {} | {} |",
            cell(a),
            cell(b),
            qcell("sparse"),
            qcell("dense"),
            match (full, small) {
                (Some(x), Some(y)) => format!(
                    "full {} · 15 traj. {}",
                    if x { "yes" } else { "no" },
                    if y { "yes" } else { "no" }
                ),
                _ => "–".into(),
            }
        );
    }
    let h1 = all_sets(&per);
    write_verdict(s, &verdict(h1, match h1 {
        Some(true) => "the dense trainings have the worse QE in both comparisons on every data set.".into(),
        Some(false) => "on at least one data set the dense training is not worse in QE (see the last column), so dense sampling does not make the network cluster; as in the paper, sparse data is not to be preferred.".into(),
        None => "the rows 9.3/9.4 or the qualitative experiment were not run.".into(),
    }));

    // H2
    let _ = writeln!(s, "### H2\n");
    let _ = writeln!(s, "*SONN models considering temporal context learn a better path preservation than versions which do not.* Paper: does not hold (\"The basic GNG showed similar or even better path preservation than all models with temporal context\").\n");
    let _ = writeln!(s, "Measure: path preservation = share of consecutive training samples whose nearest neurons are the same or adjacent in the graph (`sequence.adjacent`), over every trajectory of the data set; and the share more than 3 hops apart or disconnected (`far`). Rule: holds if every context model has a higher `adjacent` than its context-free counterpart (MGNG, γ-GNG vs GNG; MSOM, γ-SOM vs SOM) on every data set.\n");
    let _ = writeln!(s, "| data | GNG family: adjacent (far) | SOM family: adjacent (far) | context better everywhere? |");
    let _ = writeln!(s, "|---|---|---|---|");
    let _ = writeln!(
        s,
        "| the paper (its numbers and claim) | GNG similar or better than MGNG, γ-GNG (figure) | – | no |"
    );
    let mut per = Vec::new();
    for name in sets {
        let g = rows_of(rep, name, &GNG_FAMILY);
        let o = rows_of(rep, name, &SOM_FAMILY);
        let cell = |rows: &[&RowResult]| {
            rows.iter()
                .map(|r| {
                    format!(
                        "{} {} ({})",
                        label(r),
                        pct(r.evaluation.sequence.adjacent),
                        pct(r.evaluation.sequence.far)
                    )
                })
                .collect::<Vec<_>>()
                .join(", ")
        };
        let better = |rows: &[&RowResult]| -> Option<bool> {
            let (base, rest) = rows.split_first()?;
            if rest.is_empty() {
                return None;
            }
            Some(
                rest.iter()
                    .all(|r| r.evaluation.sequence.adjacent > base.evaluation.sequence.adjacent),
            )
        };
        let v = match (better(&g), better(&o)) {
            (Some(a), Some(b)) => Some(a && b),
            (Some(a), None) | (None, Some(a)) => Some(a),
            _ => None,
        };
        per.push(v);
        let _ = writeln!(
            s,
            "| data `{name}` | {} | {} | {} |",
            cell(&g),
            cell(&o),
            v.map_or("–", |v| if v { "yes" } else { "no" })
        );
    }
    let h2 = all_sets(&per);
    write_verdict(s, &verdict(h2, match h2 {
        Some(true) => "every context model follows the trajectories better than its context-free counterpart on every data set.".into(),
        Some(false) => "at least one context model preserves the trajectories worse than its context-free counterpart on some data set (table).".into(),
        None => "the model comparison rows were not run.".into(),
    }));

    // H3
    let _ = writeln!(s, "### H3\n");
    let _ = writeln!(s, "*The reason why GNG based models produce shorter paths in comparison to SOM based models is that GNGs establish many long connections which lead to shorter paths but also to large joint angle jumps.* Paper: does not hold (SOM paths are long because the SOMs are folded; GNG paths are shorter without many jumps).\n");
    let _ = writeln!(s, "Measure: {} seeded start/goal queries per row, planned with the wavefront on the unreduced and on the reduced graph: median path length (rad), median detour = length / straight line between the path's end neurons, median detour over the best path = length / the shortest path between the same neurons in the same graph (Dijkstra, Euclidean edge lengths), steps above 10° per path. Rule: holds if (a) every GNG-family model's median path is shorter than every SOM-family model's on the unreduced graph, (b) the GNG family has more steps above 10° per path than the SOM family, and (c) without its long edges (reduced graph) the GNG family's paths are no longer shorter; on every data set.\n", rep.eval.queries);
    let _ = writeln!(s, "| data | model | unreduced: length · detour · detour/best · >10° per path · largest step | reduced: length · detour · detour/best · >10° per path |");
    let _ = writeln!(s, "|---|---|---|---|");
    let _ = writeln!(s, "| the paper (its claim) | GNG family vs SOM family | GNG paths shorter than SOM paths, without many large joint jumps; SOM paths long because the maps fold (text, no numbers) | – |");
    let mut per = Vec::new();
    for name in sets {
        let g = rows_of(rep, name, &GNG_FAMILY);
        let o = rows_of(rep, name, &SOM_FAMILY);
        for r in g.iter().chain(o.iter()) {
            let u = &r.evaluation.paths_unreduced;
            let d = &r.evaluation.paths;
            let _ = writeln!(
                s,
                "| data `{name}` | {} | {} · {} · {} · {} · {}° | {} · {} · {} · {} |",
                label(r),
                num(Some(u.length_median), 2),
                num(Some(u.detour_median), 2),
                num(Some(u.detour_best_median), 2),
                num(Some(u.jumps_over_10deg_mean), 2),
                num(Some(u.max_jump_deg_median), 1),
                num(Some(d.length_median), 2),
                num(Some(d.detour_median), 2),
                num(Some(d.detour_best_median), 2),
                num(Some(d.jumps_over_10deg_mean), 2)
            );
        }
        if g.is_empty() || o.is_empty() {
            per.push(None);
            continue;
        }
        let maxf = |rows: &[&RowResult], f: &dyn Fn(&RowResult) -> f64| {
            rows.iter().map(|r| f(r)).fold(f64::NEG_INFINITY, f64::max)
        };
        let minf = |rows: &[&RowResult], f: &dyn Fn(&RowResult) -> f64| {
            rows.iter().map(|r| f(r)).fold(f64::INFINITY, f64::min)
        };
        let len_u = |r: &RowResult| r.evaluation.paths_unreduced.length_median;
        let len_r = |r: &RowResult| r.evaluation.paths.length_median;
        let jumps = |r: &RowResult| r.evaluation.paths_unreduced.jumps_over_10deg_mean;
        let a = maxf(&g, &len_u) < minf(&o, &len_u);
        let b = minf(&g, &jumps) > maxf(&o, &jumps);
        let c = maxf(&g, &len_r) >= minf(&o, &len_r);
        let _ = writeln!(s, "| data `{name}` | rule | (a) GNG family shorter: {} · (b) more jumps: {} | (c) shortness gone without long edges: {} |", if a {"yes"} else {"no"}, if b {"yes"} else {"no"}, if c {"yes"} else {"no"});
        per.push(Some(a && b && c));
    }
    let h3 = all_sets(&per);
    write_verdict(s, &verdict(h3, match h3 {
        Some(true) => "GNG-family paths are shorter, jump more, and lose their advantage without the long edges, on every data set.".into(),
        Some(false) => "on at least one data set one of (a)–(c) fails (rule rows of the table): the GNG family's shorter paths do not come from many long, jumping connections.".into(),
        None => "the model comparison rows were not run.".into(),
    }));

    // H4
    let _ = writeln!(s, "### H4\n");
    let _ = writeln!(s, "*GNG-based models achieve a better coverage of the input space compared to SOM-based models.* Paper: holds (\"GNG, γ-GNG and SGNG have the best QE and also the best coverage\"; MGNG and MSOM clustered towards the centre; QE GNG 0.0436, MGNG 0.0623, γ-GNG 0.0458 vs MSOM 0.1149, γ-SOM 0.0575).\n");
    let _ = writeln!(s, "Measure: QE (and QE / span) as the coverage figure, as in the paper. Rule: holds if every GNG-family model (GNG, MGNG, γ-GNG) has a lower QE than every SOM-family model (SOM, MSOM, γ-SOM) on every data set.\n");
    let _ = writeln!(
        s,
        "| data | GNG family: QE | SOM family: QE | GNG family better? |"
    );
    let _ = writeln!(s, "|---|---|---|---|");
    let _ = writeln!(s, "| the paper (its numbers and claim) | GNG 0.0436, MGNG 0.0623, γ-GNG 0.0458 | MSOM 0.1149, γ-SOM 0.0575 | no (MGNG 0.0623 > γ-SOM 0.0575; the paper ranks by coverage plots) |");
    let mut per = Vec::new();
    for name in sets {
        let g = rows_of(rep, name, &GNG_FAMILY);
        let o = rows_of(rep, name, &SOM_FAMILY);
        let v = if g.is_empty() || o.is_empty() {
            None
        } else {
            let gmax = g
                .iter()
                .map(|r| r.evaluation.qe)
                .fold(f64::NEG_INFINITY, f64::max);
            let omin = o
                .iter()
                .map(|r| r.evaluation.qe)
                .fold(f64::INFINITY, f64::min);
            Some(gmax < omin)
        };
        per.push(v);
        let _ = writeln!(
            s,
            "| data `{name}` | {} | {} | {} |",
            names(&g, |r| r.evaluation.qe, 4),
            names(&o, |r| r.evaluation.qe, 4),
            v.map_or("–", |v| if v { "yes" } else { "no" })
        );
    }
    let h4 = all_sets(&per);
    write_verdict(s, &verdict(h4, match h4 {
        Some(true) => "every GNG-family model has a lower QE than every SOM-family model on every data set.".into(),
        Some(false) => "on at least one data set some SOM-family model has a QE at or below a GNG-family model's (table).".into(),
        None => "the model comparison rows were not run.".into(),
    }));
}

fn qualitative(s: &mut String, rep: &StudyReport) {
    if rep.qualitative.is_empty() {
        return;
    }
    let _ = writeln!(s, "## Qualitative experiment: 15 trajectories, 3 joints\n");
    let _ = writeln!(s, "As the paper's section \"Qualitative Analysis\": 15 random training trajectories, only q0, q1, q2 (the shoulder joints and the elbow). GNG (test 9.4 constants) trained on the sparse samples and on the samples interpolated 4 times (16×), 70,000 steps each (the paper's figure is named `steps70000`); then the six compared models on the dense data (their paper presets, 70,000 steps; MSOM and γ-SOM on 30×30 maps, since 15 trajectories have fewer distinct samples than 100×100 neurons). Neurons red, edges grey, samples blue. QE, same BMU, adjacent and far are measured on the sparse samples (H1, H2).\n");
    for q in &rep.qualitative {
        let _ = writeln!(
            s,
            "### Data `{}` (trajectories {:?}; {} sparse, {} dense samples)\n",
            q.data, q.trajectories, q.samples[0], q.samples[1]
        );
        let _ = writeln!(
            s,
            "| model | input | runs | #N | edges | comp. | QE | same BMU | adjacent | far |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
        for r in &q.rows {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                display_name(r.model),
                r.input,
                r.runs,
                r.neurons,
                r.edges,
                r.components,
                num(Some(r.qe), 4),
                pct(r.same),
                pct(r.adjacent),
                pct(r.far)
            );
        }
        let _ = writeln!(
            s,
            "\n![GNG sparse vs dense, data {}]({})\n\n![The six models, dense data {}]({})\n",
            q.data, q.h1_png, q.data, q.models_png
        );
    }
}
