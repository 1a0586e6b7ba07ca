//! The hypotheses section: each of the paper's claims, the measurement that tests it,
//! its margins with 95 % intervals over the replicates (data seeds × training seeds),
//! and one of four outcomes ([`crate::study::verdict`]).
//!
//! The margins are computed from [`Series`] (a value per replicate) by the pure
//! functions [`h1`] … [`h4`], so that the rule can be tested on constructed inputs.

use std::fmt::Write;

use super::display_name;
use crate::metrics::PathMetrics;
use crate::study::stats::Interval;
use crate::study::verdict::{decide, Margin, Outcome, Sign};
use crate::study::{RowResult, StudyReport};

/// One value per replicate `[data seed index, training seed index]`.
pub(super) type Series = Vec<([u32; 2], f64)>;

/// A table column: its heading, the value of a row, the decimals.
type Col<'a> = (&'a str, &'a dyn Fn(&RowResult) -> f64, usize);

/// A named model's series.
pub(super) type Named = (String, Series);

pub(super) const GNG_FAMILY: [&str; 3] = ["models/gng", "models/mgng", "models/gamma-gng"];

pub(super) const SOM_FAMILY: [&str; 3] = ["models/som", "models/msom", "models/gamma-som"];

/// `a − b` over the replicates both have, as a [`Margin`].
pub(super) fn paired(what: String, a: &Series, b: &Series) -> Margin {
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for (k, x) in a {
        if let Some((_, y)) = b.iter().find(|(j, _)| j == k) {
            xs.push(*x);
            ys.push(*y);
        }
    }
    Margin::paired(what, &xs, &ys)
}

/// The margins `a − b` for every `a` in `xs`, `b` in `ys`, named by `what(a, b)`.
fn all_pairs(xs: &[Named], ys: &[Named], what: &dyn Fn(&str, &str) -> String) -> Vec<Margin> {
    let mut out = Vec::new();
    for (na, a) in xs {
        for (nb, b) in ys {
            out.push(paired(what(na, nb), a, b));
        }
    }
    out
}

/// The values of a series as an interval.
fn interval(s: &Series) -> Interval {
    Interval::of(&s.iter().map(|(_, v)| *v).collect::<Vec<_>>())
}

/// H1's margins: premise = BMU run length dense − sparse (> 0: dense data does present
/// the same BMU for longer); claim = held-out dense QE dense − sparse (> 0: the dense
/// training covers unseen dense input worse, i.e. it clustered).
pub(super) fn h1(
    runs_dense: &Series,
    runs_sparse: &Series,
    qe_dense: &Series,
    qe_sparse: &Series,
) -> (Vec<Margin>, Vec<Margin>) {
    (
        vec![paired(
            "BMU run length, 9.3 (dense) − 9.4 (sparse)".into(),
            runs_dense,
            runs_sparse,
        )],
        vec![paired(
            "held-out dense QE, 9.3 − 9.4".into(),
            qe_dense,
            qe_sparse,
        )],
    )
}

/// H2's claim margins: path preservation of each context model − its context-free base.
pub(super) fn h2(pairs: &[(&Named, &Named)]) -> Vec<Margin> {
    pairs
        .iter()
        .map(|((nc, c), (nb, b))| paired(format!("adjacent {nc} − {nb}"), c, b))
        .collect()
}

/// Per model, per replicate: (median length, mean steps > 10° per path) over the queries
/// every model of `paths` solves on that replicate, and how many those are.
pub(super) type QueryPaths<'a> = Vec<([u32; 2], &'a [Option<PathMetrics>])>;

