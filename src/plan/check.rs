//! What checks motions for the [`super::Planner`]: the [`MotionCheck`] trait
//! and its implementations — [`SceneCheck`] (the robot's capsules against the
//! static scene, production), [`JointBoxes`] (boxes in joint space, tests and
//! JSON graphs) and [`NoChecks`].
//!
//! # The checks a plan goes through
//! 1. [`MotionCheck::begin`] once per validated request: [`SceneCheck`]
//!    validates the request's obstacles and builds their shapes.
//! 2. [`MotionCheck::segment_free`] on the connecting segments start → first
//!    neuron and last neuron → goal (no stored bound exists for them). A free
//!    segment must imply free ends: [`MotionCheck::config_free`] runs on the
//!    start and the goal only when a connection fails, to tell "start (goal)
//!    in collision" from "its segment collides".
//!    Shortcut smoothing checks its new segments with
//!    [`MotionCheck::shortcut_free`] (the same check with the edges' clearance).
//! 3. [`MotionCheck::edge_free`] on every path edge, made cheap by the bounds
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
//! checker, call the inner one first, then add yours. Report a failing
//! request obstacle as `detail_index` = k + 1 (0 is the static scene), as
//! [`SceneCheck`] does for the request's boxes and spheres. Everything must
//! stay allocation-free after construction.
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

use parry3d::math::Vector;
use parry3d::partitioning::{Bvh, BvhBuildStrategy};
use parry3d::shape::Capsule;
use rayon::prelude::*;
use sonnplan_ipc::{Detail, PlanRequest, Status, FLAG_OBSTACLES, MAX_DOF};

use super::request::Refusal;
use super::search::Exclusion;
use crate::graph::file::Aabb;
use crate::graph::GraphFile;
use crate::robot::Robot;
use crate::scene::obstacles::RequestObstacles;
use crate::scene::{sweep, ObstacleSet, Scene};

/// Margin of the exact whole-arm check stored per edge at export (metres).
pub const ARM_MARGIN_M: f64 = 0.002;
/// Target tool/arm motion between the samples of an edge's swept boxes (metres).
pub const ARM_STEP_M: f64 = 0.005;
/// Most samples per edge for the swept boxes.
pub const ARM_MAX_SAMPLES: usize = 64;
/// Smallest inflation [`SceneCheck::segment_free`] subdivides to (metres).
pub const MIN_INFLATE_M: f64 = 0.0005;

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
    /// The robot's collision model is too large for the allocation-free checks.
    #[error("{0}")]
    Robot(crate::scene::sweep::SweepRobotError),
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
    /// Called once per validated request, before any other check. The
    /// default validates request obstacles (each fault its detail) and then
    /// refuses valid ones (`OBSTACLES_UNSUPPORTED`): a checker without a robot
    /// model cannot check the arm against them.
    fn begin(&mut self, req: &PlanRequest) -> Result<(), Refusal> {
        if req.flags & FLAG_OBSTACLES == 0 {
            return Ok(());
        }
        let obs = request_obstacles(req)?;
        if !obs.is_empty() {
            return Err((Status::InvalidRequest, Detail::ObstaclesUnsupported, 0));
        }
        Ok(())
    }
    /// Whether configuration `q` is free; `Err(detail_index)` (0 = static scene).
    fn config_free(&mut self, q: &[f64]) -> Result<(), u32>;
    /// Whether the straight joint segment `qa → qb` is free; `Err(detail_index)`.
    /// `Ok` must imply that `qa` and `qb` pass [`MotionCheck::config_free`]
    /// (the planner checks the ends on their own only when this fails).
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
    /// Excludes for this request every edge the request's obstacles may block,
    /// by a broad phase alone (a superset of the blocked edges, no exact
    /// check); returns how many it newly excluded. The planner calls it once a
    /// path failed [`MotionCheck::edge_free`]: one more search then avoids
    /// every suspect edge instead of learning the blocked ones a path at a
    /// time. Checkers without request obstacles exclude nothing.
    fn exclude_suspects(&mut self, _file: &GraphFile, _ex: &mut Exclusion) -> usize {
        0
    }
}

