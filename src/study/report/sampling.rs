//! The section "Path quality against a sampling planner": each verdict model's served
//! paths beside the service's RRT-Connect ([`crate::study::sampling`]) on the same
//! queries, with 95 % intervals over the replicates.

use std::fmt::Write;

use super::hypotheses::{GNG_FAMILY, SOM_FAMILY};
use crate::metrics::median;
use crate::study::sampling::{SampledPath, SamplingBaseline, NODES};
use crate::study::stats::Interval;
use crate::study::{RowResult, StudyReport};

/// A query both solved: `((length, largest step) of the model, (…) of RRT-Connect)`.
type Both = ((f64, f64), (f64, f64));

/// Per replicate of a model on a data set: what its row and the baseline give.
struct Pair {
    success: f64,
    common: f64,
    length: [f64; 2],
    step_deg: [f64; 2],
    plan_us: f64,
}

/// The served graph's path of every query (the SOM lattices unreduced).
fn served_paths(r: &RowResult) -> Option<Vec<Option<(f64, f64)>>> {
    let v = r.verdict.as_ref()?;
    let p = if v.paths_reduced.is_empty() {
        &v.paths_unreduced
    } else {
        &v.paths_reduced
    };
    Some(
        p.iter()
            .map(|m| m.map(|m| (m.length, m.max_jump)))
            .collect(),
    )
}

fn pair(r: &RowResult, b: &SamplingBaseline) -> Option<Pair> {
    let ours = served_paths(r)?;
    let theirs: Vec<Option<(f64, f64)>> = b
        .paths
        .iter()
        .map(|p| {
            p.map(
                |SampledPath {
                     length, max_step, ..
                 }| (length, max_step),
            )
        })
        .collect();
    let common: Vec<Both> = ours
        .iter()
        .zip(&theirs)
        .filter_map(|(a, b)| Some(((*a)?, (*b)?)))
        .collect();
    let med = |f: &dyn Fn(&Both) -> f64| median(common.iter().map(f).collect());
    Some(Pair {
        success: ours.iter().filter(|p| p.is_some()).count() as f64 / ours.len().max(1) as f64,
        common: common.len() as f64,
        length: [med(&|c| c.0 .0), med(&|c| c.1 .0)],
        step_deg: [med(&|c| c.0 .1.to_degrees()), med(&|c| c.1 .1.to_degrees())],
        plan_us: super::served(r).plan_us_median,
    })
}

fn iv(xs: &[f64], digits: usize) -> String {
    Interval::of(xs).fmt(digits)
}

/// Writes the section (nothing when the study has no baseline).
pub(super) fn sampling(s: &mut String, rep: &StudyReport, sets: &[&str]) {
    if rep.sampling.is_empty() {
        return;
    }
    let _ = writeln!(s, "## Path quality against a sampling planner\n");
    let _ = writeln!(
        s,
        "The same {} seeded queries per data set as above, solved by the service's own RRT-Connect \
(`src/plan/bridge.rs`, the bridge the planner grows for off-roadmap ends; here from start to goal, \
without the roadmap, seeded, at most {NODES} nodes per tree, no deadline, no simplification) with the \
service's collision checks (`SceneCheck`, UR3 against table and barrier), beside each model's path on its \
served graph (the paths above: no collision checks, the roadmap was learned from collision-free motion). \
Length and largest joint step (Chebyshev, between consecutive waypoints or neurons) are medians over the \
queries **both** the model and RRT-Connect solve; success over all queries; plan µs = median planning \
time per query (the model: the service's request planner on the graph; RRT-Connect: its run with checks). \
Cells: mean ± 95 % CI over the replicates (data seeds × training seeds; RRT-Connect: data seeds).\n",
        rep.eval.queries
    );
    let _ = writeln!(
        s,
        "| data | planner | success | common queries | length (rad): model · RRT-Connect | largest joint step (°): model · RRT-Connect | plan µs (median) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for set in sets {
        let bases: Vec<&SamplingBaseline> =
            rep.sampling.iter().filter(|b| b.data == *set).collect();
        if bases.is_empty() {
            continue;
        }
        let ok = |b: &SamplingBaseline| {
            b.paths.iter().filter(|p| p.is_some()).count() as f64 / b.paths.len().max(1) as f64
        };
        let coll: usize = bases.iter().map(|b| b.ends_in_collision).sum();
        let _ = writeln!(
            s,
            "| `{set}` | RRT-Connect | {} | – | – | – | {} |",
            iv(&bases.iter().map(|b| ok(b)).collect::<Vec<_>>(), 2)
                + &if coll > 0 {
                    format!(" ({coll} ends in collision)")
                } else {
                    String::new()
                },
            iv(
                &bases.iter().map(|b| b.plan_us_median).collect::<Vec<_>>(),
                0
            ),
        );
        for label in GNG_FAMILY.iter().chain(&SOM_FAMILY) {
            let Some(first) = rep.row(set, label) else {
                continue;
            };
            let pairs: Vec<Pair> = rep
                .replicates(set, label)
                .into_iter()
                .filter_map(|r| {
                    let b = bases.iter().find(|b| b.replicate == r.replicate[0])?;
                    pair(r, b)
                })
                .collect();
            if pairs.is_empty() {
                continue;
            }
            let col = |f: &dyn Fn(&Pair) -> f64, d: usize| {
                iv(&pairs.iter().map(f).collect::<Vec<_>>(), d)
            };
            let _ = writeln!(
                s,
                "| `{set}` | {} | {} | {} | {} · {} | {} · {} | {} |",
                super::label(first),
                col(&|p| p.success, 2),
                col(&|p| p.common, 0),
                col(&|p| p.length[0], 2),
                col(&|p| p.length[1], 2),
                col(&|p| p.step_deg[0], 1),
                col(&|p| p.step_deg[1], 1),
                col(&|p| p.plan_us, 0),
            );
        }
    }
    s.push('\n');
}
