//! The whole-arm collision checker of the request path, vectorized: the
//! sphere model of the arm ([`crate::robot::spheres`]) at a batch of
//! configurations at once, one per SIMD lane ([`crate::robot::lanes`]),
//! against the static scene's boxes and a request's boxes (rotated) and
//! spheres. Every check the planner makes — a state, a connecting segment, a
//! graph edge against request obstacles, a smoothing shortcut, the timed
//! curve's chords — goes through [`SimdChecker::motion_free`].
//!
//! # The bound
//! A straight joint-space motion `qa → qb` moves every point of capsule `c`
//! at most `D_c·|t − t'|` between fractions `t` and `t'`
//! ([`Robot::capsule_displacements`]). The check splits an interval of the
//! motion into [`BRANCH`] equal parts and tests the state at the centre of
//! each part, one part per lane, with capsule `c`'s spheres inflated by
//! `D_c·w/2` (`w` the part's width): a point of the capsule anywhere in the
//! part lies within `D_c·w/2` of where it is at the centre, where a covering
//! sphere holds it. A part whose inflated spheres miss every obstacle is free;
//! a part where some (capsule, obstacle) pair still touches is split again,
//! testing only the touching pairs; a touching pair whose inflation is within
//! the resolution is a hit. So the check is conservative: nothing between
//! checked states can reach an obstacle, at the price of refusing motions
//! that pass closer than the resolution plus the sphere model's excess
//! ([`SPHERE_EXCESS_M`]) plus [`F32_SLACK_M`].
//!
//! # Order (the rake)
//! The first pass holds states spread evenly along the whole motion, so a
//! collision anywhere is met at once: a checked state whose spheres touch
//! an obstacle without the part's inflation is a hit there and then (it is
//! within the model's excess of touching); each refinement is again one
//! pass over a part's spread-out states. Each pass first compares every capsule's
//! axis-aligned box (grown by the part's motion) with each obstacle's, and
//! tests the covering spheres only against the obstacles it could not clear.
//!
//! # Lanes
//! `pulp` picks the instruction set at run time: 8 lanes with AVX2+FMA, one
//! lane (scalar code) on CPUs without them; [`SimdChecker::force_scalar`]
//! selects the fallback for tests and the benchmark.

use pulp::{Simd, WithSimd};
use sonnplan_ipc::MAX_DOF;

use super::obstacles::RequestObstacles;
use super::sweep::{PairMask, Sweep, SweepHit, MAX_CAPSULES};
use super::Scene;
use crate::robot::lanes::{LaneArm, V};
use crate::robot::spheres::SPHERE_EXCESS_M;
use crate::robot::Robot;

pub use crate::robot::lanes::F32_SLACK_M;

/// Obstacles one check handles: the scene's and a request's together (a
/// pair mask is one `u32` per capsule).
pub const MAX_SHAPES: usize = 32;
/// Parts an interval is split into per pass.
pub const BRANCH: usize = 8;
/// Refinement depth limit: each level divides the part by [`BRANCH`], so 12
/// levels take any real motion far below any resolution; reaching it is a hit.
const MAX_DEPTH: u32 = 12;
/// Covering spheres of one capsule at most.
const MAX_COVER: usize = 32;

/// Why a checker cannot be built for a robot and scene.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SimdCheckerError {
    /// Too many joints for the fixed arrays.
    #[error("the robot has {0} joints; the whole-arm checks handle at most {MAX_DOF}")]
    Dof(usize),
    /// Too many capsules for the fixed arrays.
    #[error(
        "the collision model has {0} capsules; the whole-arm checks handle at most {MAX_CAPSULES}"
    )]
    Capsules(usize),
    /// A capsule needs more covering spheres than one pass holds.
    #[error("capsule {0} needs more than {MAX_COVER} covering spheres; shorten it or split it into two capsules")]
    Cover(usize),
    /// The scene leaves no room for a request's obstacles in one pair mask.
    #[error("the scene has {0} obstacles; with a request's {max} the whole-arm checks handle at most {MAX_SHAPES} (merge boxes)", max = sonnplan_ipc::MAX_OBSTACLES)]
    Obstacles(usize),
}

