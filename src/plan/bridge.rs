//! A bounded, seeded, bidirectional RRT-Connect (Kuffner & LaValle 2000)
//! between two sets of roots, for the ends of a request that no straight
//! segment joins to the roadmap, and for cuts between two parts of it.
//!
//! Tree A grows from its roots (e.g. the request's start), tree B from its
//! own (e.g. the neurons nearest that end, each tagged with its neuron id).
//! Each round samples a configuration, extends one tree one step towards it,
//! and pulls the other tree towards the new node step by step (RRT-Connect's
//! greedy connect); then the trees swap roles. With a [`Region`], every new
//! node of tree A also tries a straight segment to its nearest neurons: any
//! neuron of the roadmap counts as the goal. Every edge of both trees is
//! checked with [`MotionCheck::segment_free`] on the exact values the path
//! carries (nodes are rounded to f32 before they are checked, as the wire
//! carries them), so a bridge is checked like every other segment of a plan.
//!
//! Bounded and deterministic: the trees live in arrays sized at construction
//! (`plan` allocates nothing), a run stops at `max_nodes` per tree or at its
//! deadline, and the samples come from a ChaCha stream seeded by the caller
//! (the planner seeds it from the request's ends: the same request gives the
//! same bridge).

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sonnplan_ipc::MAX_DOF;

use super::check::MotionCheck;
use crate::graph::file::FileView;

/// Longest step a tree grows by (Euclidean, rad): the segment each check covers.
pub const STEP: f64 = 0.35;
/// Half width (rad, per joint) of the box around tree A's first root that
/// every other sample is drawn from (the rest: the whole joint range), so a
/// bridge looks near its end first.
pub const LOCAL_SPAN: f64 = 1.0;
/// Neurons a new node of tree A tries to reach with a [`Region`].
pub const REGION_TRIES: usize = 2;
/// A root tag that names no neuron.
pub const NO_NEURON: u32 = u32::MAX;

/// The roadmap as a goal region: a new node of tree A that reaches one of
/// its nearest neurons within `radius` (rad) by a free segment ends the run.
#[derive(Clone, Copy)]
pub struct Region<'a> {
    /// The roadmap's neurons (kd-tree).
    pub view: FileView<'a>,
    /// How far a node may be from the neuron it tries (rad).
    pub radius: f64,
}

/// Why a bridge run found no way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum BridgeFail {
    /// A tree reached `max_nodes` before the trees met.
    #[error("the bridge grew its node budget without meeting the other side")]
    Exhausted,
    /// The deadline passed before the trees met.
    #[error("the deadline passed while the bridge grew")]
    Deadline,
    /// A side has no root (nothing to grow from).
    #[error("a side of the bridge has no root")]
    NoRoot,
}

/// Where a successful run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Meet {
    /// The tag of tree B's root the path ends at, or the neuron the
    /// [`Region`] step reached ([`NO_NEURON`] for an untagged root).
    pub tag: u32,
    /// Nodes grown in both trees (roots not counted).
    pub nodes: usize,
}

struct Tree {
    q: Vec<f64>,
    parent: Vec<u32>,
    tag: Vec<u32>,
    len: usize,
}

const ROOT: u32 = u32::MAX;

impl Tree {
    fn new(cap: usize, dof: usize) -> Tree {
        Tree {
            q: vec![0.0; cap * dof],
            parent: vec![ROOT; cap],
            tag: vec![NO_NEURON; cap],
            len: 0,
        }
    }

    fn full(&self) -> bool {
        self.len == self.parent.len()
    }

    fn node(&self, i: usize, dof: usize) -> &[f64] {
        &self.q[i * dof..(i + 1) * dof]
    }

    fn push(&mut self, q: &[f64], parent: u32, tag: u32) -> usize {
        let dof = q.len();
        let i = self.len;
        self.q[i * dof..(i + 1) * dof].copy_from_slice(q);
        self.parent[i] = parent;
        self.tag[i] = tag;
        self.len += 1;
        i
    }

    /// The node nearest `q` (linear: trees stay small).
    fn nearest(&self, q: &[f64]) -> usize {
        let dof = q.len();
        let mut best = (0, f64::INFINITY);
        for i in 0..self.len {
            let d = dist2(self.node(i, dof), q);
            if d < best.1 {
                best = (i, d);
            }
        }
        best.0
    }
}

