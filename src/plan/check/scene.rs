//! [`SceneCheck`]: the robot against the static scene (decided per edge
//! once, at attach, from the file's stored bounds) and against each
//! request's obstacles (the stored swept boxes as the broad phase, the
//! vectorized whole-arm check of [`crate::scene::simd`] for the pairs they
//! cannot clear); every motion check of a request goes through that one
//! checker.

use sonnplan_ipc::{PlanRequest, FLAG_OBSTACLES, MAX_DOF};

use super::arm::{arm_digest, boxes_hit, ARM_MARGIN_M};
use super::{request_obstacles, CheckError, MotionCheck};
use crate::graph::file::Aabb;
use crate::graph::GraphFile;
use crate::plan::request::Refusal;
use crate::plan::search::Exclusion;
use crate::robot::Robot;
use crate::scene::obstacles::RequestObstacles;
use crate::scene::simd::{SimdChecker, SimdCheckerError};
use crate::scene::{sweep, ObstacleSet, Scene};

/// Smallest inflation [`SceneCheck::segment_free`] subdivides to (metres).
pub const MIN_INFLATE_M: f64 = 0.0005;

/// The robot's capsules against the static scene and the request's
/// obstacles: production checks.
///
/// # Request obstacles
/// [`MotionCheck::begin`] validates the request's boxes and spheres into
/// parry shapes held in fixed arrays ([`RequestObstacles`]; a fault is
/// `INVALID_REQUEST` with its detail and the obstacle's index). Then
/// `config_free`, `segment_free` and `shortcut_free` run one check over the
/// scene and the obstacles together ([`SimdChecker`]: the arm's sphere model
/// in SIMD lanes, adaptive refinement down to [`MIN_INFLATE_M`]), reporting
/// obstacle `k` as `detail_index` `k + 1`.
/// `edge_free` first decides the static scene from the file (as without
/// obstacles), then compares the edge's stored per-capsule swept boxes with
/// each obstacle's bounding box and runs the exact segment check only for the
/// (capsule, obstacle) pairs whose boxes meet.
///
/// The bound: a swept box holds its capsule at every configuration of the
/// edge and an obstacle's bounding box holds its shape, so disjoint boxes
/// mean no contact; the vectorized check reports free only when every part's
/// inflated spheres contain the capsules of the whole part and miss the
/// obstacle. So no configuration between checked states can touch an
/// obstacle; the price is that motions passing closer than [`MIN_INFLATE_M`]
/// plus the sphere model's excess to an obstacle are refused.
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
    /// The one motion checker (an error for a robot or scene too large for it).
    simd: Result<SimdChecker, SimdCheckerError>,
}