/// One obstacle as the lanes test it: a box (half extents `h`, rotated by
/// `rot` about `c` unless axis-aligned), rounded by `round` (a sphere is a
/// box of size zero rounded by its radius), and its world bounds.
#[derive(Debug, Clone, Copy)]
struct Shape {
    lo: [f32; 3],
    hi: [f32; 3],
    c: [f32; 3],
    h: [f32; 3],
    /// Obstacle from world, rows; `None` for an axis-aligned box.
    rot: Option<[f32; 9]>,
    round: f32,
}

impl Shape {
    const NONE: Shape = Shape {
        lo: [0.0; 3],
        hi: [0.0; 3],
        c: [0.0; 3],
        h: [0.0; 3],
        rot: None,
        round: 0.0,
    };

    fn new(c: [f64; 3], h: [f64; 3], m: [[f64; 3]; 3], round: f64) -> Shape {
        let ident = (0..3).all(|r| (0..3).all(|k| m[r][k] == if r == k { 1.0 } else { 0.0 }));
        // World half extents |m|·h + round, padded outward for f32.
        let ext: [f64; 3] =
            std::array::from_fn(|r| (0..3).map(|k| m[r][k].abs() * h[k]).sum::<f64>() + round);
        let pad = |x: f64| 1e-5 + 1e-6 * x.abs();
        Shape {
            lo: std::array::from_fn(|k| (c[k] - ext[k] - pad(c[k] + ext[k])) as f32),
            hi: std::array::from_fn(|k| (c[k] + ext[k] + pad(c[k] + ext[k])) as f32),
            c: c.map(|v| v as f32),
            // Rounded outward so the f32 box holds the f64 one.
            h: h.map(|v| (v as f32).max(0.0) + v.abs() as f32 * 1e-6),
            // Local = mᵀ·(p − c): row k of the transpose is column k of m.
            rot: (!ident).then(|| std::array::from_fn(|i| m[i % 3][i / 3] as f32)),
            round: round as f32,
        }
    }

    /// Per lane: whether a sphere at `p` of radius `r` touches the shape.
    #[inline(always)]
    fn touches<S: Simd>(&self, s: S, p: &[V<S>; 3], r: f32) -> S::m32s {
        let d0 = s.sub_f32s(p[0], s.splat_f32s(self.c[0]));
        let d1 = s.sub_f32s(p[1], s.splat_f32s(self.c[1]));
        let d2 = s.sub_f32s(p[2], s.splat_f32s(self.c[2]));
        let (l0, l1, l2) = match &self.rot {
            None => (d0, d1, d2),
            Some(m) => (
                dot3(s, m[0], m[1], m[2], d0, d1, d2),
                dot3(s, m[3], m[4], m[5], d0, d1, d2),
                dot3(s, m[6], m[7], m[8], d0, d1, d2),
            ),
        };
        let zero = s.splat_f32s(0.0);
        let e0 = s.max_f32s(s.sub_f32s(s.abs_f32s(l0), s.splat_f32s(self.h[0])), zero);
        let e1 = s.max_f32s(s.sub_f32s(s.abs_f32s(l1), s.splat_f32s(self.h[1])), zero);
        let e2 = s.max_f32s(s.sub_f32s(s.abs_f32s(l2), s.splat_f32s(self.h[2])), zero);
        let dd = s.mul_add_f32s(e0, e0, s.mul_add_f32s(e1, e1, s.mul_f32s(e2, e2)));
        let rr = r + self.round;
        s.less_than_or_equal_f32s(dd, s.splat_f32s(rr * rr))
    }
}