/// The request's obstacles validated into shapes (with `FLAG_OBSTACLES`), or
/// the `INVALID_REQUEST` refusal with the fault's detail and obstacle index.
pub fn request_obstacles(req: &PlanRequest) -> Result<RequestObstacles, Refusal> {
    RequestObstacles::from_wire(&req.obstacles, req.n_obstacles).map_err(|e| {
        let (d, i) = e.detail();
        (Status::InvalidRequest, d, i)
    })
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

/// An axis-aligned box in joint space (stand-in collision model).
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
pub struct JointBox {
    /// Lower corner (rad).
    pub lo: Vec<f32>,
    /// Upper corner (rad).
    pub hi: Vec<f32>,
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
    let m = super::export::F32_MARGIN_M;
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

/// The static scene and a request's obstacles as one [`ObstacleSet`]: the
/// scene's obstacles first (`0..ns`, exemptions from the pair mask), then
/// request obstacle `k` at `ns + k`. One check runs over both.
struct WithRequest<'a> {
    scene: &'a Scene,
    mask: &'a [bool],
    req: &'a RequestObstacles,
}

impl WithRequest<'_> {
    /// The wire `detail_index` of set obstacle `i`: 0 = static scene, `k + 1` = request obstacle `k`.
    fn detail_index(&self, i: usize) -> u32 {
        let ns = self.scene.n_obstacles();
        if i < ns {
            0
        } else {
            (i - ns + 1) as u32
        }
    }
}

impl ObstacleSet for WithRequest<'_> {
    fn n_obstacles(&self) -> usize {
        self.scene.n_obstacles() + self.req.len()
    }
    fn obstacle_aabb(&self, i: usize) -> ([f64; 3], [f64; 3]) {
        let ns = self.scene.n_obstacles();
        if i < ns {
            self.scene.obstacle_aabb(i)
        } else {
            self.req.obstacle_aabb(i - ns)
        }
    }
    fn capsule_touches(&self, i: usize, capsule: &Capsule) -> bool {
        let ns = self.scene.n_obstacles();
        if i < ns {
            self.scene.capsule_touches(i, capsule)
        } else {
            self.req.capsule_touches(i - ns, capsule)
        }
    }
    fn exempt(&self, _robot: &Robot, capsule: usize, i: usize) -> bool {
        let ns = self.scene.n_obstacles();
        i < ns && !self.mask[capsule * ns + i]
    }
}

/// The robot's capsules against the static scene and the request's
/// obstacles: production checks.
///
/// # Request obstacles
/// [`MotionCheck::begin`] validates the request's boxes and spheres into
/// parry shapes held in fixed arrays ([`RequestObstacles`]; a fault is
/// `INVALID_REQUEST` with its detail and the obstacle's index). Then
/// `config_free` and `segment_free` run one check over the scene and the
/// obstacles together ([`sweep::state_collides`], [`sweep::segment_free`]:
/// every capsule and the tool, adaptive inflated-capsule bisection down to
/// [`MIN_INFLATE_M`]), reporting obstacle `k` as `detail_index` `k + 1`.
/// `edge_free` first decides the static scene from the file (as without
/// obstacles), then compares the edge's stored per-capsule swept boxes with
/// each obstacle's bounding box and runs the exact segment check only for the
/// (capsule, obstacle) pairs whose boxes meet.
///
/// The bound: a swept box holds its capsule at every configuration of the
/// edge and an obstacle's bounding box holds its shape, so disjoint boxes
/// mean no contact; the bisection reports free only when every sub-segment's
/// inflated midpoint capsules contain the capsules of the whole sub-segment
/// and miss the obstacle. So no configuration between checked states can
/// touch an obstacle; the price is that motions passing closer than
/// [`MIN_INFLATE_M`] (plus f32 rounding) to a request obstacle are refused.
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
    /// The current request's obstacles (validated by `begin`).
    req: RequestObstacles,
    /// The attached file's per-edge, per-capsule swept boxes (leaf
    /// `e · n_caps + c`): finds the edges near a request obstacle.
    near: Bvh,
}

