//! What checks motions for the [`super::Planner`]: the [`MotionCheck`] trait
//! and its implementations — [`SceneCheck`] (the robot's capsules against the
//! static scene, production), [`JointBoxes`] (boxes in joint space, tests and
//! JSON graphs) and [`NoChecks`].
//!
//! # The checks a plan goes through
//! 1. [`MotionCheck::begin`] once per validated request (a place for
//!    request-time obstacles: validate them, build their shapes).
//! 2. [`MotionCheck::config_free`] on the start and the goal.
//! 3. [`MotionCheck::segment_free`] on the connecting segments start → first
//!    neuron and last neuron → goal (no stored bound exists for them).
//!    Shortcut smoothing checks its new segments with
//!    [`MotionCheck::shortcut_free`] (the same check with the edges' clearance).
//! 4. [`MotionCheck::edge_free`] on every path edge, made cheap by the bounds
//!    stored per edge in the `.sonn` file. A failing edge is excluded for this
//!    request and the search runs again (lazy invalidation). For the static
//!    scene, [`SceneCheck`] boxes the tool's swept capsule and each arm
//!    capsule's sweep (about twenty box tests, nanoseconds); only an edge whose
//!    boxes meet an obstacle reads the exact verdicts: the whole arm's stored in
//!    the file, the tool's computed with parry once at attach. Edges failing
//!    either are excluded for every request at attach, so a search never
//!    offers them.
//!
//! # Adding a check
//! Wrap a checker: implement [`MotionCheck`] for a struct holding the inner
//! checker, call the inner one first, then add yours (e.g. request obstacles:
//! whole arm against boxes/spheres, with the per-edge swept boxes
//! [`crate::graph::GraphFile::edge_arm_boxes`] as the broad phase). Report
//! the failing obstacle as `detail_index` = k + 1 (0 is the static scene).
//! Everything must stay allocation-free after construction.
//!
//! # Bounds (why the checks are conservative)
//! A straight joint segment `qa → qb` moves every capsule point at most
//! `D = Σ_j |Δq_j|·R_j` ([`Robot::max_point_displacement`]). So the capsules at
//! the segment's midpoint inflated by `D/2` contain every capsule at every
//! configuration of the segment; [`SceneCheck::segment_free`] tests those and
//! halves the segment where the test fails, down to 0.5 mm of inflation, and
//! calls it colliding below that. Per edge the file stores, per capsule, the
//! axis-aligned box of the capsules at `K + 1` samples inflated by the
//! displacement between samples (it holds the sweep; the scene's obstacles are
//! axis-aligned boxes, so box against box is an exact test of the bound), and
//! the result of [`Scene::segment_free`] (exact-conservative, margin
//! [`ARM_MARGIN_M`]) for the scene whose digest it records.

use nalgebra::Isometry3;
use rayon::prelude::*;
use sonnplan_ipc::{PlanRequest, MAX_DOF};

use super::search::Exclusion;
use crate::graph::file::Aabb;
use crate::graph::GraphFile;
use crate::robot::Robot;
use crate::scene::Scene;
use crate::service::config::JointBox;
use crate::service::planner::Refusal;

/// Margin of the exact whole-arm check stored per edge at export (metres).
pub const ARM_MARGIN_M: f64 = 0.002;
/// Target tool/arm motion between the samples of an edge's swept boxes (metres).
pub const ARM_STEP_M: f64 = 0.005;
/// Most samples per edge for the swept boxes.
pub const ARM_MAX_SAMPLES: usize = 64;
/// Smallest inflation [`SceneCheck::segment_free`] subdivides to (metres).
pub const MIN_INFLATE_M: f64 = 0.0005;
/// Most midpoint tests of one [`SceneCheck::segment_free`] call (then: colliding).
pub const MAX_SEGMENT_TESTS: usize = 512;

/// Why a checker cannot plan on a file.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CheckError {
    /// The scene check needs the robot's joint count.
    #[error("the graph has dof {graph} but the robot has {robot}; serve it with `scene = \"none\"` or a graph of this robot")]
    Dof {
        /// Graph dof.
        graph: usize,
        /// Robot dof.
        robot: usize,
    },
    /// The file has no whole-arm bounds (written before they existed, or without a robot).
    #[error("the graph has no whole-arm sweep bounds (sections arm-info, edge-arm-box); re-export it with this build (`sonnplan export`)")]
    NoArmBounds,
    /// The file's bounds were computed for another robot model.
    #[error("the graph's whole-arm bounds are for {file} capsules, the robot has {robot}; re-export it for this robot")]
    Capsules {
        /// Capsules in the file.
        file: usize,
        /// Capsules of the robot.
        robot: usize,
    },
}