/// `a·x + b·y + c·z` per lane (no closure: everything under the SIMD
/// dispatch must inline into it).
#[inline(always)]
fn dot3<S: Simd>(s: S, a: f32, b: f32, c: f32, x: V<S>, y: V<S>, z: V<S>) -> V<S> {
    s.mul_add_f32s(
        s.splat_f32s(a),
        x,
        s.mul_add_f32s(s.splat_f32s(b), y, s.mul_f32s(s.splat_f32s(c), z)),
    )
}

/// Per lane, the axis-aligned box of the segment `pa`–`pb` grown by `g`: (lo, hi).
#[inline(always)]
fn grown_box<S: Simd>(s: S, pa: [V<S>; 3], pb: [V<S>; 3], g: f32) -> [[V<S>; 3]; 2] {
    let g = s.splat_f32s(g);
    let mut b = [[s.splat_f32s(0.0); 3]; 2];
    for k in 0..3 {
        b[0][k] = s.sub_f32s(s.min_f32s(pa[k], pb[k]), g);
        b[1][k] = s.add_f32s(s.max_f32s(pa[k], pb[k]), g);
    }
    b
}

/// Per lane, whether the box `b` ([`grown_box`]) meets the shape's box.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // one axis index over both boxes' bounds
fn boxes_meet<S: Simd>(s: S, b: &[[V<S>; 3]; 2], sh: &Shape) -> S::m32s {
    let mut m = s.less_than_or_equal_f32s(b[0][0], s.splat_f32s(sh.hi[0]));
    for k in 0..3 {
        if k > 0 {
            m = s.and_m32s(
                m,
                s.less_than_or_equal_f32s(b[0][k], s.splat_f32s(sh.hi[k])),
            );
        }
        m = s.and_m32s(
            m,
            s.greater_than_or_equal_f32s(b[1][k], s.splat_f32s(sh.lo[k])),
        );
    }
    m
}

/// A part of the motion still to test: `[t0, t0 + w]` and its touching pairs.
#[derive(Debug, Clone, Copy)]
struct Part {
    t0: f64,
    w: f64,
    depth: u32,
    pairs: PairMask,
}

/// The vectorized whole-arm checker (see the module doc). Built once per
/// robot and scene; a request's obstacles are set with
/// [`SimdChecker::set_request`]. Allocates nothing after construction.
#[derive(Debug, Clone)]
pub struct SimdChecker {
    robot: Robot,
    arm: LaneArm,
    arch: pulp::Arch,
    scalar: bool,
    shapes: [Shape; MAX_SHAPES],
    n_scene: usize,
    n_shapes: usize,
    /// Per capsule: the obstacles it is checked against (scene exemptions out).
    allowed: PairMask,
    /// The parts still to test (capacity for the deepest refinement).
    parts: Vec<Part>,
}

impl SimdChecker {
    /// The checker of `robot` (its sphere model with [`SPHERE_EXCESS_M`])
    /// against `scene`.
    pub fn new(robot: &Robot, scene: &Scene) -> Result<SimdChecker, SimdCheckerError> {
        if robot.dof() > MAX_DOF {
            return Err(SimdCheckerError::Dof(robot.dof()));
        }
        let nc = robot.n_capsules();
        if nc > MAX_CAPSULES {
            return Err(SimdCheckerError::Capsules(nc));
        }
        let ns = scene.obstacles().len();
        if ns + sonnplan_ipc::MAX_OBSTACLES > MAX_SHAPES {
            return Err(SimdCheckerError::Obstacles(ns));
        }
        let model = robot.sphere_model(SPHERE_EXCESS_M);
        if let Some(c) = model
            .capsules
            .iter()
            .position(|c| c.cover.len() > MAX_COVER)
        {
            return Err(SimdCheckerError::Cover(c));
        }
        let arm = LaneArm::new(robot, &model);
        let mut shapes = [Shape::NONE; MAX_SHAPES];
        let ident = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        for (k, o) in scene.obstacles().iter().enumerate() {
            shapes[k] = Shape::new(o.center, o.half_extents, ident, 0.0);
        }
        let mask = scene.pair_mask(robot);
        let mut allowed = [0u32; MAX_CAPSULES];
        for (c, a) in allowed.iter_mut().enumerate().take(nc) {
            *a = (0..ns)
                .filter(|&o| mask[c * ns + o])
                .fold(0, |m, o| m | 1 << o);
        }
        Ok(SimdChecker {
            robot: robot.clone(),
            arm,
            arch: pulp::Arch::new(),
            scalar: false,
            shapes,
            n_scene: ns,
            n_shapes: ns,
            allowed,
            parts: Vec::with_capacity(BRANCH * (MAX_DEPTH as usize + 2)),
        })
    }

