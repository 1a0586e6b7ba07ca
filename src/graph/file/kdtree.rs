//! A kd-tree laid out flat in three arrays, with no pointers to validate.
//!
//! The tree over positions `lo..hi` has its node at `mid = lo + (hi − lo)/2`;
//! its left subtree is `lo..mid`, its right `mid+1..hi`. `perm[pos]` is the
//! neuron at tree position `pos`, `split[pos]` the dimension that node splits,
//! and `points[pos·dof..]` its weights (copied in tree order, so a search walks
//! memory that is close together). Every point left of a node has
//! `coord[split] ≤` the node's, every point right `≥` (the invariant that
//! [`validate`] checks and that makes [`nearest`] exact).
//!
//! Distances are computed in f64 from the f32 values, in joint order, exactly as
//! [`nearest_brute`] does, so both return the same neuron (ties: lowest index).

/// Why a flat kd-tree is not valid.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KdError {
    /// An array has the wrong length.
    #[error("kd-tree array `{array}` has {len} entries, expected {expected}")]
    Length {
        /// Which array.
        array: &'static str,
        /// Its length.
        len: usize,
        /// The length it must have.
        expected: usize,
    },
    /// `perm` is not a permutation of `0..n`.
    #[error("kd-tree permutation entry {pos} = {value} is out of range or repeated (n = {n})")]
    NotPermutation {
        /// Tree position.
        pos: usize,
        /// The entry.
        value: u32,
        /// Neuron count.
        n: usize,
    },
    /// A split dimension is `≥ dof`.
    #[error("kd-tree node {pos} splits dimension {dim}, but dof = {dof}")]
    SplitDim {
        /// Tree position.
        pos: usize,
        /// The dimension.
        dim: u8,
        /// Joint count.
        dof: usize,
    },
    /// The copied points differ from the neuron weights they stand for.
    #[error("kd-tree point at position {pos} differs from the weights of neuron {neuron}")]
    PointMismatch {
        /// Tree position.
        pos: usize,
        /// Neuron it names.
        neuron: u32,
    },
    /// A point lies on the wrong side of a node's split plane.
    #[error("kd-tree point at position {pos} lies on the wrong side of node {node}")]
    Partition {
        /// The node.
        node: usize,
        /// The misplaced point.
        pos: usize,
    },
}

/// A built tree, ready to be written.
#[derive(Debug, Clone, PartialEq)]
pub struct FlatKdTree {
    /// Tree position → neuron.
    pub perm: Vec<u32>,
    /// Split dimension per tree position.
    pub split: Vec<u8>,
    /// Weights in tree order, `n × dof`.
    pub points: Vec<f32>,
}

/// Builds the tree over `weights` (`n × dof`, row-major). Each node splits the
/// dimension of largest spread of its range (robust to joints with very
/// different ranges).
pub fn build(weights: &[f32], dof: usize) -> FlatKdTree {
    let n = weights.len().checked_div(dof).unwrap_or(0);
    let mut perm: Vec<u32> = (0..n as u32).collect();
    let mut split = vec![0u8; n];
    build_range(weights, dof, &mut perm, &mut split, 0, n);
    let mut points = Vec::with_capacity(n * dof);
    for &i in &perm {
        points.extend_from_slice(&weights[i as usize * dof..(i as usize + 1) * dof]);
    }
    FlatKdTree {
        perm,
        split,
        points,
    }
}

fn build_range(w: &[f32], dof: usize, perm: &mut [u32], split: &mut [u8], lo: usize, hi: usize) {
    if hi - lo <= 1 {
        return;
    }
    let mut best = (0usize, f32::NEG_INFINITY);
    for d in 0..dof {
        let (mut mn, mut mx) = (f32::INFINITY, f32::NEG_INFINITY);
        for &i in &perm[lo..hi] {
            let v = w[i as usize * dof + d];
            mn = mn.min(v);
            mx = mx.max(v);
        }
        if mx - mn > best.1 {
            best = (d, mx - mn);
        }
    }
    let d = best.0;
    let mid = lo + (hi - lo) / 2;
    perm[lo..hi].select_nth_unstable_by(mid - lo, |&a, &b| {
        w[a as usize * dof + d]
            .total_cmp(&w[b as usize * dof + d])
            .then(a.cmp(&b))
    });
    split[mid] = d as u8;
    build_range(w, dof, perm, split, lo, mid);
    build_range(w, dof, perm, split, mid + 1, hi);
}