/// Checks motions for the planner (see the module doc for the order of calls).
/// `Send`: planners are built on the hot-swap loader thread.
pub trait MotionCheck: Send {
    /// Called once when a planner is built on `file`: refuse the file, or
    /// exclude for every request the edges that can never be used
    /// ([`Exclusion::exclude_always`]).
    fn attach(&mut self, file: &GraphFile, always: &mut Exclusion) -> Result<(), CheckError>;
    /// Called once per validated request, before any other check.
    fn begin(&mut self, _req: &PlanRequest) -> Result<(), Refusal> {
        Ok(())
    }
    /// Whether configuration `q` is free; `Err(detail_index)` (0 = static scene).
    fn config_free(&mut self, q: &[f64]) -> Result<(), u32>;
    /// Whether the straight joint segment `qa → qb` is free; `Err(detail_index)`.
    fn segment_free(&mut self, qa: &[f64], qb: &[f64]) -> Result<(), u32>;
    /// Whether a straight segment the planner makes up (a smoothing shortcut)
    /// is free with the clearance the stored edges were checked with
    /// ([`ARM_MARGIN_M`]): shortcuts are pulled onto obstacles, and a bare
    /// "free" would let them graze. Checkers without a clearance use
    /// [`MotionCheck::segment_free`].
    fn shortcut_free(&mut self, qa: &[f64], qb: &[f64]) -> Result<(), u32> {
        self.segment_free(qa, qb)
    }
    /// Whether graph edge `e` of `file` (the one given to `attach`) is free.
    fn edge_free(&mut self, file: &GraphFile, e: u32) -> bool;
}

/// Nothing collides (no scene configured).
#[derive(Debug, Default, Clone, Copy)]
pub struct NoChecks;

impl MotionCheck for NoChecks {
    fn attach(&mut self, _: &GraphFile, _: &mut Exclusion) -> Result<(), CheckError> {
        Ok(())
    }
    fn config_free(&mut self, _q: &[f64]) -> Result<(), u32> {
        Ok(())
    }
    fn segment_free(&mut self, _qa: &[f64], _qb: &[f64]) -> Result<(), u32> {
        Ok(())
    }
    fn edge_free(&mut self, _: &GraphFile, _e: u32) -> bool {
        true
    }
}

/// Boxes in joint space; a segment collides if it passes through one (exact slab test).
#[derive(Debug, Clone, Default)]
pub struct JointBoxes {
    boxes: Vec<([f64; MAX_DOF], [f64; MAX_DOF])>,
}

impl JointBoxes {
    /// From config boxes (entries beyond `MAX_DOF` are ignored; missing ones are unbounded).
    pub fn new(boxes: &[JointBox]) -> Self {
        let boxes = boxes
            .iter()
            .map(|b| {
                let mut lo = [f64::NEG_INFINITY; MAX_DOF];
                let mut hi = [f64::INFINITY; MAX_DOF];
                for (d, s) in lo.iter_mut().zip(&b.lo) {
                    *d = *s as f64;
                }
                for (d, s) in hi.iter_mut().zip(&b.hi) {
                    *d = *s as f64;
                }
                (lo, hi)
            })
            .collect();
        Self { boxes }
    }

    fn hit(&self, a: &[f64], b: &[f64]) -> bool {
        'boxes: for (lo, hi) in &self.boxes {
            let (mut t0, mut t1) = (0.0f64, 1.0f64);
            for j in 0..a.len() {
                let d = b[j] - a[j];
                if d.abs() < 1e-12 {
                    if a[j] < lo[j] || a[j] > hi[j] {
                        continue 'boxes;
                    }
                } else {
                    let (mut ta, mut tb) = ((lo[j] - a[j]) / d, (hi[j] - a[j]) / d);
                    if ta > tb {
                        std::mem::swap(&mut ta, &mut tb);
                    }
                    t0 = t0.max(ta);
                    t1 = t1.min(tb);
                    if t0 > t1 {
                        continue 'boxes;
                    }
                }
            }
            return true;
        }
        false
    }
}

