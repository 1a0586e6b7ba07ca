//! The hypotheses section: the paper's claims, each with a verdict from our rows.

use std::fmt::Write;

use super::{label, num, pct};
use crate::study::{RowResult, StudyReport};

/// A verdict line and the reason.
pub(super) struct Verdict {
    word: &'static str,
    why: String,
}

pub(super) fn verdict(holds: Option<bool>, why: String) -> Verdict {
    Verdict {
        word: match holds {
            Some(true) => "holds",
            Some(false) => "does not hold",
            None => "cannot be tested",
        },
        why,
    }
}

pub(super) const GNG_FAMILY: [&str; 3] = ["models/gng", "models/mgng", "models/gamma-gng"];

pub(super) const SOM_FAMILY: [&str; 3] = ["models/som", "models/msom", "models/gamma-som"];

pub(super) fn rows_of<'a>(rep: &'a StudyReport, set: &str, labels: &[&str]) -> Vec<&'a RowResult> {
    labels.iter().filter_map(|l| rep.row(set, l)).collect()
}

pub(super) fn names(rows: &[&RowResult], v: impl Fn(&RowResult) -> f64, digits: usize) -> String {
    rows.iter()
        .map(|r| format!("{} {}", label(r), num(Some(v(r)), digits)))
        .collect::<Vec<_>>()
        .join(", ")
}

pub(super) fn all_sets(per_set: &[Option<bool>]) -> Option<bool> {
    if per_set.is_empty() || per_set.iter().any(|v| v.is_none()) {
        None
    } else {
        Some(per_set.iter().all(|v| *v == Some(true)))
    }
}

pub(super) fn write_verdict(s: &mut String, v: &Verdict) {
    let _ = writeln!(s, "\nVerdict: {}\n\nWhy: {}\n", v.word, v.why);
}

pub(super) fn hypotheses(s: &mut String, rep: &StudyReport, sets: &[&str]) {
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