/// Squared distance in f64 from the f32 point, in joint order.
#[inline]
fn dist2(q: &[f64], p: &[f32]) -> f64 {
    let mut s = 0.0;
    for (a, &b) in q.iter().zip(p) {
        let d = a - b as f64;
        s += d * d;
    }
    s
}

/// Nearest neuron to `q` among `weights` by brute force: `(index, squared distance)`,
/// ties to the lowest index. `n` must be ≥ 1.
pub fn nearest_brute(weights: &[f32], dof: usize, q: &[f64]) -> (usize, f64) {
    let mut best = (usize::MAX, f64::INFINITY);
    for (i, p) in weights.chunks_exact(dof).enumerate() {
        let d = dist2(q, p);
        if d < best.1 {
            best = (i, d);
        }
    }
    best
}

/// Ranges of at most this many points are scanned linearly (fewer, better
/// predicted branches than descending to single points).
const LEAF: usize = 8;

/// Relative slack on the pruning bound: the cell lower bound is computed in
/// floating point and may round up; the slack keeps pruning strictly
/// conservative, so results equal brute force exactly.
const PRUNE_SLACK: f64 = 1e-9;

/// Nearest neuron to `q` through the tree: `(neuron, squared distance)`, ties to
/// the lowest neuron index; `(usize::MAX, inf)` for an empty tree. `q` has `dof`
/// (≤ 64) values. No allocation: recursion depth is about `log2(n / 8)`.
#[inline]
pub fn nearest(perm: &[u32], split: &[u8], points: &[f32], dof: usize, q: &[f64]) -> (usize, f64) {
    nearest_within(perm, split, points, dof, q, f64::INFINITY)
}

/// Like [`nearest`], but only among neurons with squared distance `≤ max_d2`:
/// `(usize::MAX, max_d2)` if there is none. A far query (which the planner
/// refuses anyway) then costs a few node visits, not a scan of the tree.
pub fn nearest_within(
    perm: &[u32],
    split: &[u8],
    points: &[f32],
    dof: usize,
    q: &[f64],
    max_d2: f64,
) -> (usize, f64) {
    let mut best = [(usize::MAX, max_d2)];
    match k_nearest_within(perm, split, points, dof, q, max_d2, &mut best) {
        0 => (usize::MAX, max_d2),
        _ => best[0],
    }
}

/// The `out.len()` nearest neurons to `q` with squared distance `≤ max_d2`,
/// into `out` in order of distance (ties: lower neuron index first); returns
/// how many were found (the rest of `out` is unspecified). No allocation: the
/// caller owns `out`.
pub fn k_nearest_within(
    perm: &[u32],
    split: &[u8],
    points: &[f32],
    dof: usize,
    q: &[f64],
    max_d2: f64,
    out: &mut [(usize, f64)],
) -> usize {
    if out.is_empty() {
        return 0;
    }
    let mut s = Search {
        perm,
        split,
        points,
        dof,
        q,
        max_d2,
        best: out,
        len: 0,
        off: [0.0; super::format::MAX_DOF as usize],
    };
    s.go(0, perm.len(), 0.0);
    s.len
}

struct Search<'a> {
    perm: &'a [u32],
    split: &'a [u8],
    points: &'a [f32],
    dof: usize,
    q: &'a [f64],
    max_d2: f64,
    /// The best found so far, sorted by (distance, index); `best[..len]` used.
    best: &'a mut [(usize, f64)],
    len: usize,
    /// Per-dimension distance from `q` to the current cell (Arya & Mount's incremental bound).
    off: [f64; super::format::MAX_DOF as usize],
}