/// The common-query statistics of [`QueryPaths`] per model: `(length, jumps, common)`.
pub(super) fn common_stats(models: &[QueryPaths<'_>]) -> Vec<(Series, Series, Series)> {
    let mut out = vec![(Vec::new(), Vec::new(), Vec::new()); models.len()];
    let Some(first) = models.first() else {
        return out;
    };
    for (key, _) in first {
        let rows: Option<Vec<&[Option<PathMetrics>]>> = models
            .iter()
            .map(|m| m.iter().find(|(k, _)| k == key).map(|(_, p)| *p))
            .collect();
        let Some(rows) = rows else { continue };
        let n = rows.iter().map(|r| r.len()).min().unwrap_or(0);
        let common: Vec<usize> = (0..n)
            .filter(|&q| rows.iter().all(|r| r[q].is_some()))
            .collect();
        for (m, r) in rows.iter().enumerate() {
            let got: Vec<&PathMetrics> = common.iter().filter_map(|&q| r[q].as_ref()).collect();
            let jumps = got.iter().map(|p| p.jumps_over_10deg as f64).sum::<f64>()
                / got.len().max(1) as f64;
            let med = crate::metrics::median(got.iter().map(|p| p.length).collect());
            out[m].0.push((*key, med));
            out[m]
                .1
                .push((*key, if got.is_empty() { f64::NAN } else { jumps }));
            out[m].2.push((*key, common.len() as f64));
        }
    }
    out
}

/// H3's margins from the common-query statistics: premise (a) SOM length − GNG length
/// (> 0: GNG paths shorter); claim (b) GNG jumps − SOM jumps (> 0: GNG paths jump more)
/// and (c) GNG length on the reduced graph − SOM length (> 0: without its long edges
/// the GNG family is no longer shorter).
pub(super) fn h3(
    gng_len: &[Named],
    gng_jumps: &[Named],
    gng_len_reduced: &[Named],
    som_len: &[Named],
    som_jumps: &[Named],
) -> (Vec<Margin>, Vec<Margin>) {
    let premise = all_pairs(som_len, gng_len, &|o, g| {
        format!("(a) length {o} − {g} (unreduced)")
    });
    let mut claim = all_pairs(gng_jumps, som_jumps, &|g, o| {
        format!("(b) steps > 10° per path {g} − {o}")
    });
    claim.extend(all_pairs(gng_len_reduced, som_len, &|g, o| {
        format!("(c) length {g} reduced − {o}")
    }));
    (premise, claim)
}

/// H4's claim margins: QE of every SOM-family model − every GNG-family model.
pub(super) fn h4(gng_qe: &[Named], som_qe: &[Named]) -> Vec<Margin> {
    all_pairs(som_qe, gng_qe, &|o, g| format!("QE {o} − {g}"))
}

/// `f` over the replicates of `label` on `set`.
fn series(rep: &StudyReport, set: &str, label: &str, f: &dyn Fn(&RowResult) -> f64) -> Series {
    rep.replicates(set, label)
        .into_iter()
        .map(|r| (r.replicate, f(r)))
        .collect()
}

/// [`series`] for each of `labels` that was run, named as the paper names the model.
fn family(
    rep: &StudyReport,
    set: &str,
    labels: &[&str],
    f: &dyn Fn(&RowResult) -> f64,
) -> Vec<Named> {
    labels
        .iter()
        .filter_map(|l| {
            let r = rep.row(set, l)?;
            Some((display_name(r.model).to_string(), series(rep, set, l, f)))
        })
        .collect()
}

fn sign_word(m: &Margin) -> &'static str {
    match m.sign() {
        Sign::For => "above 0",
        Sign::Against => "below 0",
        Sign::Noise => "includes 0",
    }
}

fn write_margins(s: &mut String, set: &str, premise: &[Margin], claim: &[Margin], digits: usize) {
    for (kind, ms) in [("premise", premise), ("claim", claim)] {
        for m in ms {
            let _ = writeln!(
                s,
                "| `{set}` | {kind} | {} | {} | {} |",
                m.what,
                m.interval.fmt(digits),
                sign_word(m)
            );
        }
    }
}