impl MotionCheck for JointBoxes {
    fn attach(&mut self, _: &GraphFile, _: &mut Exclusion) -> Result<(), CheckError> {
        Ok(())
    }
    fn config_free(&mut self, q: &[f64]) -> Result<(), u32> {
        if self.hit(q, q) {
            Err(0)
        } else {
            Ok(())
        }
    }
    fn segment_free(&mut self, qa: &[f64], qb: &[f64]) -> Result<(), u32> {
        if self.hit(qa, qb) {
            Err(0)
        } else {
            Ok(())
        }
    }
    fn edge_free(&mut self, file: &GraphFile, e: u32) -> bool {
        let [a, b] = file.edges()[e as usize];
        let (wa, wb) = (file.weight_f32(a as usize), file.weight_f32(b as usize));
        let mut qa = [0f64; MAX_DOF];
        let mut qb = [0f64; MAX_DOF];
        let d = wa.len().min(MAX_DOF);
        for j in 0..d {
            qa[j] = wa[j] as f64;
            qb[j] = wb[j] as f64;
        }
        !self.hit(&qa[..d], &qb[..d])
    }
}

/// The fingerprint of a robot's collision model and a scene, stored with the
/// per-edge whole-arm results (a service with another scene or robot does
/// not trust them).
pub fn arm_digest(robot: &Robot, scene: &Scene) -> [u8; 32] {
    let mut b = Vec::new();
    b.extend(scene.digest());
    let mut segs = Vec::new();
    // The capsules at two configurations and the reach pin the collision model.
    for q in [vec![0.0; robot.dof()], vec![0.5; robot.dof()]] {
        robot.capsule_segments_into(&q, &mut segs);
        for (a, c, r) in &segs {
            for v in a.iter().chain(c).chain([r]) {
                b.extend(v.to_le_bytes());
            }
        }
    }
    for r in robot.joint_reach() {
        b.extend(r.to_le_bytes());
    }
    b.extend(ARM_MARGIN_M.to_le_bytes());
    crate::graph::file::fingerprint(&b)
}

#[inline]
fn capsule_box(a: &[f64; 3], b: &[f64; 3], r: f64) -> [f64; 6] {
    [
        a[0].min(b[0]) - r,
        a[1].min(b[1]) - r,
        a[2].min(b[2]) - r,
        a[0].max(b[0]) + r,
        a[1].max(b[1]) + r,
        a[2].max(b[2]) + r,
    ]
}

/// Per capsule, a box holding the capsule at every configuration of the
/// straight joint segment `qa → qb` (see the module doc), rounded outward to f32.
pub fn swept_boxes(robot: &Robot, qa: &[f64], qb: &[f64]) -> Vec<Aabb> {
    let total = robot.max_point_displacement(qa, qb);
    let k = ((total / ARM_STEP_M).ceil() as usize).clamp(1, ARM_MAX_SAMPLES);
    let nc = robot.n_capsules();
    let mut acc = vec![
        [
            f64::INFINITY,
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY
        ];
        nc
    ];
    let mut segs = Vec::with_capacity(nc);
    let lerp = |s: f64| -> Vec<f64> { qa.iter().zip(qb).map(|(a, b)| a + s * (b - a)).collect() };
    let mut prev = qa.to_vec();
    for i in 1..=k {
        let q = lerp(i as f64 / k as f64);
        // Every configuration between samples i-1 and i is within `d` of sample i-1.
        let d = robot.max_point_displacement(&prev, &q);
        robot.capsule_segments_into(&prev, &mut segs);
        for (c, (a, b, r)) in segs.iter().enumerate() {
            let x = capsule_box(a, b, r + d);
            for j in 0..3 {
                acc[c][j] = acc[c][j].min(x[j]);
                acc[c][j + 3] = acc[c][j + 3].max(x[j + 3]);
            }
        }
        prev = q;
    }
    let m = crate::graph::file::F32_MARGIN_M;
    acc.iter()
        .map(|x| {
            std::array::from_fn(|j| {
                if j < 3 {
                    (x[j] - m) as f32
                } else {
                    (x[j] + m) as f32
                }
            })
        })
        .collect()
}

