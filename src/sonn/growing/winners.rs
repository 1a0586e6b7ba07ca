//! Winner search of the growing models: the one two-best loop ([`TwoBest`]), BMU
//! blocking (SPEC §0.2) and the exact pruned search that GNG, MGNG/γ-GNG and SGNG share.
//!
//! Ties go to the lowest index everywhere: candidates are offered in index order and
//! only a strictly smaller value replaces a kept one.

use std::collections::VecDeque;

use super::edges::Edges;

/// The two smallest values offered, with their indices; ties keep the earlier offer.
#[derive(Debug, Clone, Copy)]
pub struct TwoBest {
    b1: usize,
    v1: f64,
    b2: usize,
    v2: f64,
}

impl Default for TwoBest {
    fn default() -> Self {
        TwoBest {
            b1: usize::MAX,
            v1: f64::INFINITY,
            b2: usize::MAX,
            v2: f64::INFINITY,
        }
    }
}

impl TwoBest {
    /// Offers index `i` with value `v`.
    #[inline]
    pub fn offer(&mut self, i: usize, v: f64) {
        if v < self.v2 {
            if v < self.v1 {
                self.b2 = self.b1;
                self.v2 = self.v1;
                self.b1 = i;
                self.v1 = v;
            } else {
                self.b2 = i;
                self.v2 = v;
            }
        }
    }

    /// The smallest offer, if any value below infinity was offered.
    pub fn best(&self) -> Option<(usize, f64)> {
        (self.b1 != usize::MAX).then_some((self.b1, self.v1))
    }

    /// The second smallest offer.
    pub fn second(&self) -> Option<(usize, f64)> {
        (self.b2 != usize::MAX).then_some((self.b2, self.v2))
    }

    /// The second smallest value (infinity if fewer than two were kept).
    pub fn second_value(&self) -> f64 {
        self.v2
    }

    /// The smallest offer other than index `i`.
    pub fn best_except(&self, i: usize) -> Option<(usize, f64)> {
        match self.best() {
            Some((b, _)) if b == i => self.second(),
            other => other,
        }
    }
}

/// BMU blocking (SPEC §0.2): the last B winners may not be the winner s1; with
/// `second_too` (an experiment, not the spec) not the second winner s2 either.
#[derive(Debug, Clone, Copy)]
pub struct Blocked<'a> {
    /// The last B winners.
    pub recent: &'a VecDeque<usize>,
    /// Bar them from s2 as well.
    pub second_too: bool,
}

static NOTHING: VecDeque<usize> = VecDeque::new();

impl Blocked<'static> {
    /// No blocking.
    pub fn none() -> Self {
        Blocked {
            recent: &NOTHING,
            second_too: false,
        }
    }
}

impl Blocked<'_> {
    /// Whether nothing is blocked.
    pub fn is_empty(&self) -> bool {
        self.recent.is_empty()
    }

    /// Whether `i` may not be s1.
    #[inline]
    pub fn first(&self, i: usize) -> bool {
        !self.recent.is_empty() && self.recent.contains(&i)
    }

    /// Whether `i` may not be s2.
    #[inline]
    pub fn second(&self, i: usize) -> bool {
        self.second_too && self.first(i)
    }
}

/// Winner and second winner of candidates offered in index order: s1 is the best one
/// that is not blocked, s2 the best other one that may be second.
#[derive(Debug, Clone, Copy, Default)]
pub struct Winners {
    first: TwoBest,
    any: TwoBest,
}

impl Winners {
    /// Offers candidate `i` with exact distance `v`.
    #[inline]
    pub fn offer(&mut self, i: usize, v: f64, blocked: &Blocked) {
        if blocked.is_empty() {
            self.first.offer(i, v);
            return;
        }
        if !blocked.first(i) {
            self.first.offer(i, v);
        }
        if !blocked.second(i) {
            self.any.offer(i, v);
        }
    }

    /// `((s1, d1), (s2, d2))`, if both exist.
    pub fn pick(&self, blocked: &Blocked) -> Option<((usize, f64), (usize, f64))> {
        let s1 = self.first.best()?;
        let s2 = if blocked.is_empty() {
            self.first.second()?
        } else {
            self.any.best_except(s1.0)?
        };
        Some((s1, s2))
    }

    /// The winner alone.
    pub fn first(&self) -> Option<(usize, f64)> {
        self.first.best()
    }

    /// The best candidate other than `i` that may be second.
    pub fn second_except(&self, i: usize, blocked: &Blocked) -> Option<(usize, f64)> {
        if blocked.is_empty() {
            self.first.best_except(i)
        } else {
            self.any.best_except(i)
        }
    }
}

/// Winner `s1` (not in `blocked`) and second winner `s2 = argmin_{i≠s1}` of `d`;
/// ties → lowest index (SPEC §0.2). Needs at least two entries and one unblocked.
pub fn two_best(d: &[f64], blocked: &[usize]) -> (usize, usize) {
    let recent: VecDeque<usize> = blocked.iter().copied().collect();
    let b = Blocked {
        recent: &recent,
        second_too: false,
    };
    full_scan(d.len(), &b, |i| d[i])
}

