//! The model-readings section: each reading beside its baseline and the paper.

use std::fmt::Write;

use super::{con_cm, num, paper_of, pct, reference_of, removed};
use crate::sonn::ModelKind;
use crate::study::stats::t975;
use crate::study::{RowResult, StudyReport, TableId, READINGS};

pub(super) fn ratio(a: f64, b: f64) -> f64 {
    if b != 0.0 && a.is_finite() && b.is_finite() {
        a / b
    } else {
        f64::NAN
    }
}

/// Whether `ours` is nearer `paper` than `base` is (in |ln|) by more than `tol`:
/// `yes`, `no` (farther by more than `tol`), `≈` (within the noise `tol`).
pub(super) fn closer(ours: f64, base: f64, paper: f64, tol: f64) -> &'static str {
    let d = |x: f64| (x / paper).ln().abs();
    if !(ours > 0.0 && base > 0.0 && paper > 0.0) {
        "–"
    } else if !tol.is_finite() {
        "≈"
    } else if d(ours) + tol < d(base) {
        "yes"
    } else if d(base) + tol < d(ours) {
        "no"
    } else {
        "≈"
    }
}

/// The verdict row whose training seeds give a reading's noise.
fn noise_row(kind: ModelKind) -> &'static str {
    match kind {
        ModelKind::Mgng => "models/mgng",
        ModelKind::GammaGng => "models/gamma-gng",
        ModelKind::Msom => "models/msom",
        ModelKind::GammaSom => "models/gamma-som",
        ModelKind::Som => "models/som",
        _ => "models/gng",
    }
}

/// Noise of a single training's ln(edges), ln(CM), ln(QE): the 95 % Student-t
/// prediction half-width of the difference of two trainings, `t · s · √2`, with `s`
/// the standard deviation over the training seeds of `row` on the first data seed of
/// `set` (infinite with fewer than two seeds).
pub(super) fn noise(rep: &StudyReport, set: &str, row: &str) -> [f64; 3] {
    let reps: Vec<&RowResult> = rep
        .replicates(set, row)
        .into_iter()
        .filter(|r| r.replicate[0] == 0)
        .collect();
    let col = |f: &dyn Fn(&RowResult) -> f64| {
        let v: Vec<f64> = reps
            .iter()
            .map(|r| f(r).ln())
            .filter(|x| x.is_finite())
            .collect();
        let n = v.len();
        if n < 2 {
            return f64::INFINITY;
        }
        let m = v.iter().sum::<f64>() / n as f64;
        let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
        t975(n - 1) * sd * std::f64::consts::SQRT_2
    };
    [
        col(&|r| r.evaluation.edges as f64),
        col(&|r| r.evaluation.cm.unwrap_or(f64::NAN)),
        col(&|r| r.evaluation.qe),
    ]
}

pub(super) fn readings(s: &mut String, rep: &StudyReport, sets: &[&str]) {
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
the paper's (in |ln|) than the baseline's by more than the noise: edges · CM · QE; `≈` = within the noise, \
the 95 % prediction half-width of the difference of two trainings of the same model on the same data \
(t · s · √2, s over the training seeds of that model's row in the comparison; listed per data set).\n"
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
            let tol = noise(rep, name, noise_row(r.model));
            let toward = (0..3)
                .filter(|&k| closer(o[k], b[k], p[k], tol[k]) == "yes")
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
                closer(o[0], b[0], p[0], tol[0]),
                closer(o[1], b[1], p[1], tol[1]),
                closer(o[2], b[2], p[2], tol[2]),
            );
        }
        let noise_of: Vec<String> = [
            "models/gng",
            "models/mgng",
            "models/gamma-gng",
            "models/msom",
        ]
        .iter()
        .filter(|l| rep.row(name, l).is_some())
        .map(|l| {
            let t = noise(rep, name, l);
            format!(
                "{l} {} · {} · {}",
                num(Some(t[0]), 3),
                num(Some(t[1]), 3),
                num(Some(t[2]), 3)
            )
        })
        .collect();
        let _ = writeln!(
            s,
            "\nNoise in |ln| (edges · CM · QE): {}.\n",
            noise_of.join("; ")
        );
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
pub(super) fn dist3(a: &[f64; 3], b: &[f64; 3]) -> f64 {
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
pub(super) fn reading_verdicts(
    s: &mut String,
    sets: &[&str],
    found: &[(&str, &str, usize, f64, f64)],
) {
    let _ = writeln!(s, "### Readings: verdicts\n");
    let _ = writeln!(s, "Rule: a reading *moves toward the paper* if at least 2 of its 3 ratios (edges, CM, QE, each ÷ the reference row) are nearer the paper's than the baseline's by more than the noise on every data set; it *does not* if at most 1 is on every data set; otherwise the result *depends on the data set*. Distance = mean |ln(ratio / paper's ratio)|, reading vs baseline.\n");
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