    /// With the scalar fallback (`true`) or the best instruction set of this CPU.
    pub fn force_scalar(mut self, scalar: bool) -> Self {
        self.scalar = scalar;
        self
    }

    /// The lanes a pass uses on this CPU (1 in the scalar fallback).
    pub fn lanes(&self) -> usize {
        struct Lanes;
        impl WithSimd for Lanes {
            type Output = usize;
            fn with_simd<S: Simd>(self, _: S) -> usize {
                S::F32_LANES
            }
        }
        if self.scalar {
            1
        } else {
            self.arch.dispatch(Lanes)
        }
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// Obstacles of the static scene (set indices `0..n`; a request's follow).
    pub fn n_scene(&self) -> usize {
        self.n_scene
    }

    /// Checks against the scene and `req`'s obstacles (set index
    /// `n_scene() + k` for request obstacle `k`) from now on.
    pub fn set_request(&mut self, req: &RequestObstacles) {
        let ns = self.n_scene;
        for k in 0..req.len() {
            let (c, h, m, round) = req.get(k).primitive();
            self.shapes[ns + k] = Shape::new(c, h, m, round);
        }
        self.n_shapes = ns + req.len();
        let bits = ((1u64 << self.n_shapes) - 1) as u32 & !((1u32 << ns) - 1);
        let nc = self.robot.n_capsules();
        for a in &mut self.allowed[..nc] {
            *a = (*a & ((1u32 << ns) - 1)) | bits;
        }
    }

    /// Whether the arm at `q` is free (no inflation beyond the model's);
    /// `Err` names the first touching capsule and obstacle.
    pub fn state_free(&mut self, q: &[f64]) -> Result<(), SweepHit> {
        let how = Sweep {
            margin: 1.0,
            clearance: 0.0,
            pairs: None,
        };
        self.motion_free(q, q, how)
    }

    /// Whether the straight joint-space motion `qa → qb` is free for the whole
    /// arm (see the module doc for the bound): `how.margin` is the resolution,
    /// `how.clearance` is kept to every obstacle, `how.pairs` (over the set's
    /// obstacles) restricts the pairs tested. A robot or motion of the wrong
    /// size is reported as a hit at 0.
    pub fn motion_free(&mut self, qa: &[f64], qb: &[f64], how: Sweep<'_>) -> Result<(), SweepHit> {
        let dof = self.robot.dof();
        let refused = SweepHit {
            fraction: 0.0,
            capsule: 0,
            obstacle: 0,
        };
        if qa.len() != dof || qb.len() != dof {
            return Err(refused);
        }
        let nc = self.robot.n_capsules();
        let mut root = Part {
            t0: 0.0,
            w: 1.0,
            depth: 0,
            pairs: [0; MAX_CAPSULES],
        };
        for c in 0..nc {
            root.pairs[c] = match how.pairs {
                Some(p) => p[c] & self.allowed[c],
                None => self.allowed[c],
            };
        }
        if root.pairs[..nc].iter().all(|m| *m == 0) {
            return Ok(());
        }
        let mut disp = [0.0; MAX_CAPSULES];
        self.robot.capsule_displacements(qa, qb, &mut disp);
        let resolution = if how.margin.is_finite() && how.margin > 0.0 {
            how.margin
        } else {
            1e-3
        };
        let mut a = [0f32; MAX_DOF];
        let mut d = [0f32; MAX_DOF];
        for j in 0..dof {
            a[j] = qa[j] as f32;
            d[j] = (qb[j] - qa[j]) as f32;
        }
        self.parts.clear();
        self.parts.push(root);
        let pass = Pass {
            arm: &self.arm,
            shapes: &self.shapes,
            qa: &a[..dof],
            dq: &d[..dof],
            disp: &disp[..nc],
            resolution,
            extra: F32_SLACK_M + how.clearance.max(0.0),
            parts: &mut self.parts,
        };
        if self.scalar {
            pass.with_simd(pulp::Scalar::new())
        } else {
            self.arch.dispatch(pass)
        }
    }
}

/// One motion check: what every pass reads.
struct Pass<'a> {
    arm: &'a LaneArm,
    shapes: &'a [Shape; MAX_SHAPES],
    qa: &'a [f32],
    dq: &'a [f32],
    disp: &'a [f64],
    resolution: f64,
    /// Added to every radius: f32 slack and the kept clearance.
    extra: f64,
    parts: &'a mut Vec<Part>,
}