/// Whether any capsule's box meets an obstacle it is checked against (`mask`
/// from [`Scene::pair_mask`]). Box against box: exact for the bound.
#[inline]
fn boxes_hit(scene: &Scene, boxes: &[Aabb], mask: &[bool]) -> bool {
    let no = scene.obstacles().len();
    for (c, x) in boxes.iter().enumerate() {
        for (o, ob) in scene.obstacles().iter().enumerate() {
            if !mask[c * no + o] {
                continue;
            }
            let (lo, hi) = ob.aabb();
            if (0..3).all(|k| x[k] as f64 <= hi[k] && x[k + 3] as f64 >= lo[k]) {
                return true;
            }
        }
    }
    false
}

/// The whole-arm sections of an edge list: swept boxes (`m × capsules`) and
/// the free flags against `scene`. Parallel over edges (export time).
pub fn arm_sections(
    robot: &Robot,
    scene: &Scene,
    weights: &[f64],
    dof: usize,
    edges: &[[u32; 2]],
) -> (Vec<Aabb>, Vec<u8>) {
    let mask = scene.pair_mask(robot);
    let per: Vec<(Vec<Aabb>, u8)> = edges
        .par_iter()
        .map(|&[a, b]| {
            let qa = &weights[a as usize * dof..(a as usize + 1) * dof];
            let qb = &weights[b as usize * dof..(b as usize + 1) * dof];
            let boxes = swept_boxes(robot, qa, qb);
            let free = !boxes_hit(scene, &boxes, &mask)
                || scene.segment_free(robot, qa, qb, ARM_MARGIN_M).is_ok();
            (boxes, free as u8)
        })
        .collect();
    let mut boxes = Vec::with_capacity(edges.len() * robot.n_capsules());
    let mut flags = Vec::with_capacity(edges.len());
    for (b, f) in per {
        boxes.extend(b);
        flags.push(f);
    }
    (boxes, flags)
}

/// The robot's capsules against the static scene: production checks.
#[derive(Debug, Clone)]
pub struct SceneCheck {
    robot: Robot,
    scene: Scene,
    mask: Vec<bool>,
    digest: [u8; 32],
    /// The file's per-edge flags were computed for this robot and scene.
    trust_flags: bool,
    /// Per edge of the attached file: 1 if tool and whole arm are free of the
    /// static scene ([`SceneCheck::static_edge_free`], once at attach).
    edge_ok: Vec<u8>,
    n_caps: usize,
    frames: Vec<Isometry3<f64>>,
    segs: Vec<([f64; 3], [f64; 3], f64)>,
    stack: Vec<(f64, f64)>,
}

