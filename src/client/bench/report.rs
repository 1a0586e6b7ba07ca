//! What the latency client reports: exact percentiles of round trip and
//! server compute time, the statuses, hot-swap observations, per-request
//! search counts and the exhaustive check ([`BenchReport`]).

use std::collections::BTreeMap;

use serde::Serialize;
use sonnplan_ipc::Status;

/// The `f` quantile of sorted, non-empty `v` (nearest rank).
fn quantile(v: &[u64], f: f64) -> u64 {
    v[((v.len() as f64 * f).ceil() as usize).clamp(1, v.len()) - 1]
}

/// Percentiles in µs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Percentiles {
    /// Median.
    pub p50: f64,
    /// 90th.
    pub p90: f64,
    /// 99th.
    pub p99: f64,
    /// 99.9th.
    pub p999: f64,
    /// 99.99th (the worst case but one in 10⁴: read it with ≥ 10⁶ samples).
    pub p9999: f64,
    /// Maximum.
    pub max: f64,
}

impl Percentiles {
    /// From samples in ns (sorted in place).
    pub fn from_ns(v: &mut [u64]) -> Percentiles {
        if v.is_empty() {
            return Percentiles::default();
        }
        v.sort_unstable();
        let q = |f: f64| quantile(v, f) as f64 / 1e3;
        Percentiles {
            p50: q(0.5),
            p90: q(0.9),
            p99: q(0.99),
            p999: q(0.999),
            p9999: q(0.9999),
            max: *v.last().expect("non-empty") as f64 / 1e3,
        }
    }

    /// One line: `p50 … p90 … p99 … p99.9 … p99.99 … max … µs`.
    pub fn summary(&self) -> String {
        format!(
            "p50 {:.1}  p90 {:.1}  p99 {:.1}  p99.9 {:.1}  p99.99 {:.1}  max {:.1} µs",
            self.p50, self.p90, self.p99, self.p999, self.p9999, self.max
        )
    }
}

/// A benchmark's result (`--json` prints exactly this object).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchReport {
    /// Requests sent.
    pub requests: u64,
    /// Responses per status name.
    pub statuses: BTreeMap<String, u64>,
    /// Client-measured round trip (µs).
    pub round_trip_us: Percentiles,
    /// Server-reported compute time (µs).
    pub server_compute_us: Percentiles,
    /// Requests without a response (timeout, transport error).
    pub errors: u64,
    /// Graph versions in responses, in the order first seen (hot swap).
    pub graph_versions_seen: Vec<u64>,
    /// Responses whose graph version was lower than the one before (0 = monotone).
    pub graph_version_regressions: u64,
    /// Largest round trip (µs) of a response that was the first with a new
    /// version: that request waited for the swap itself.
    pub max_round_trip_at_swap_us: f64,
    /// Searches per answered request (lazy invalidation: more than 1 when a
    /// path's edges failed their checks).
    pub searches: Counts,
    /// Edges excluded per answered request (by checks and the obstacle broad phase).
    pub excluded_edges: Counts,
    /// Edges a request obstacle may block that the exact check decided, per request.
    pub edges_checked: Counts,
    /// `OK` answers whose roadmap path was cut by the obstacles and bridged.
    pub bridged_cut: u64,
    /// Waypoints per `OK` answer (start, path neurons, goal; after smoothing if asked).
    pub waypoints: Counts,
    /// With `--exhaustive`: the answers against an unbounded search.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub exhaustive: Option<Exhaustive>,
    /// With `--rrt-reference`: the answers against an offline RRT-Connect.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference: Option<super::offdata::Reference>,
}

/// The planner's answers against an offline exhaustive check of the same
/// pairs: the same checks, no search budget and no deadline, so it finds a
/// free path whenever the graph holds one (each round excludes at least one
/// failing edge).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Exhaustive {
    /// Pairs checked.
    pub pairs: u64,
    /// Pairs with a free path in the graph.
    pub free_path: u64,
    /// Of those, answered `OK` by the benchmarked planner.
    pub answered_ok: u64,
    /// Answered `OK` although the exhaustive check found no free path (must be 0).
    pub ok_without_free_path: u64,
}