/// The bridge's trees and its output path, sized once.
pub struct Bridge {
    dof: usize,
    lo: [f64; MAX_DOF],
    hi: [f64; MAX_DOF],
    trees: [Tree; 2],
    path: Vec<[f32; MAX_DOF]>,
    near: Vec<(usize, f64)>,
}

impl Bridge {
    /// Trees of at most `max_nodes` nodes each (roots included) for
    /// configurations within `limits` (`[low, high]` per joint, `dof` of them).
    pub fn new(limits: &[[f32; 2]], max_nodes: usize) -> Bridge {
        let dof = limits.len().min(MAX_DOF);
        let (mut lo, mut hi) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        for j in 0..dof {
            lo[j] = limits[j][0] as f64;
            hi[j] = limits[j][1] as f64;
        }
        let cap = max_nodes;
        Bridge {
            dof,
            lo,
            hi,
            trees: [Tree::new(cap, dof), Tree::new(cap, dof)],
            path: Vec::with_capacity(2 * cap + 1),
            near: vec![(0, 0.0); REGION_TRIES],
        }
    }

    /// Node budget per tree (0: bridging is off).
    pub fn max_nodes(&self) -> usize {
        self.trees[0].parent.len()
    }

    /// Empties both trees (before adding the roots of a new run).
    pub fn clear(&mut self) {
        self.trees[0].len = 0;
        self.trees[1].len = 0;
        self.path.clear();
    }

    /// Adds a root to tree A (`side` false) or B (`side` true), tagged with
    /// `tag` (a neuron id or [`NO_NEURON`]); false when the tree is full. The
    /// root must be free: it is not checked here.
    pub fn add_root(&mut self, side: bool, q: &[f64], tag: u32) -> bool {
        let t = &mut self.trees[side as usize];
        if t.full() || q.len() != self.dof {
            return false;
        }
        t.push(q, ROOT, tag);
        true
    }

    /// The path of the last successful [`Bridge::run`]: from a root of tree A
    /// to the root of tree B (or the neuron of the region step) it met, both
    /// included, `dof` values per row.
    pub fn path(&self) -> &[[f32; MAX_DOF]] {
        &self.path
    }

    /// Grows the trees until they meet (or tree A meets `region`), a tree is
    /// full, or `until`; samples from a stream seeded with `seed`.
    pub fn run<C: MotionCheck>(
        &mut self,
        check: &mut C,
        region: Option<Region<'_>>,
        seed: u64,
        until: Instant,
    ) -> Result<Meet, BridgeFail> {
        if self.trees[0].len == 0 || (self.trees[1].len == 0 && region.is_none()) {
            return Err(BridgeFail::NoRoot);
        }
        let dof = self.dof;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut center = [0.0; MAX_DOF];
        center[..dof].copy_from_slice(self.trees[0].node(0, dof));
        let roots = self.trees[0].len + self.trees[1].len;
        let mut sample = [0.0; MAX_DOF];
        let mut side = 0usize;
        for round in 0u32.. {
            if round % 4 == 0 && Instant::now() > until {
                return Err(BridgeFail::Deadline);
            }
            if self.trees[0].full() || self.trees[1].full() {
                return Err(BridgeFail::Exhausted);
            }
            let local = round % 2 == 0;
            for j in 0..dof {
                let (lo, hi) = if local {
                    (
                        (center[j] - LOCAL_SPAN).max(self.lo[j]),
                        (center[j] + LOCAL_SPAN).min(self.hi[j]),
                    )
                } else {
                    (self.lo[j], self.hi[j])
                };
                sample[j] = lo + (hi - lo) * rng.random::<f64>();
            }
            // An empty tree B (region only): tree A grows every round.
            if self.trees[1].len == 0 {
                side = 0;
            }
            let Some(new) = self.extend(check, side, &sample[..dof]) else {
                side ^= usize::from(self.trees[1].len > 0);
                continue;
            };
            if side == 0 {
                if let Some(r) = region {
                    if let Some(tag) = self.reach_region(check, new, r) {
                        let nodes = self.trees[0].len + self.trees[1].len - roots;
                        return Ok(Meet { tag, nodes });
                    }
                }
            }
            let other = side ^ 1;
            if self.trees[other].len > 0 {
                let mut target = [0.0; MAX_DOF];
                target[..dof].copy_from_slice(self.trees[side].node(new, dof));
                if let Some(reached) = self.connect(check, other, &target[..dof]) {
                    let (a, b) = if side == 0 {
                        (new, reached)
                    } else {
                        (reached, new)
                    };
                    let tag = self.write_path(a, Some(b), NO_NEURON, None);
                    let nodes = self.trees[0].len + self.trees[1].len - roots;
                    return Ok(Meet { tag, nodes });
                }
                side = other;
            }
        }
        unreachable!("the loop returns")
    }

