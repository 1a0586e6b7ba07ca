//! What checks motions for the [`super::Planner`]: the [`MotionCheck`] trait
//! and its implementations — [`SceneCheck`] (`scene.rs`: the robot's capsules
//! against the static scene and the request's obstacles, production),
//! [`JointBoxes`] (`joint.rs`: boxes in joint space, tests and JSON graphs)
//! and [`NoChecks`] — and the whole-arm bounds the export stores per edge for
//! them (`arm.rs`: swept boxes, free flags, their digest).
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
//! 3. [`MotionCheck::edge_may_be_blocked`] (a broad phase) on every edge a
//!    search considers, and [`MotionCheck::edge_free`] on those that may be
//!    blocked and lie on the search's best path candidates (the planner's
//!    lazy search, `planner/lazy.rs`), made cheap by the bounds stored per
//!    edge in the `.sonn` file. Each verdict is kept for the request. For the static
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
//! `D = Σ_j |Δq_j|·R_j` ([`crate::robot::Robot::max_point_displacement`]). So the capsules at
//! the segment's midpoint inflated by `D/2` contain every capsule at every
//! configuration of the segment; [`SceneCheck::segment_free`] tests those and
//! halves the segment where the test fails, down to 0.5 mm of inflation, and
//! calls it colliding below that. Per edge the file stores, per capsule, the
//! axis-aligned box of the capsules at `K + 1` samples inflated by the
//! displacement between samples (it holds the sweep; the scene's obstacles are
//! axis-aligned boxes, so box against box is an exact test of the bound), and
//! the result of [`crate::scene::Scene::segment_free`] (exact-conservative, margin
//! [`ARM_MARGIN_M`]) for the scene whose digest it records.

use sonnplan_ipc::{Detail, PlanRequest, Status, FLAG_OBSTACLES};

use super::request::Refusal;
use super::search::Exclusion;
use crate::graph::GraphFile;
use crate::scene::obstacles::RequestObstacles;

mod arm;
mod joint;
mod scene;

pub use arm::{arm_digest, arm_sections, ARM_MARGIN_M, F32_MARGIN_M};
pub use joint::{JointBox, JointBoxes};
pub use scene::{SceneCheck, MIN_INFLATE_M};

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
    Robot(crate::scene::simd::SimdCheckerError),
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
    /// [`MotionCheck::shortcut_free`] with `extra_m` more clearance (m): a
    /// motion within `extra_m` of this segment at every instant (a timed
    /// curve around it) is then free with the edges' clearance. Default:
    /// `Err(0)` for any `extra_m > 0` (a checker without a workspace
    /// clearance cannot say; callers fall back to finer checks).
    fn shortcut_free_within(&mut self, qa: &[f64], qb: &[f64], extra_m: f64) -> Result<(), u32> {
        if extra_m > 0.0 {
            return Err(0);
        }
        self.shortcut_free(qa, qb)
    }
    /// Whether graph edge `e` of `file` (the one given to `attach`) is free.
    fn edge_free(&mut self, file: &GraphFile, e: u32) -> bool;
    /// Whether edge `e` may fail [`MotionCheck::edge_free`] in this request:
    /// a broad phase with no exact check. False must imply that `edge_free`
    /// holds (the planner then takes the edge without deciding it; only the
    /// edges that may be blocked are decided, lazily, on the search's best
    /// paths). Default: every edge may be blocked.
    fn edge_may_be_blocked(&mut self, _file: &GraphFile, _e: u32) -> bool {
        true
    }
    /// Whether neuron `i`'s configuration is free of this request's
    /// obstacles. False must imply that every edge of `i` fails
    /// [`MotionCheck::edge_free`] (a free edge has free ends), so the planner
    /// may refuse all of them after this one check. Default: true (no
    /// verdict; the edges are decided one by one).
    fn neuron_free(&mut self, _file: &GraphFile, _i: u32) -> bool {
        true
    }
    /// The bounding box (`[lo, hi]`, metres, base frame) of this request's
    /// workspace obstacle `k`, if there is one: every edge that
    /// [`MotionCheck::edge_may_be_blocked`] reports must have a stored swept
    /// box meeting one of them (the planner then finds the edges near the
    /// obstacles in the file's workspace map). Default: none, which tells
    /// the planner not to use the map (e.g. joint-space checkers).
    fn obstacle_aabb(&self, _k: usize) -> Option<([f64; 3], [f64; 3])> {
        None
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
    fn shortcut_free_within(&mut self, _: &[f64], _: &[f64], _: f64) -> Result<(), u32> {
        Ok(())
    }
    fn edge_free(&mut self, _: &GraphFile, _e: u32) -> bool {
        true
    }
}