impl Search<'_> {
    /// The squared distance a point must not exceed to enter `best`.
    #[inline]
    fn bound(&self) -> f64 {
        if self.len == self.best.len() {
            self.best[self.len - 1].1
        } else {
            self.max_d2
        }
    }

    #[inline]
    fn visit(&mut self, pos: usize) {
        let p = &self.points[pos * self.dof..(pos + 1) * self.dof];
        let d = dist2(self.q, p);
        if d > self.bound() {
            return;
        }
        let idx = self.perm[pos] as usize;
        let full = self.len == self.best.len();
        if full {
            let last = self.best[self.len - 1];
            if d == last.1 && idx > last.0 {
                return;
            }
        }
        // Insertion into the short sorted array (k is small).
        let mut k = if full { self.len - 1 } else { self.len };
        while k > 0 && {
            let (pi, pd) = self.best[k - 1];
            pd > d || (pd == d && pi > idx)
        } {
            self.best[k] = self.best[k - 1];
            k -= 1;
        }
        self.best[k] = (idx, d);
        if !full {
            self.len += 1;
        }
    }

    /// Searches positions `lo..hi`, whose cell is at squared distance ≥ `rd` from `q`.
    fn go(&mut self, lo: usize, hi: usize, rd: f64) {
        if hi - lo <= LEAF {
            for pos in lo..hi {
                self.visit(pos);
            }
            return;
        }
        let mid = lo + (hi - lo) / 2;
        self.visit(mid);
        let dim = self.split[mid] as usize;
        let diff = self.q[dim] - self.points[mid * self.dof + dim] as f64;
        let (near, far) = if diff < 0.0 {
            ((lo, mid), (mid + 1, hi))
        } else {
            ((mid + 1, hi), (lo, mid))
        };
        self.go(near.0, near.1, rd);
        // The far cell lies beyond the split plane: its distance along `dim` is at
        // least |diff| (and at least the parent's, which |diff| then exceeds).
        let old = self.off[dim];
        let rd_far = rd - old * old + diff * diff;
        // Not `<`: a point at exactly the bound may have a lower index.
        if rd_far <= self.bound() * (1.0 + PRUNE_SLACK) {
            self.off[dim] = diff;
            self.go(far.0, far.1, rd_far);
            self.off[dim] = old;
        }
    }
}

/// Checks everything [`nearest`] relies on: lengths, the permutation, split
/// dimensions, points equal to the weights they copy, and the partition
/// invariant at every node (O(n log n)). `weights` is `n × dof`.
pub fn validate(
    perm: &[u32],
    split: &[u8],
    points: &[f32],
    weights: &[f32],
    dof: usize,
) -> Result<(), KdError> {
    let n = weights.len() / dof;
    for (array, len, expected) in [
        ("perm", perm.len(), n),
        ("split", split.len(), n),
        ("points", points.len(), n * dof),
    ] {
        if len != expected {
            return Err(KdError::Length {
                array,
                len,
                expected,
            });
        }
    }
    let mut seen = vec![false; n];
    for (pos, &v) in perm.iter().enumerate() {
        if v as usize >= n || seen[v as usize] {
            return Err(KdError::NotPermutation { pos, value: v, n });
        }
        seen[v as usize] = true;
        let (a, b) = (pos * dof, v as usize * dof);
        // Bitwise equality: NaN patterns and -0.0 must match too.
        let same = points[a..a + dof]
            .iter()
            .zip(&weights[b..b + dof])
            .all(|(x, y)| x.to_bits() == y.to_bits());
        if !same {
            return Err(KdError::PointMismatch { pos, neuron: v });
        }
    }
    check_range(split, points, dof, 0, n)
}