    /// Grows tree `side` one step (at most [`STEP`]) from its node nearest
    /// `target`; the new node's index, or `None` if the step collides.
    fn extend<C: MotionCheck>(
        &mut self,
        check: &mut C,
        side: usize,
        target: &[f64],
    ) -> Option<usize> {
        let from = self.trees[side].nearest(target);
        self.step_from(check, side, from, target)
    }

    /// One step of tree `side` from node `from` towards `target` (rounded to
    /// f32 as the wire carries it: the checked segment is the served one).
    fn step_from<C: MotionCheck>(
        &mut self,
        check: &mut C,
        side: usize,
        from: usize,
        target: &[f64],
    ) -> Option<usize> {
        let dof = self.dof;
        let t = &mut self.trees[side];
        if t.full() {
            return None;
        }
        let mut a = [0.0; MAX_DOF];
        a[..dof].copy_from_slice(t.node(from, dof));
        let d = dist2(&a[..dof], target).sqrt();
        let s = if d <= STEP { 1.0 } else { STEP / d };
        let mut q = [0.0; MAX_DOF];
        for j in 0..dof {
            q[j] = if s == 1.0 {
                target[j] as f32 as f64
            } else {
                (a[j] + (target[j] - a[j]) * s) as f32 as f64
            };
        }
        if q[..dof] == a[..dof] || check.segment_free(&a[..dof], &q[..dof]).is_err() {
            return None;
        }
        let tag = t.tag[from];
        Some(t.push(&q[..dof], from as u32, tag))
    }

    /// Pulls tree `side` towards `target` step by step; the node that lands
    /// on `target` (the trees meet there), or `None` when a step collides.
    fn connect<C: MotionCheck>(
        &mut self,
        check: &mut C,
        side: usize,
        target: &[f64],
    ) -> Option<usize> {
        let dof = self.dof;
        let mut at = self.trees[side].nearest(target);
        loop {
            if self.trees[side].node(at, dof) == target {
                return Some(at);
            }
            at = self.step_from(check, side, at, target)?;
        }
    }

    /// Tries straight segments from node `new` of tree A to its nearest
    /// neurons; on success writes the path and returns the neuron.
    fn reach_region<C: MotionCheck>(
        &mut self,
        check: &mut C,
        new: usize,
        r: Region<'_>,
    ) -> Option<u32> {
        let dof = self.dof;
        let mut q = [0.0; MAX_DOF];
        q[..dof].copy_from_slice(self.trees[0].node(new, dof));
        let n = r.view.k_nearest_within(&q[..dof], r.radius, &mut self.near);
        for k in 0..n {
            let i = self.near[k].0;
            let mut w = [0.0; MAX_DOF];
            for (d, s) in w.iter_mut().zip(r.view.weight_f32(i)) {
                *d = *s as f64;
            }
            if check.segment_free(&q[..dof], &w[..dof]).is_ok() {
                return Some(self.write_path(new, None, i as u32, Some(r.view.weight_f32(i))));
            }
        }
        None
    }

    /// Writes the path A-root … `a` (… `b` … B-root, or the neuron row
    /// `end`) and returns the tag it ends at.
    fn write_path(&mut self, a: usize, b: Option<usize>, neuron: u32, end: Option<&[f32]>) -> u32 {
        let dof = self.dof;
        self.path.clear();
        let row = |q: &[f64]| {
            let mut r = [0f32; MAX_DOF];
            for (d, s) in r.iter_mut().zip(q) {
                *d = *s as f32;
            }
            r
        };
        let ta = &self.trees[0];
        let mut i = a as u32;
        while i != ROOT {
            self.path.push(row(ta.node(i as usize, dof)));
            i = ta.parent[i as usize];
        }
        self.path.reverse();
        let mut tag = neuron;
        if let Some(b) = b {
            let tb = &self.trees[1];
            tag = tb.tag[b];
            // The meeting node is in both trees: once.
            let mut i = tb.parent[b];
            while i != ROOT {
                self.path.push(row(tb.node(i as usize, dof)));
                i = tb.parent[i as usize];
            }
        }
        if let Some(w) = end {
            let mut r = [0f32; MAX_DOF];
            r[..dof].copy_from_slice(w);
            self.path.push(r);
        }
        tag
    }
}

#[inline]
fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}