/// The lanes set in a mask, as bits.
#[inline(always)]
fn lane_bits<S: Simd>(s: S, m: S::m32s) -> u32 {
    // Only AVX's 8-lane masks are 32 bytes (the scalar fallback's is a
    // `bool`, AVX-512's a bit mask): one movemask instead of a loop.
    #[cfg(target_arch = "x86_64")]
    if size_of::<S::m32s>() == size_of::<std::arch::x86_64::__m256>() {
        let v: std::arch::x86_64::__m256 = bytemuck::cast(m);
        // SAFETY: a 32-byte mask exists only under pulp's AVX2 dispatch,
        // so the CPU has AVX.
        return unsafe { std::arch::x86_64::_mm256_movemask_ps(v) } as u32;
    }
    // A mask is lane-sized on x86; the scalar fallback's is a `bool`.
    let u: <S as Simd>::u32s = if size_of::<S::m32s>() == size_of::<S::u32s>() {
        bytemuck::cast(m)
    } else {
        bytemuck::cast(s.select_f32s(m, s.splat_f32s(1.0), s.splat_f32s(0.0)))
    };
    let lanes = bytemuck::cast_slice::<_, u32>(std::slice::from_ref(&u));
    let mut b = 0;
    for (i, x) in lanes.iter().enumerate() {
        b |= ((*x != 0) as u32) << i;
    }
    b
}