/// `(s1, s2)` over all `n` neurons with exact distances `exact(i)`. Without finite
/// distances the lowest admissible indices are taken, so the indices stay valid.
pub fn full_scan(n: usize, blocked: &Blocked, exact: impl Fn(usize) -> f64) -> (usize, usize) {
    let mut w = Winners::default();
    for i in 0..n {
        w.offer(i, exact(i), blocked);
    }
    let s1 = w
        .first()
        .map(|(i, _)| i)
        .or_else(|| (0..n).find(|&i| !blocked.first(i)))
        .unwrap_or(0);
    let s2 = w
        .second_except(s1, blocked)
        .map(|(i, _)| i)
        .unwrap_or(if s1 == 0 { 1 } else { 0 });
    (s1, s2)
}

/// The winner search's state between steps, not part of a checkpoint: a buffer for the
/// bounds, last step's two winners (hints: they set the speed, never the result), and
/// whether the full scan runs instead (the reference the pruned search is tested against).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SearchState {
    /// Lower bounds or distances of every neuron, reused between steps.
    pub buf: Vec<f64>,
    /// Last step's winner and second winner.
    pub last: Option<(usize, usize)>,
    /// Scan every neuron instead of the pruned search.
    pub exhaustive: bool,
}

/// Search hints: last step's winner and second winner and the winner's neighbours.
/// They only decide how tight the first bound is, never the result.
pub fn hints(last: Option<(usize, usize)>, edges: &Edges) -> Vec<usize> {
    let mut h = Vec::with_capacity(16);
    if let Some((r, s)) = last {
        h.push(r);
        h.push(s);
        if r < edges.n_nodes() {
            h.extend(edges.neighbors(r).iter().map(|&(n, _)| n as usize));
        }
    }
    h
}

/// The exact pruned search. `lb[i]` is a cheap lower bound of neuron i's exact distance
/// `exact(i)`, in a scale that `threshold` maps an exact distance to. The exact
/// distances of a few distinct admissible neurons (the two with the smallest bound and
/// the `hints`) bound the second-best value U; only neurons with
/// `lb ≤ threshold(U)` can be s1 or s2, and only they are evaluated, in index order,
/// so the result and its ties equal the full scan's. `None` when no finite bound exists
/// (the caller scans everything).
pub fn pruned(
    lb: &[f64],
    hints: &[usize],
    blocked: &Blocked,
    exact: impl Fn(usize) -> f64,
    threshold: impl Fn(f64) -> f64,
) -> Option<((usize, f64), (usize, f64))> {
    let n = lb.len();
    let mut near = TwoBest::default();
    // This loop runs over every neuron each step: without blocking it is the bare
    // two-best loop; with it, the blocked test runs only for a would-be improvement.
    if blocked.is_empty() {
        for (i, &l) in lb.iter().enumerate() {
            near.offer(i, l);
        }
    } else {
        for (i, &l) in lb.iter().enumerate() {
            if l < near.second_value() && !blocked.first(i) {
                near.offer(i, l);
            }
        }
    }
    // The bound must come from distinct neurons that may win: a neuron counted twice
    // would make U its own distance and cut off the true second winner.
    let mut probe: Vec<usize> = [near.best(), near.second()]
        .into_iter()
        .flatten()
        .map(|(i, _)| i)
        .chain(
            hints
                .iter()
                .copied()
                .filter(|&i| i < n && !blocked.first(i)),
        )
        .collect();
    probe.sort_unstable();
    probe.dedup();
    let mut u = TwoBest::default();
    for &i in &probe {
        u.offer(i, exact(i));
    }
    let thr = threshold(u.second_value());
    if !thr.is_finite() {
        return None;
    }
    let mut w = Winners::default();
    for (i, &l) in lb.iter().enumerate() {
        if l > thr {
            continue;
        }
        w.offer(i, exact(i), blocked);
    }
    w.pick(blocked)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_best_ties_and_blocking() {
        assert_eq!(two_best(&[1.0, 1.0, 1.0], &[]), (0, 1));
        assert_eq!(two_best(&[3.0, 1.0, 2.0, 1.0], &[]), (1, 3));
        // Blocked 1 cannot be s1, but can be s2.
        assert_eq!(two_best(&[3.0, 1.0, 2.0], &[1]), (2, 1));
        assert_eq!(two_best(&[2.0, 1.0, 1.0], &[]), (1, 2));
        // No finite distance: valid indices anyway.
        assert_eq!(two_best(&[f64::INFINITY; 3], &[0]), (1, 0));
    }

    #[test]
    fn pruned_equals_full_scan_with_blocking() {
        let d: Vec<f64> = (0..50).map(|i| ((i * 37 % 17) as f64).sqrt()).collect();
        // A lower bound: the exact value shrunk.
        let lb: Vec<f64> = d.iter().map(|v| v * 0.9).collect();
        for recent in [vec![], vec![0usize], vec![0, 17, 34]] {
            for second_too in [false, true] {
                let recent: VecDeque<usize> = recent.iter().copied().collect();
                let b = Blocked {
                    recent: &recent,
                    second_too,
                };
                let got = pruned(&lb, &[3, 3, 49, 99], &b, |i| d[i], |u| u).unwrap();
                let want = full_scan(d.len(), &b, |i| d[i]);
                assert_eq!((got.0 .0, got.1 .0), want, "{recent:?} {second_too}");
            }
        }
    }
}