fn margins_header(s: &mut String) {
    let _ = writeln!(
        s,
        "\n| data | margin of | what (positive favours it) | mean ± 95 % CI | interval |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
}

/// One hypothesis' outcome per data set and over all of them.
struct Result4 {
    per_set: Vec<(String, Outcome)>,
    all: Outcome,
}

fn outcomes(per: Vec<(String, Vec<Margin>, Vec<Margin>)>) -> Result4 {
    let all_p: Vec<Margin> = per.iter().flat_map(|p| p.1.clone()).collect();
    let all_c: Vec<Margin> = per.iter().flat_map(|p| p.2.clone()).collect();
    Result4 {
        per_set: per
            .iter()
            .map(|(n, p, c)| (n.clone(), decide(p, c)))
            .collect(),
        all: if per.is_empty() {
            Outcome::Inconclusive
        } else {
            decide(&all_p, &all_c)
        },
    }
}

fn write_outcome(s: &mut String, r: &Result4) {
    let sets: Vec<String> = r
        .per_set
        .iter()
        .map(|(n, o)| format!("`{n}`: {}", o.word()))
        .collect();
    let _ = writeln!(
        s,
        "\nVerdict: **{}** (over all data sets; {}).\n",
        r.all.word(),
        sets.join("; ")
    );
}

fn row_cells(rep: &StudyReport, set: &str, labels: &[&str], cols: &[Col<'_>]) -> Vec<String> {
    labels
        .iter()
        .filter_map(|l| {
            let r = rep.row(set, l)?;
            let cells: Vec<String> = cols
                .iter()
                .map(|(_, f, d)| interval(&series(rep, set, l, *f)).fmt(*d))
                .collect();
            Some(format!(
                "| `{set}` | {} | {} |",
                super::label(r),
                cells.join(" | ")
            ))
        })
        .collect()
}

fn write_values(
    s: &mut String,
    rep: &StudyReport,
    sets: &[&str],
    labels: &[&str],
    cols: &[Col<'_>],
) {
    let names: Vec<&str> = cols.iter().map(|c| c.0).collect();
    let _ = writeln!(s, "| data | row | {} |", names.join(" | "));
    let _ = writeln!(s, "|---|---|{}", "---|".repeat(cols.len()));
    for set in sets {
        for line in row_cells(rep, set, labels, cols) {
            let _ = writeln!(s, "{line}");
        }
    }
}

fn verdict_of(r: &RowResult) -> &crate::study::measure::VerdictMeasures {
    r.verdict
        .as_ref()
        .expect("verdict rows carry their verdict measures")
}

pub(super) fn hypotheses(s: &mut String, rep: &StudyReport, sets: &[&str]) {
    let n_rep = rep
        .rows
        .iter()
        .filter(|r| r.verdict.is_some())
        .map(|r| r.replicate)
        .collect::<std::collections::BTreeSet<_>>()
        .len();
    let _ = writeln!(s, "## The paper's hypotheses\n");
    let _ = writeln!(s, "Each verdict rests on margins between rows, each a paired difference over the replicates of this run ({n_rep} per data set: {} data seed(s) × {} training seed(s); the rows {} are trained once per replicate), shown as mean ± the half-width of the 95 % Student-t interval over the replicates (t with n − 1 degrees of freedom; one replicate has no interval). A margin is signed so that a positive value favours the statement it tests. Outcome: **premise not met** if a premise margin lies below 0, **inconclusive (margin within noise)** if a premise margin's interval includes 0, else **does not hold** if a claim margin lies below 0, **holds** if every claim margin lies above 0, else **inconclusive**. The outcome over all data sets applies the rule to the margins of every set together. SGNG is left out (see above).\n",
        rep.data_seeds.len().max(1), rep.seeds, crate::study::VERDICT_ROWS.join(", "));

    // H1
    let _ = writeln!(s, "### H1\n");
    let _ = writeln!(s, "Claim: *\"Densely sampled input sequences cause clustering as the same BMU is chosen for many iterations. Thus, sparser sampled data should be preferred.\"* The paper finds it does not hold: \"any clustering of neurons for denser sampled input data … could not be observed\"; in its 15-trajectory figure the sparse training splits the network, the dense one does not.\n");
    let _ = writeln!(s, "Measurement: GNG 9.3 (2x interpolation, R = 1) against GNG 9.4 (no interpolation, R = 4): the same number of adaptation steps, the same neuron budget. *Premise*: the dense sequence presents the same BMU for longer — mean run length of consecutive training inputs (as presented, interpolated for 9.3) with the same BMU in the trained network. *Claim* (clustering): the dense training covers unseen input worse — QE on held-out dense samples (trajectories of another generator seed, interpolated twice). Also shown: distinct BMUs per radian of training trajectory, components (the paper's splits) and QE on the data.\n");
    let h1_cols: [Col<'_>; 5] = [
        ("BMU run length", &|r| verdict_of(r).bmu_run_mean, 2),
        ("held-out dense QE", &|r| verdict_of(r).heldout_dense_qe, 4),
        ("BMUs per rad", &|r| verdict_of(r).neurons_per_rad, 1),
        ("components", &|r| r.evaluation.components as f64, 1),
        ("QE on the data", &|r| r.evaluation.qe, 4),
    ];
    write_values(
        s,
        rep,
        sets,
        &["gng-params/9.3", "gng-params/9.4"],
        &h1_cols,
    );
    margins_header(s);
    let mut per = Vec::new();
    for set in sets {
        if rep.row(set, "gng-params/9.3").is_none() || rep.row(set, "gng-params/9.4").is_none() {
            continue;
        }
        let f = |l: &str, g: &dyn Fn(&RowResult) -> f64| series(rep, set, l, g);
        let (p, c) = h1(
            &f("gng-params/9.3", &|r| verdict_of(r).bmu_run_mean),
            &f("gng-params/9.4", &|r| verdict_of(r).bmu_run_mean),
            &f("gng-params/9.3", &|r| verdict_of(r).heldout_dense_qe),
            &f("gng-params/9.4", &|r| verdict_of(r).heldout_dense_qe),
        );
        write_margins(s, set, &p, &c, 4);
        per.push((set.to_string(), p, c));
    }
    let r1 = outcomes(per);
    write_outcome(s, &r1);
    if let Some(line) = qualitative_splits(rep, sets) {
        let _ = writeln!(s, "{line}\n");
    }

    // H2
    let _ = writeln!(s, "### H2\n");
    let _ = writeln!(s, "Claim: *\"SONN models considering temporal context learn a better path preservation than versions which do not.\"* The paper finds it does not hold: \"The basic GNG showed similar or even better path preservation than all models with temporal context\".\n");
    let _ = writeln!(s, "Measurement: path preservation = share of consecutive samples of the data whose nearest neurons are the same or adjacent (`sequence.adjacent`; `far` = more than 3 hops or disconnected). *Claim*: every context model above its context-free counterpart (MGNG, γ-GNG vs GNG; MSOM, γ-SOM vs SOM).\n");
    let h2_cols: [Col<'_>; 2] = [
        ("adjacent", &|r| r.evaluation.sequence.adjacent, 3),
        ("far", &|r| r.evaluation.sequence.far, 3),
    ];
    let both: Vec<&str> = GNG_FAMILY
        .iter()
        .chain(SOM_FAMILY.iter())
        .copied()
        .collect();
    write_values(s, rep, sets, &both, &h2_cols);
    margins_header(s);
    let mut per = Vec::new();
    for set in sets {
        let adj = |r: &RowResult| r.evaluation.sequence.adjacent;
        let g = family(rep, set, &GNG_FAMILY, &adj);
        let o = family(rep, set, &SOM_FAMILY, &adj);
        let mut pairs = Vec::new();
        for fam in [&g, &o] {
            if let Some((base, rest)) = fam.split_first() {
                pairs.extend(rest.iter().map(|c| (c, base)));
            }
        }
        if pairs.is_empty() {
            continue;
        }
        let c = h2(&pairs);
        write_margins(s, set, &[], &c, 3);
        per.push((set.to_string(), Vec::new(), c));
    }
    let r2 = outcomes(per);
    write_outcome(s, &r2);

    // H3
    let _ = writeln!(s, "### H3\n");
    let _ = writeln!(s, "Claim: *\"The reason why GNG based models produce shorter paths in comparison to SOM based models is that GNGs establish many long connections which lead to shorter paths but also to large joint angle jumps.\"* The paper finds it does not hold: SOM paths are long because the maps fold; GNG paths are shorter without many large jumps.\n");
    let _ = writeln!(s, "Measurement: {} seeded start/goal queries per replicate, planned by the service's planner on each model's graph: the SOM lattices unreduced (as the spec and the paper use them), the GNG-family graphs unreduced and reduced (10° Chebyshev). Statistics over the queries **every** model of both families solves on that replicate (so that all compare the same queries): median path length (rad) and mean steps above 10° per path. *Premise* (a): GNG-family paths are shorter (unreduced). *Claim*: (b) GNG-family paths have more steps above 10°, and (c) without the long edges (reduced graph) the GNG family's paths are no longer shorter.\n", rep.eval.queries);
    let h3_cols: [Col<'_>; 3] = [
        (
            "success, served graph",
            &|r| super::served(r).success_rate,
            2,
        ),
        (
            "success, unreduced",
            &|r| r.evaluation.paths_unreduced.success_rate,
            2,
        ),
        (
            "plan µs (median, served)",
            &|r| super::served(r).plan_us_median,
            0,
        ),
    ];
    write_values(s, rep, sets, &both, &h3_cols);
    let _ = writeln!(s, "\nOver the common queries:\n");
    let _ = writeln!(s, "| data | row | common queries | length (rad) | steps > 10° per path | reduced: length | reduced: steps > 10° |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    let mut per = Vec::new();
    let mut b_finding = Vec::new();
    for set in sets {
        let g_rows: Vec<&str> = GNG_FAMILY
            .iter()
            .filter(|l| rep.row(set, l).is_some())
            .copied()
            .collect();
        let o_rows: Vec<&str> = SOM_FAMILY
            .iter()
            .filter(|l| rep.row(set, l).is_some())
            .copied()
            .collect();
        if g_rows.is_empty() || o_rows.is_empty() {
            continue;
        }
        let qp = |l: &str, reduced: bool| -> QueryPaths<'_> {
            rep.replicates(set, l)
                .into_iter()
                .map(|r| {
                    let v = verdict_of(r);
                    (
                        r.replicate,
                        if reduced {
                            &v.paths_reduced[..]
                        } else {
                            &v.paths_unreduced[..]
                        },
                    )
                })
                .collect()
        };
        // One common set for all: GNG unreduced, GNG reduced, SOM unreduced.
        let mut models: Vec<QueryPaths<'_>> = g_rows.iter().map(|l| qp(l, false)).collect();
        models.extend(g_rows.iter().map(|l| qp(l, true)));
        models.extend(o_rows.iter().map(|l| qp(l, false)));
        let stats = common_stats(&models);
        let name = |l: &str| display_name(rep.row(set, l).expect("row run").model).to_string();
        let ng = g_rows.len();
        let pick = |range: std::ops::Range<usize>, labels: &[&str], k: usize| -> Vec<Named> {
            range
                .zip(labels)
                .map(|(i, l)| {
                    let st = &stats[i];
                    (name(l), if k == 0 { st.0.clone() } else { st.1.clone() })
                })
                .collect()
        };
        let gl = pick(0..ng, &g_rows, 0);
        let gj = pick(0..ng, &g_rows, 1);
        let grl = pick(ng..2 * ng, &g_rows, 0);
        let grj = pick(ng..2 * ng, &g_rows, 1);
        let ol = pick(2 * ng..stats.len(), &o_rows, 0);
        let oj = pick(2 * ng..stats.len(), &o_rows, 1);
        for i in 0..ng {
            let _ = writeln!(
                s,
                "| `{set}` | {} | {} | {} | {} | {} | {} |",
                gl[i].0,
                interval(&stats[i].2).fmt(0),
                interval(&gl[i].1).fmt(2),
                interval(&gj[i].1).fmt(2),
                interval(&grl[i].1).fmt(2),
                interval(&grj[i].1).fmt(2)
            );
        }
        for i in 0..ol.len() {
            let _ = writeln!(
                s,
                "| `{set}` | {} | {} | {} | {} | – (not reduced) | – |",
                ol[i].0,
                interval(&stats[2 * ng + i].2).fmt(0),
                interval(&ol[i].1).fmt(2),
                interval(&oj[i].1).fmt(2)
            );
        }
        let (p, c) = h3(&gl, &gj, &grl, &ol, &oj);
        let b: Vec<&Margin> = c.iter().filter(|m| m.what.starts_with("(b)")).collect();
        let more = b.iter().filter(|m| m.sign() == Sign::For).count();
        let fewer = b.iter().filter(|m| m.sign() == Sign::Against).count();
        b_finding.push(format!(
            "on data `{set}` the GNG-family paths have established **more** steps above 10° than the SOM-family paths in {more} of {} model pairs, fewer in {fewer}",
            b.len()
        ));
        per.push((set.to_string(), p, c));
    }
    margins_header(s);
    for (set, p, c) in &per {
        write_margins(s, set, p, c, 3);
    }
    let r3 = outcomes(per);
    write_outcome(s, &r3);
    if !b_finding.is_empty() {
        let _ = writeln!(s, "Part (b) on the same queries: {}. Where GNG-family paths jump more, this contradicts the paper, which reports GNG paths shorter *without* many large joint jumps (unreduced graphs; the served, reduced GNG graphs are in the last two columns).\n", b_finding.join("; "));
    }

    // H4
    let _ = writeln!(s, "### H4\n");
    let _ = writeln!(s, "Claim: *\"GNG-based models achieve a better coverage of the input space compared to SOM-based models.\"* The paper finds it holds (\"GNG, γ-GNG and SGNG have the best QE and also the best coverage\"; QE GNG 0.0436, MGNG 0.0623, γ-GNG 0.0458 vs MSOM 0.1149, γ-SOM 0.0575 — by its own QE MGNG is above γ-SOM, so it ranks by coverage plots too).\n");
    let _ = writeln!(s, "Measurement: QE on the data, as in the paper (held-out dense QE beside it). *Claim*: every GNG-family model (GNG, MGNG, γ-GNG) below every SOM-family model (SOM, MSOM, γ-SOM).\n");
    let h4_cols: [Col<'_>; 2] = [
        ("QE", &|r| r.evaluation.qe, 4),
        ("held-out dense QE", &|r| verdict_of(r).heldout_dense_qe, 4),
    ];
    write_values(s, rep, sets, &both, &h4_cols);
    margins_header(s);
    let mut per = Vec::new();
    for set in sets {
        let qe = |r: &RowResult| r.evaluation.qe;
        let g = family(rep, set, &GNG_FAMILY, &qe);
        let o = family(rep, set, &SOM_FAMILY, &qe);
        if g.is_empty() || o.is_empty() {
            continue;
        }
        let c = h4(&g, &o);
        write_margins(s, set, &[], &c, 4);
        per.push((set.to_string(), Vec::new(), c));
    }
    let r4 = outcomes(per);
    write_outcome(s, &r4);

    // Summary.
    let _ = writeln!(s, "### The four verdicts\n");
    let _ = writeln!(
        s,
        "| hypothesis | the paper | this run, all data sets | {} |",
        sets.iter()
            .map(|n| format!("data `{n}`"))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    let _ = writeln!(s, "|---|---|---|{}", "---|".repeat(sets.len()));
    for (h, paper, r) in [
        ("H1 dense data clusters", "does not hold", &r1),
        ("H2 context preserves paths better", "does not hold", &r2),
        (
            "H3 GNG shorter via long, jumping edges",
            "does not hold",
            &r3,
        ),
        ("H4 GNG covers better than SOM", "holds", &r4),
    ] {
        let cells: Vec<String> = sets
            .iter()
            .map(|n| {
                r.per_set
                    .iter()
                    .find(|(m, _)| m == n)
                    .map_or("not run".to_string(), |(_, o)| o.word().to_string())
            })
            .collect();
        let _ = writeln!(
            s,
            "| {h} | {paper} | {} | {} |",
            r.all.word(),
            cells.join(" | ")
        );
    }
    let _ = writeln!(s);
}

/// The 15-trajectory experiment's components (the paper's figure), as a sentence.
fn qualitative_splits(rep: &StudyReport, sets: &[&str]) -> Option<String> {
    let mut parts = Vec::new();
    for set in sets {
        let q = rep.qualitative.iter().find(|q| q.data == *set)?;
        let comp = |input: &str| {
            q.rows
                .iter()
                .find(|r| r.model == crate::sonn::ModelKind::Gng && r.input == input)
                .map(|r| r.components)
        };
        if let (Some(sp), Some(de)) = (comp("sparse"), comp("dense")) {
            parts.push(format!("`{set}`: {sp} components sparse, {de} dense"));
        }
    }
    (!parts.is_empty()).then(|| format!("The paper's own observation, its 15-trajectory, 3-joint figure (one seed, not part of the verdict): GNG trained on the sparse samples splits, on the 4x interpolated ones it does not — here {} (section \"Qualitative\" below).", parts.join("; ")))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A series over 4 replicates with values `base + d[i]`.
    fn ser(base: f64, d: [f64; 4]) -> Series {
        (0..4u32)
            .map(|i| ([i / 2, i % 2], base + d[i as usize]))
            .collect()
    }
    const JITTER: [f64; 4] = [0.01, -0.01, 0.02, -0.02];
    const WIDE: [f64; 4] = [0.3, -0.3, 0.2, -0.2];

    #[test]
    fn paired_matches_replicates_not_positions() {
        let a: Series = vec![([0, 1], 5.0), ([0, 0], 3.0)];
        let b: Series = vec![([0, 0], 1.0), ([0, 1], 2.0), ([1, 0], 100.0)];
        let m = paired("x".into(), &a, &b);
        assert_eq!(m.interval.n, 2);
        assert!((m.interval.mean - 2.5).abs() < 1e-12, "{m:?}");
    }

    #[test]
    fn h1_reaches_every_outcome() {
        let long = ser(3.0, JITTER);
        let short = ser(1.0, JITTER);
        let hi = ser(0.05, JITTER.map(|x| x * 0.01));
        let lo = ser(0.04, JITTER.map(|x| x * 0.01));
        let noisy = ser(0.045, WIDE.map(|x| x * 0.1));
        let run = |a: &Series, b: &Series, c: &Series, d: &Series| {
            let (p, cl) = h1(a, b, c, d);
            decide(&p, &cl)
        };
        assert_eq!(run(&long, &short, &hi, &lo), Outcome::Holds);
        assert_eq!(run(&long, &short, &lo, &hi), Outcome::DoesNotHold);
        assert_eq!(run(&short, &long, &hi, &lo), Outcome::PremiseNotMet);
        assert_eq!(run(&long, &short, &noisy, &lo), Outcome::Inconclusive);
    }

    fn named(n: &str, s: Series) -> Named {
        (n.to_string(), s)
    }

    #[test]
    fn h2_and_h4_need_every_pair() {
        let base = named("GNG", ser(0.8, JITTER));
        let better = named("MGNG", ser(0.9, JITTER));
        let worse = named("γ-GNG", ser(0.7, JITTER));
        let same = named("γ-GNG", ser(0.8, WIDE.map(|x| x * 0.1)));
        assert_eq!(decide(&[], &h2(&[(&better, &base)])), Outcome::Holds);
        assert_eq!(
            decide(&[], &h2(&[(&better, &base), (&worse, &base)])),
            Outcome::DoesNotHold
        );
        assert_eq!(
            decide(&[], &h2(&[(&better, &base), (&same, &base)])),
            Outcome::Inconclusive
        );
        let g = [named("GNG", ser(0.02, JITTER.map(|x| x * 0.01)))];
        let o = [
            named("SOM", ser(0.03, JITTER.map(|x| x * 0.01))),
            named("MSOM", ser(0.04, JITTER.map(|x| x * 0.01))),
        ];
        assert_eq!(decide(&[], &h4(&g, &o)), Outcome::Holds);
        let o2 = [named("γ-SOM", ser(0.01, JITTER.map(|x| x * 0.01)))];
        assert_eq!(decide(&[], &h4(&g, &o2)), Outcome::DoesNotHold);
    }

    fn path(length: f64, jumps: usize) -> Option<PathMetrics> {
        Some(PathMetrics {
            neurons: 2,
            length,
            max_jump: 0.0,
            jumps_over_10deg: jumps,
            detour: 1.0,
            detour_best: 1.0,
        })
    }

    #[test]
    fn common_queries_leave_out_what_any_model_fails() {
        // Query 1 fails for model B: only queries 0 and 2 count, for both.
        let a = [path(1.0, 0), path(100.0, 9), path(3.0, 2)];
        let b = [path(2.0, 1), None, path(4.0, 1)];
        let models: Vec<QueryPaths<'_>> = vec![vec![([0, 0], &a[..])], vec![([0, 0], &b[..])]];
        let st = common_stats(&models);
        assert_eq!(st[0].0, vec![([0, 0], 2.0)]);
        assert_eq!(st[0].1, vec![([0, 0], 1.0)]);
        assert_eq!(st[1].0, vec![([0, 0], 3.0)]);
        assert_eq!(st[0].2, vec![([0, 0], 2.0)]);
    }

    #[test]
    fn h3_premise_then_claim() {
        let g_short = [named("GNG", ser(1.0, JITTER))];
        let o_long = [named("SOM", ser(2.0, JITTER))];
        let g_jumpy = [named("GNG", ser(0.5, JITTER))];
        let o_calm = [named("SOM", ser(0.1, JITTER))];
        let g_red_long = [named("GNG", ser(2.5, JITTER))];
        let g_red_short = [named("GNG", ser(1.2, JITTER))];
        let run = |gl: &[Named], gj: &[Named], gr: &[Named], ol: &[Named], oj: &[Named]| {
            let (p, c) = h3(gl, gj, gr, ol, oj);
            decide(&p, &c)
        };
        assert_eq!(
            run(&g_short, &g_jumpy, &g_red_long, &o_long, &o_calm),
            Outcome::Holds
        );
        // GNG paths jump more, but stay shorter without the long edges.
        assert_eq!(
            run(&g_short, &g_jumpy, &g_red_short, &o_long, &o_calm),
            Outcome::DoesNotHold
        );
        // GNG paths are not shorter at all.
        assert_eq!(
            run(&o_long, &g_jumpy, &g_red_long, &g_short, &o_calm),
            Outcome::PremiseNotMet
        );
    }
}