impl WithSimd for Pass<'_> {
    type Output = Result<(), SweepHit>;

    #[inline(always)]
    fn with_simd<S: Simd>(self, s: S) -> Self::Output {
        let lanes = S::F32_LANES.min(32);
        let nc = self.disp.len();
        let dof = self.qa.len();
        let mut t = [0f32; 32];
        let mut frames = self.arm.new_frames(s);
        let still = self.extra as f32;
        // Per pass and capsule only the entries of its pairs (and of the
        // first `nc` capsules) are read, so only those are reset: zeroing the
        // whole arrays per capsule cost more stores than the pass's tests.
        let mut child = [[0u32; MAX_CAPSULES]; BRANCH];
        let mut near = [0u32; MAX_SHAPES];
        let mut hit = [0u32; MAX_SHAPES];
        while let Some(part) = self.parts.pop() {
            let ws = part.w / BRANCH as f64;
            for c in &mut child {
                c[..nc].fill(0);
            }
            for b0 in (0..BRANCH).step_by(lanes) {
                for (i, x) in t[..lanes].iter_mut().enumerate() {
                    let k = (b0 + i).min(BRANCH - 1);
                    *x = (part.t0 + (k as f64 + 0.5) * ws) as f32;
                }
                let tl = s.partial_load_f32s(&t[..lanes]);
                let mut q = [s.splat_f32s(0.0); MAX_DOF];
                for (x, (d, a)) in q.iter_mut().zip(self.dq.iter().zip(self.qa)) {
                    *x = s.mul_add_f32s(tl, s.splat_f32s(*d), s.splat_f32s(*a));
                }
                self.arm.frames(s, &q[..dof], &mut frames);
                // Lanes that are real parts of this interval.
                let real = if b0 + lanes <= BRANCH {
                    u32::MAX >> (32 - lanes)
                } else {
                    (1u32 << (BRANCH - b0)) - 1
                };
                for (c, &pairs) in part.pairs[..nc].iter().enumerate() {
                    let mut bits = pairs;
                    if bits == 0 {
                        continue;
                    }
                    let motion = self.disp[c] * ws * 0.5;
                    let grow = (motion + self.extra) as f32;
                    // The capsule's box, grown by its radius and the part's motion.
                    let [ea, eb] = &self.arm.ends[c];
                    let (pa, pb) = (
                        self.arm.center(s, &frames, ea),
                        self.arm.center(s, &frames, eb),
                    );
                    let bx = grown_box(s, pa, pb, ea.r + grow);
                    let mut any = 0u32;
                    while bits != 0 {
                        let o = bits.trailing_zeros() as usize;
                        bits &= bits - 1;
                        near[o] = lane_bits(s, boxes_meet(s, &bx, &self.shapes[o])) & real;
                        hit[o] = 0;
                        any |= near[o];
                    }
                    if any == 0 {
                        continue;
                    }
                    // Each covering sphere placed once, tested against the near obstacles.
                    let (lo, hi) = self.arm.cover_range[c];
                    for sph in &self.arm.cover[lo..hi] {
                        let p = self.arm.center(s, &frames, sph);
                        let mut bits = pairs;
                        while bits != 0 {
                            let o = bits.trailing_zeros() as usize;
                            bits &= bits - 1;
                            if near[o] == 0 {
                                continue;
                            }
                            let h =
                                lane_bits(s, self.shapes[o].touches(s, &p, sph.r + grow)) & near[o];
                            if h == 0 {
                                continue;
                            }
                            hit[o] |= h;
                            // The checked state itself touches, without the
                            // part's motion (both tests a refinement would
                            // end with): a hit now, no refinement needed.
                            let mut at =
                                lane_bits(s, self.shapes[o].touches(s, &p, sph.r + still)) & h;
                            if at != 0 {
                                let b0 = grown_box(s, pa, pb, ea.r + still);
                                at &= lane_bits(s, boxes_meet(s, &b0, &self.shapes[o]));
                            }
                            if at != 0 {
                                return Err(SweepHit {
                                    fraction: t[at.trailing_zeros() as usize] as f64,
                                    capsule: c,
                                    obstacle: o,
                                });
                            }
                        }
                    }
                    let mut bits = pairs;
                    while bits != 0 {
                        let o = bits.trailing_zeros() as usize;
                        bits &= bits - 1;
                        let mut h = hit[o] & near[o];
                        if h == 0 {
                            continue;
                        }
                        if motion <= self.resolution || part.depth >= MAX_DEPTH {
                            let i = h.trailing_zeros() as usize;
                            return Err(SweepHit {
                                fraction: t[i] as f64,
                                capsule: c,
                                obstacle: o,
                            });
                        }
                        while h != 0 {
                            let i = h.trailing_zeros() as usize;
                            h &= h - 1;
                            child[b0 + i][c] |= 1 << o;
                        }
                    }
                }
            }
            // Pushed last part first, so the first part is refined first.
            for k in (0..BRANCH).rev() {
                if child[k][..nc].iter().any(|m| *m != 0) {
                    self.parts.push(Part {
                        t0: part.t0 + k as f64 * ws,
                        w: ws,
                        depth: part.depth + 1,
                        pairs: child[k],
                    });
                }
            }
        }
        Ok(())
    }
}