impl SceneCheck {
    /// Checks of `robot` against `scene`.
    pub fn new(robot: Robot, scene: Scene) -> Self {
        let mask = scene.pair_mask(&robot);
        let digest = arm_digest(&robot, &scene);
        let n_caps = robot.n_capsules();
        SceneCheck {
            frames: Vec::with_capacity(robot.n_links()),
            segs: Vec::with_capacity(n_caps),
            stack: Vec::with_capacity(64),
            mask,
            digest,
            trust_flags: false,
            edge_ok: Vec::new(),
            n_caps,
            robot,
            scene,
        }
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Whether the attached file's per-edge flags are trusted (same robot and scene).
    pub fn trusts_file_flags(&self) -> bool {
        self.trust_flags
    }

    fn fk(&mut self, q: &[f64]) {
        self.robot
            .capsule_segments_with(q, &mut self.frames, &mut self.segs);
    }

    /// The segment check with `margin` (m) of clearance: the capsules at the
    /// midpoint inflated by half the segment's displacement plus `margin`,
    /// halving where that meets the scene.
    fn sweep_free(&mut self, qa: &[f64], qb: &[f64], margin: f64) -> Result<(), u32> {
        let dof = qa.len().min(MAX_DOF);
        let mut q = [0f64; MAX_DOF];
        let mut x = [0f64; MAX_DOF];
        let mut y = [0f64; MAX_DOF];
        self.stack.clear();
        self.stack.push((0.0, 1.0));
        let mut tests = 0;
        while let Some((s0, s1)) = self.stack.pop() {
            tests += 1;
            if tests > MAX_SEGMENT_TESTS {
                return Err(0);
            }
            for j in 0..dof {
                x[j] = qa[j] + s0 * (qb[j] - qa[j]);
                y[j] = qa[j] + s1 * (qb[j] - qa[j]);
                q[j] = 0.5 * (x[j] + y[j]);
            }
            let half = 0.5 * self.robot.max_point_displacement(&x[..dof], &y[..dof]);
            self.fk(&q[..dof]);
            if self
                .scene
                .state_hit(&self.segs, &self.mask, half + margin)
                .is_none()
            {
                continue;
            }
            if half <= MIN_INFLATE_M {
                return Err(0);
            }
            let m = 0.5 * (s0 + s1);
            if self.stack.len() + 2 > self.stack.capacity() {
                return Err(0); // deeper than the reserved stack: call it colliding
            }
            self.stack.push((m, s1));
            self.stack.push((s0, m));
        }
        Ok(())
    }

    fn tool_sweep_free(&self, file: &GraphFile, e: u32) -> bool {
        let s = file.edge_sweep(e as usize);
        let f = |p: [f32; 3]| [p[0] as f64, p[1] as f64, p[2] as f64];
        !self.scene.capsule_hits(f(s.a), f(s.b), s.radius as f64)
    }
    /// Whether edge `e` of `file` is free of the static scene: the tool's swept
    /// capsule and each arm capsule's swept box against the obstacles' boxes
    /// (about twenty box tests clear a typical edge); where a box meets an
    /// obstacle, the exact verdicts: the tool's by parry, the whole arm's
    /// stored in the file for this scene (another scene: the boxes decide).
    fn static_edge_free(&self, file: &GraphFile, e: u32) -> bool {
        let boxes = file.edge_arm_boxes().expect("checked at attach");
        let nc = self.n_caps;
        let arm = &boxes[e as usize * nc..(e as usize + 1) * nc];
        let t = file.edge_sweep(e as usize);
        let r = t.radius;
        let tool: Aabb = std::array::from_fn(|j| {
            let (a, b) = (t.a[j % 3], t.b[j % 3]);
            if j < 3 {
                a.min(b) - r
            } else {
                a.max(b) + r
            }
        });
        let tool_clear = !self.scene.aabb_hits(
            std::array::from_fn(|k| tool[k] as f64),
            std::array::from_fn(|k| tool[k + 3] as f64),
        );
        if tool_clear && !boxes_hit(&self.scene, arm, &self.mask) {
            return true;
        }
        if !tool_clear && !self.tool_sweep_free(file, e) {
            return false;
        }
        !boxes_hit(&self.scene, arm, &self.mask)
            || (self.trust_flags
                && file.edge_arm_free().expect("checked at attach")[e as usize] == 1)
    }
}

impl MotionCheck for SceneCheck {
    fn attach(&mut self, file: &GraphFile, always: &mut Exclusion) -> Result<(), CheckError> {
        if file.dof() != self.robot.dof() {
            return Err(CheckError::Dof {
                graph: file.dof(),
                robot: self.robot.dof(),
            });
        }
        let (Some(info), Some(_)) = (file.arm_info(), file.edge_arm_free()) else {
            return Err(CheckError::NoArmBounds);
        };
        if info.n_capsules as usize != self.n_caps {
            return Err(CheckError::Capsules {
                file: info.n_capsules as usize,
                robot: self.n_caps,
            });
        }
        self.trust_flags = info.digest == self.digest;
        // The scene is static: each edge's verdict is computed once, here, and
        // an edge that fails is never offered by a search.
        self.edge_ok = (0..file.n_edges() as u32)
            .map(|e| self.static_edge_free(file, e) as u8)
            .collect();
        for (e, ok) in self.edge_ok.iter().enumerate() {
            if *ok == 0 {
                always.exclude_always(e as u32);
            }
        }
        Ok(())
    }

    fn config_free(&mut self, q: &[f64]) -> Result<(), u32> {
        self.fk(q);
        match self.scene.state_hit(&self.segs, &self.mask, 0.0) {
            Some(_) => Err(0),
            None => Ok(()),
        }
    }

    fn segment_free(&mut self, qa: &[f64], qb: &[f64]) -> Result<(), u32> {
        self.sweep_free(qa, qb, 0.0)
    }

    fn shortcut_free(&mut self, qa: &[f64], qb: &[f64]) -> Result<(), u32> {
        self.sweep_free(qa, qb, ARM_MARGIN_M)
    }

    fn edge_free(&mut self, _file: &GraphFile, e: u32) -> bool {
        self.edge_ok[e as usize] == 1
    }
}
