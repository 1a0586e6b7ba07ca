//! `study.md`: the two tables, ours beside the paper's.

use std::fmt::Write;

use super::{RowResult, StudyReport, TableId};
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
        con_cm(Some(e.edges_reduced as u32), e.cm_reduced),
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

/// The Markdown report; `png` is the picture's file name (linked, not checked).
pub fn markdown(rep: &StudyReport, png: &str) -> String {
    let mut s = String::new();
    let d = &rep.data;
    let m = &rep.machine;
    let load = |l: Option<[f64; 3]>| {
        l.map_or("?".into(), |l| {
            format!("{:.2} {:.2} {:.2}", l[0], l[1], l[2])
        })
    };
    let _ = writeln!(s, "# SONN study: ours beside the paper\n");
    let _ = writeln!(s, "`{}`\n", rep.command);
    let _ = writeln!(
        s,
        "Data: `{}`{}: {} trajectories, {} samples per run (digest {}). Machine: {} CPUs, {}; load average {} at the start, {} at the end. Study wall time {:.0} s.{}\n",
        d.path,
        if d.generated { " (generated, `GenerateConfig::default()`)" } else { "" },
        d.trajectories,
        d.samples,
        d.digest,
        m.cpus,
        m.cpu_model.as_deref().unwrap_or("unknown CPU"),
        load(m.load_start),
        load(m.load_end),
        rep.seconds,
        rep.runs_override.map_or(String::new(), |r| format!(
            " **#R overridden to {r} for every row** (not the paper's setting)."
        )),
    );
    let _ = writeln!(
        s,
        "QE over all samples of the data as given; CM = SPEC §10.3 (mean over reachable neuron pairs); \"Red.\" = after the 10° Chebyshev reduction; \"comp.\" = connected components before the reduction; train = wall s (CPU s of the training thread); paths = {} seeded queries on the reduced graph: success · median neurons · median largest joint step. Paper values: `paper.tex`, tables \"Parameter study for GNG\" and \"SONN comparison\"; – = not reported.\n",
        rep.eval.queries
    );
    let gng: Vec<&RowResult> = rep.table(TableId::GngParams).collect();
    if !gng.is_empty() {
        let _ = writeln!(s, "## Parameter study for GNG\n");
        let _ = writeln!(s, "| test | #R | norm | #B | int. | #N ours | #N paper | QE ours | QE paper | #Con. / CM ours | #Con. / CM paper | #Red. / CM ours | #Red. / CM paper | comp. | train s | paths |");
        let _ = writeln!(
            s,
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
        );
        for r in gng {
            let (o, p) = (ours(r), theirs(r));
            let int = match r.train.interpolate {
                0 => "no".to_string(),
                k => format!("{k}x"),
            };
            let _ =
                writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                r.id, r.train.runs, param(r, "norm"), param(r, "blocked"), int,
                o[0], p[0], o[1], p[1], o[2], p[2], o[3], p[3],
                r.evaluation.components, train_time(r), paths(r)
            );
        }
        s.push('\n');
    }
    let models: Vec<&RowResult> = rep.table(TableId::Models).collect();
    if !models.is_empty() {
        let _ = writeln!(s, "## SONN comparison\n");
        let _ = writeln!(s, "| model | #N ours | #N paper | QE ours | QE paper | #Con. / CM ours | #Con. / CM paper | #Red. / CM ours | #Red. / CM paper | comp. | TE | train s | paths |");
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
        for r in models {
            let (o, p) = (ours(r), theirs(r));
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                display_name(r.model),
                o[0],
                p[0],
                o[1],
                p[1],
                o[2],
                p[2],
                o[3],
                p[3],
                r.evaluation.components,
                num(Some(r.evaluation.te), 3),
                train_time(r),
                paths(r)
            );
        }
        s.push('\n');
    }
    let no_edges: Vec<&RowResult> = rep
        .rows
        .iter()
        .filter(|r| r.no_edges_reason.is_some())
        .collect();
    if !no_edges.is_empty() {
        let _ = writeln!(s, "No edges by design:\n");
        for r in no_edges {
            let _ = writeln!(
                s,
                "* {} {}: {}",
                r.table.name(),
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
    let _ = writeln!(s, "![QE and CM, ours vs the paper]({png})");
    s
}