impl SceneCheck {
    /// Checks of `robot` against `scene`.
    pub fn new(robot: Robot, scene: Scene) -> Self {
        let mask = scene.pair_mask(&robot);
        let digest = arm_digest(&robot, &scene);
        let n_caps = robot.n_capsules();
        SceneCheck {
            mask,
            digest,
            trust_flags: false,
            edge_ok: Vec::new(),
            n_caps,
            req: RequestObstacles::EMPTY,
            near: Bvh::default(),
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

    fn set(&self) -> WithRequest<'_> {
        WithRequest {
            scene: &self.scene,
            mask: &self.mask,
            req: &self.req,
        }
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

    /// Edge `e` against the request's obstacles: the stored swept boxes as the
    /// broad phase, the exact segment check for the pairs whose boxes meet.
    fn edge_request_free(&self, file: &GraphFile, e: u32) -> bool {
        if self.req.is_empty() {
            return true;
        }
        let nc = self.n_caps;
        let boxes = file.edge_arm_boxes().expect("checked at attach");
        let boxes = &boxes[e as usize * nc..(e as usize + 1) * nc];
        let ns = self.scene.n_obstacles();
        // A scene too large for one pair mask: no broad phase, every pair is
        // checked exactly (conservative).
        let fits = ns + self.req.len() <= 32;
        let mut pairs: sweep::PairMask = [0; sweep::MAX_CAPSULES];
        let mut any = !fits;
        for k in 0..if fits { self.req.len() } else { 0 } {
            let (lo, hi) = self.req.obstacle_aabb(k);
            for (c, x) in boxes.iter().enumerate().take(sweep::MAX_CAPSULES) {
                if (0..3).all(|j| x[j] as f64 <= hi[j] && x[j + 3] as f64 >= lo[j]) {
                    pairs[c] |= 1 << (ns + k);
                    any = true;
                }
            }
        }
        if !any {
            return true;
        }
        let pairs = fits.then_some(&pairs);
        let [a, b] = file.edges()[e as usize];
        let dof = file.dof().min(MAX_DOF);
        let mut qa = [0f64; MAX_DOF];
        let mut qb = [0f64; MAX_DOF];
        for (j, (x, y)) in file
            .weight_f32(a as usize)
            .iter()
            .zip(file.weight_f32(b as usize))
            .enumerate()
            .take(dof)
        {
            qa[j] = *x as f64;
            qb[j] = *y as f64;
        }
        sweep::segment_free_pairs(
            &self.robot,
            &self.set(),
            &qa[..dof],
            &qb[..dof],
            MIN_INFLATE_M,
            pairs,
        )
        .is_ok()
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
        if let Err(e) = sweep::check_robot(&self.robot) {
            return Err(CheckError::Robot(e));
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
        let boxes = file.edge_arm_boxes().expect("checked above");
        let leaf = |b: &Aabb| {
            parry3d::bounding_volume::Aabb::new(
                Vector::new(b[0], b[1], b[2]),
                Vector::new(b[3], b[4], b[5]),
            )
        };
        self.near = Bvh::from_iter(
            BvhBuildStrategy::Binned,
            boxes.iter().enumerate().map(|(k, b)| (k, leaf(b))),
        );
        Ok(())
    }

    fn begin(&mut self, req: &PlanRequest) -> Result<(), Refusal> {
        if req.flags & FLAG_OBSTACLES == 0 {
            // `validate` has checked that the obstacle fields are zero.
            self.req = RequestObstacles::EMPTY;
            return Ok(());
        }
        self.req = request_obstacles(req)?;
        Ok(())
    }

    fn config_free(&mut self, q: &[f64]) -> Result<(), u32> {
        let set = self.set();
        match sweep::state_collides(&self.robot, &set, q) {
            Some((_, o)) => Err(set.detail_index(o)),
            None => Ok(()),
        }
    }

    fn segment_free(&mut self, qa: &[f64], qb: &[f64]) -> Result<(), u32> {
        let set = self.set();
        sweep::segment_free(&self.robot, &set, qa, qb, MIN_INFLATE_M)
            .map_err(|h| set.detail_index(h.obstacle))
    }

    fn shortcut_free(&mut self, qa: &[f64], qb: &[f64]) -> Result<(), u32> {
        let set = self.set();
        sweep::segment_clear(&self.robot, &set, qa, qb, MIN_INFLATE_M, ARM_MARGIN_M)
            .map_err(|h| set.detail_index(h.obstacle))
    }

    fn edge_free(&mut self, file: &GraphFile, e: u32) -> bool {
        self.edge_ok[e as usize] == 1 && self.edge_request_free(file, e)
    }

    fn exclude_suspects(&mut self, _file: &GraphFile, ex: &mut Exclusion) -> usize {
        let nc = self.n_caps.max(1);
        let mut n = 0;
        for k in 0..self.req.len() {
            let (lo, hi) = self.req.obstacle_aabb(k);
            // Rounded outward to the boxes' f32 (and then some).
            let f = |x: [f64; 3], d: f64| {
                Vector::new(x[0] as f32, x[1] as f32, x[2] as f32) + Vector::splat(d as f32)
            };
            let q = parry3d::bounding_volume::Aabb::new(f(lo, -1e-5), f(hi, 1e-5));
            for leaf in self.near.intersect_aabb(&q) {
                n += ex.insert(leaf / nc as u32) as usize;
            }
        }
        n
    }
}