fn check_range(
    split: &[u8],
    points: &[f32],
    dof: usize,
    lo: usize,
    hi: usize,
) -> Result<(), KdError> {
    if hi - lo <= 1 {
        return Ok(());
    }
    let mid = lo + (hi - lo) / 2;
    let dim = split[mid];
    if dim as usize >= dof {
        return Err(KdError::SplitDim { pos: mid, dim, dof });
    }
    let s = points[mid * dof + dim as usize];
    let coord = |pos: usize| points[pos * dof + dim as usize];
    for pos in lo..mid {
        // `is_some_and` also refuses NaN.
        if !coord(pos).partial_cmp(&s).is_some_and(|o| o.is_le()) {
            return Err(KdError::Partition { node: mid, pos });
        }
    }
    for pos in mid + 1..hi {
        if !coord(pos).partial_cmp(&s).is_some_and(|o| o.is_ge()) {
            return Err(KdError::Partition { node: mid, pos });
        }
    }
    check_range(split, points, dof, lo, mid)?;
    check_range(split, points, dof, mid + 1, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg_points(n: usize, dof: usize, seed: u64) -> Vec<f32> {
        let mut s = seed;
        (0..n * dof)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((s >> 33) as f32 / (1u64 << 31) as f32) * 6.0 - 3.0
            })
            .collect()
    }

    #[test]
    fn matches_brute_force_including_duplicates() {
        let dof = 6;
        let mut w = lcg_points(500, dof, 7);
        // Duplicate points: ties must go to the lowest index.
        let dup: Vec<f32> = w[10 * dof..11 * dof].to_vec();
        w[400 * dof..401 * dof].copy_from_slice(&dup);
        w[5 * dof..6 * dof].copy_from_slice(&dup);
        let t = build(&w, dof);
        validate(&t.perm, &t.split, &t.points, &w, dof).unwrap();
        let qs = lcg_points(300, dof, 99);
        for q in qs.chunks_exact(dof) {
            let q: Vec<f64> = q.iter().map(|&v| v as f64).collect();
            assert_eq!(
                nearest(&t.perm, &t.split, &t.points, dof, &q),
                nearest_brute(&w, dof, &q)
            );
        }
        let q: Vec<f64> = dup.iter().map(|&v| v as f64).collect();
        assert_eq!(nearest(&t.perm, &t.split, &t.points, dof, &q).0, 5);
    }

    #[test]
    fn nearest_within_limits_the_radius() {
        let dof = 3;
        let w = lcg_points(200, dof, 5);
        let t = build(&w, dof);
        let q = [10.0, 10.0, 10.0];
        let (i, d2) = nearest_brute(&w, dof, &q);
        assert_eq!(
            nearest_within(&t.perm, &t.split, &t.points, dof, &q, d2 * 0.999).0,
            usize::MAX
        );
        assert_eq!(
            nearest_within(&t.perm, &t.split, &t.points, dof, &q, d2),
            (i, d2)
        );
    }

    #[test]
    fn k_nearest_within_matches_a_sorted_brute_force() {
        let dof = 6;
        let mut w = lcg_points(700, dof, 11);
        let dup: Vec<f32> = w[3 * dof..4 * dof].to_vec();
        w[600 * dof..601 * dof].copy_from_slice(&dup);
        let t = build(&w, dof);
        let mut out = [(0usize, 0f64); 12];
        for (n, q) in lcg_points(100, dof, 21).chunks_exact(dof).enumerate() {
            let q: Vec<f64> = q.iter().map(|&v| v as f64 * 0.7).collect();
            let r2 = [4.0, 9.0, 25.0, f64::INFINITY][n % 4];
            let mut all: Vec<(usize, f64)> = w
                .chunks_exact(dof)
                .map(|p| dist2(&q, p))
                .enumerate()
                .filter(|&(_, d)| d <= r2)
                .collect();
            all.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
            all.truncate(out.len());
            let k = k_nearest_within(&t.perm, &t.split, &t.points, dof, &q, r2, &mut out);
            assert_eq!(&out[..k], &all[..], "query {n}");
        }
        let q: Vec<f64> = dup.iter().map(|&v| v as f64).collect();
        let k = k_nearest_within(&t.perm, &t.split, &t.points, dof, &q, 0.0, &mut out);
        assert_eq!(&out[..k], &[(3, 0.0), (600, 0.0)]);
    }

    #[test]
    fn validate_catches_a_broken_partition() {
        let dof = 2;
        let w = lcg_points(64, dof, 3);
        let mut t = build(&w, dof);
        // Swap the root's neighbours across the plane and fix the points so only the partition is wrong.
        let (a, b) = (0usize, 63usize);
        t.perm.swap(a, b);
        for d in 0..dof {
            t.points.swap(a * dof + d, b * dof + d);
        }
        assert!(matches!(
            validate(&t.perm, &t.split, &t.points, &w, dof),
            Err(KdError::Partition { .. })
        ));
    }
}