/// Quantiles of a per-request count.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Counts {
    /// Median.
    pub p50: u64,
    /// 99th.
    pub p99: u64,
    /// Maximum.
    pub max: u64,
}

impl Counts {
    /// From samples (sorted in place).
    pub(super) fn of(v: &mut [u64]) -> Counts {
        if v.is_empty() {
            return Counts::default();
        }
        v.sort_unstable();
        let q = |f: f64| quantile(v, f);
        Counts {
            p50: q(0.5),
            p99: q(0.99),
            max: v[v.len() - 1],
        }
    }
}

impl BenchReport {
    /// Requests that failed: no response (timeout, transport error) or an
    /// answer that says the service could not plan at all (NOT_READY,
    /// INTERNAL, an unknown status). Planned refusals (NO_PATH, …) are answers.
    pub fn failures(&self) -> u64 {
        let bad = [Status::NotReady, Status::Internal, Status::Unknown];
        self.errors
            + bad
                .iter()
                .map(|s| self.statuses.get(s.name()).copied().unwrap_or(0))
                .sum::<u64>()
    }

    /// Why the run counts as failed (for a non-zero exit), if it does.
    pub fn failure(&self) -> Option<String> {
        let failed = self.failures();
        (failed > 0).then(|| {
            format!(
                "{failed} of {} requests failed (no response within the timeout, or NOT_READY/INTERNAL); is the service running and serving a graph?",
                self.requests
            )
        })
    }

    /// A readable summary.
    pub fn summary(&self) -> String {
        let st: Vec<String> = self
            .statuses
            .iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect();
        let f = Percentiles::summary;
        format!(
            "{} requests, {} errors; statuses: {}\nround trip:     {}\nserver compute: {}\nsearches: p50 {} p99 {} max {}; excluded edges: p50 {} p99 {} max {}; edges checked: p50 {} p99 {} max {}; cuts bridged {}\ngraph versions seen: {:?} ({} regressions; max round trip at a swap {:.1} µs)",
            self.requests,
            self.errors,
            st.join(", "),
            f(&self.round_trip_us),
            f(&self.server_compute_us),
            self.searches.p50,
            self.searches.p99,
            self.searches.max,
            self.excluded_edges.p50,
            self.excluded_edges.p99,
            self.excluded_edges.max,
            self.edges_checked.p50,
            self.edges_checked.p99,
            self.edges_checked.max,
            self.bridged_cut,
            self.graph_versions_seen,
            self.graph_version_regressions,
            self.max_round_trip_at_swap_us
        ) + &self.exhaustive.map_or(String::new(), |x| {
            format!(
                "\nexhaustive check: {} of {} pairs have a free path in the graph; {} of them answered OK ({:.1} %); {} OK without one",
                x.free_path,
                x.pairs,
                x.answered_ok,
                100.0 * x.answered_ok as f64 / x.free_path.max(1) as f64,
                x.ok_without_free_path
            )
        }) + &self.reference.map_or(String::new(), |x| {
            format!(
                "\nrrt reference: {} of {} pairs answered OK ({} bridged); the reference solved {} of the rest: {:.1} % of the solvable answered",
                x.answered_ok,
                x.pairs,
                x.bridged,
                x.solved_by_reference,
                100.0 * x.share()
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn p9999_is_the_worst_but_one_in_ten_thousand() {
        let mut v: Vec<u64> = (1..=10_000).rev().collect();
        let p = Percentiles::from_ns(&mut v);
        assert_eq!((p.p999, p.p9999, p.max), (9.99, 9.999, 10.0));
        assert!(p.summary().contains("p99.99 10.0  max 10.0"));
    }
}