impl SceneCheck {
    /// Checks of `robot` against `scene`.
    pub fn new(robot: Robot, scene: Scene) -> Self {
        let mask = scene.pair_mask(&robot);
        let digest = arm_digest(&robot, &scene);
        let n_caps = robot.n_capsules();
        let simd = SimdChecker::new(&robot, &scene);
        SceneCheck {
            simd,
            mask,
            digest,
            trust_flags: false,
            edge_ok: Vec::new(),
            n_caps,
            req: RequestObstacles::EMPTY,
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

    /// The wire `detail_index` of the checker's obstacle `i`: 0 = static
    /// scene, `k + 1` = request obstacle `k`.
    fn detail_index(&self, i: usize) -> u32 {
        let ns = self.scene.n_obstacles();
        if i < ns {
            0
        } else {
            (i - ns + 1) as u32
        }
    }

    /// `qa → qb` through the one checker; a checker that could not be built
    /// (refused at attach) reports every motion as colliding.
    fn motion(&mut self, qa: &[f64], qb: &[f64], how: sweep::Sweep<'_>) -> Result<(), u32> {
        let hit = match &mut self.simd {
            Ok(c) => c.motion_free(qa, qb, how),
            Err(_) => return Err(0),
        };
        hit.map_err(|h| self.detail_index(h.obstacle))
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

    /// The (capsule, request obstacle) pairs of edge `e` whose boxes meet:
    /// the stored swept box of the capsule along the edge against the
    /// obstacle's bounding box. `None`: no pair meets (the edge is free of
    /// every request obstacle).
    fn request_pairs(&self, file: &GraphFile, e: u32) -> Option<sweep::PairMask> {
        if self.req.is_empty() {
            return None;
        }
        let nc = self.n_caps;
        let boxes = file.edge_arm_boxes().expect("checked at attach");
        let boxes = &boxes[e as usize * nc..(e as usize + 1) * nc];
        let ns = self.scene.n_obstacles();
        let mut pairs: sweep::PairMask = [0; sweep::MAX_CAPSULES];
        let mut any = false;
        for k in 0..self.req.len() {
            let (lo, hi) = self.req.obstacle_aabb(k);
            for (c, x) in boxes.iter().enumerate().take(sweep::MAX_CAPSULES) {
                if (0..3).all(|j| x[j] as f64 <= hi[j] && x[j + 3] as f64 >= lo[j]) {
                    pairs[c] |= 1 << (ns + k);
                    any = true;
                }
            }
        }
        any.then_some(pairs)
    }

    /// Edge `e` against the request's obstacles: the stored swept boxes as the
    /// broad phase, the exact segment check for the pairs whose boxes meet.
    fn edge_request_free(&mut self, file: &GraphFile, e: u32) -> bool {
        let Some(pairs) = self.request_pairs(file, e) else {
            return true;
        };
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
        let how = sweep::Sweep {
            margin: MIN_INFLATE_M,
            clearance: 0.0,
            pairs: Some(&pairs),
        };
        self.motion(&qa[..dof], &qb[..dof], how).is_ok()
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
        if let Err(e) = &self.simd {
            return Err(CheckError::Robot(e.clone()));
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

    fn begin(&mut self, req: &PlanRequest) -> Result<(), Refusal> {
        if req.flags & FLAG_OBSTACLES == 0 {
            // `validate` has checked that the obstacle fields are zero.
            if !self.req.is_empty() {
                self.req = RequestObstacles::EMPTY;
                if let Ok(c) = &mut self.simd {
                    c.set_request(&self.req);
                }
            }
            return Ok(());
        }
        self.req = request_obstacles(req)?;
        if let Ok(c) = &mut self.simd {
            c.set_request(&self.req);
        }
        Ok(())
    }

    fn config_free(&mut self, q: &[f64]) -> Result<(), u32> {
        let how = sweep::Sweep {
            margin: MIN_INFLATE_M,
            clearance: 0.0,
            pairs: None,
        };
        self.motion(q, q, how)
    }

    fn segment_free(&mut self, qa: &[f64], qb: &[f64]) -> Result<(), u32> {
        let how = sweep::Sweep {
            margin: MIN_INFLATE_M,
            clearance: 0.0,
            pairs: None,
        };
        self.motion(qa, qb, how)
    }

    fn shortcut_free(&mut self, qa: &[f64], qb: &[f64]) -> Result<(), u32> {
        self.shortcut_free_within(qa, qb, 0.0)
    }

    fn shortcut_free_within(&mut self, qa: &[f64], qb: &[f64], extra_m: f64) -> Result<(), u32> {
        let how = sweep::Sweep {
            margin: MIN_INFLATE_M,
            clearance: ARM_MARGIN_M + extra_m.max(0.0),
            pairs: None,
        };
        self.motion(qa, qb, how)
    }

    fn edge_free(&mut self, file: &GraphFile, e: u32) -> bool {
        self.edge_ok[e as usize] == 1 && self.edge_request_free(file, e)
    }

    fn obstacle_aabb(&self, k: usize) -> Option<([f64; 3], [f64; 3])> {
        (k < self.req.len()).then(|| self.req.obstacle_aabb(k))
    }

    fn neuron_free(&mut self, file: &GraphFile, i: u32) -> bool {
        if self.req.is_empty() {
            return true;
        }
        let ns = self.scene.n_obstacles();
        let bits = ((1 << self.req.len()) - 1) << ns;
        let pairs: sweep::PairMask = [bits; sweep::MAX_CAPSULES];
        let dof = file.dof().min(MAX_DOF);
        let mut q = [0f64; MAX_DOF];
        for (d, s) in q.iter_mut().zip(file.weight_f32(i as usize)) {
            *d = *s as f64;
        }
        let how = sweep::Sweep {
            margin: MIN_INFLATE_M,
            clearance: 0.0,
            pairs: Some(&pairs),
        };
        self.motion(&q[..dof], &q[..dof], how).is_ok()
    }

    fn edge_may_be_blocked(&mut self, file: &GraphFile, e: u32) -> bool {
        self.edge_ok[e as usize] == 0 || self.request_pairs(file, e).is_some()
    }
}
