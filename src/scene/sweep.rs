//! The capsule reference check of a straight joint-space segment against an
//! [`ObstacleSet`], conservative and allocation-free: every link capsule and
//! the tool capsule ([`Robot::capsules`]), at every configuration of
//! `qa → qb`, with parry's exact capsule queries. The request path checks
//! motions with the vectorized [`super::simd::SimdChecker`]; this scalar
//! check is its test oracle and the baseline of `sonnplan bench --checks`.
//!
//! # The bound
//! Along the segment every joint turns monotonically, so a point of capsule `c`
//! travels at most `s · D_c` between fractions `t` and `t + s`, with
//! `D_c = Σ_j |Δq_j| · R_jc` ([`Robot::capsule_displacements`]). Hence every
//! capsule of the sub-segment `[t0, t1]` lies inside the capsule of its midpoint
//! state inflated by `D_c · (t1 − t0) / 2` — the inflated-capsule argument of
//! [`Scene::segment_free`](super::Scene::segment_free), applied with a width
//! that adapts: the check tests the midpoint of `[0, 1]` with that inflation;
//! a (capsule, obstacle) pair that does not touch is free for the whole interval
//! and is dropped; otherwise the interval is halved and only the touching pairs
//! are tested again in each half. A touching pair whose inflation is already at
//! most `margin` is reported as a hit, so the price, as in the scene check, is
//! that configurations closer than `margin` to an obstacle count as colliding.
//! Each test first compares the inflated capsule's bounding box with the
//! obstacle's (the broad phase: a per-capsule swept AABB) and calls parry only
//! when they overlap.

use sonnplan_ipc::MAX_DOF;

use parry3d::shape::Capsule;

use super::obstacles::RequestObstacles;
use super::{segment_touches, state_hit, ObstacleSet, Scene};
use crate::robot::{CapsuleSegment, Robot};

/// The static scene and a request's obstacles as one [`ObstacleSet`]: the
/// scene's obstacles first (`0..ns`, exemptions from the scene's
/// [`Scene::pair_mask`]), then request obstacle `k` at `ns + k`.
#[derive(Debug, Clone, Copy)]
pub struct SceneWithRequest<'a> {
    /// The static scene.
    pub scene: &'a Scene,
    /// `scene.pair_mask(robot)`.
    pub mask: &'a [bool],
    /// The request's obstacles.
    pub req: &'a RequestObstacles,
}

impl ObstacleSet for SceneWithRequest<'_> {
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

/// Capsules the allocation-free checks handle (the UR3 model has 9); a robot
/// with more is refused by [`check_robot`] and treated as colliding.
pub const MAX_CAPSULES: usize = 32;
/// Obstacles handled per pass (larger sets run in several passes).
const CHUNK: usize = 32;
/// Bisection depth limit: halving `D_c / 2` 48 times takes any real segment far
/// below any margin; reaching it is reported as a hit (conservative).
const MAX_DEPTH: usize = 48;
/// Added to every inflation for the f32 rounding of the capsule end points.
const F32_SLACK_M: f64 = 1e-6;

/// Where a segment was found (conservatively) in collision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepHit {
    /// Fraction along the segment of the state that touched (0 = `qa`).
    pub fraction: f64,
    /// Capsule index (order of [`Robot::capsules`]; the tool is last).
    pub capsule: usize,
    /// Obstacle index in the set.
    pub obstacle: usize,
}

/// Why a robot cannot use the allocation-free checks.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SweepRobotError {
    /// Too many joints for the fixed arrays.
    #[error("the robot has {0} joints; the whole-arm checks handle at most {MAX_DOF}")]
    Dof(usize),
    /// Too many capsules for the fixed arrays.
    #[error(
        "the collision model has {0} capsules; the whole-arm checks handle at most {MAX_CAPSULES}"
    )]
    Capsules(usize),
}

/// Checks that `robot` fits the fixed arrays of this module.
pub fn check_robot(robot: &Robot) -> Result<(), SweepRobotError> {
    if robot.dof() > MAX_DOF {
        return Err(SweepRobotError::Dof(robot.dof()));
    }
    if robot.n_capsules() > MAX_CAPSULES {
        return Err(SweepRobotError::Capsules(robot.n_capsules()));
    }
    Ok(())
}

const ZERO_SEG: CapsuleSegment = ([0.0; 3], [0.0; 3], 0.0);

/// The first capsule/obstacle contact of the arm at `q` (no inflation), if any.
/// Allocates nothing. A robot refused by [`check_robot`] reports `(0, 0)`.
pub fn state_collides<O: ObstacleSet + ?Sized>(
    robot: &Robot,
    obs: &O,
    q: &[f64],
) -> Option<(usize, usize)> {
    if check_robot(robot).is_err() {
        return Some((0, 0));
    }
    let mut segs = [ZERO_SEG; MAX_CAPSULES];
    let segs = &mut segs[..robot.n_capsules()];
    robot.capsule_segments_fill(q, segs);
    state_hit(obs, segs, |_| 0.0, |c, o| !obs.exempt(robot, c, o))
}

/// Per capsule, a bit mask over obstacles `0..32` of an [`ObstacleSet`]: the
/// (capsule, obstacle) pairs a check still has to test.
pub type PairMask = [u32; MAX_CAPSULES];

#[derive(Clone, Copy)]
struct Node {
    t0: f64,
    t1: f64,
    depth: usize,
    /// Per capsule: bit `o` set = the pair (capsule, chunk obstacle `o`) still touches.
    pairs: PairMask,
}

/// Checks `qa → qb` for the whole arm against `obs` (see the module docs for the
/// bound), exempt pairs skipped. `margin` must be positive (else 1 mm is used).
/// Allocates nothing. A robot refused by [`check_robot`] is reported as a hit at 0.
pub fn segment_free<O: ObstacleSet + ?Sized>(
    robot: &Robot,
    obs: &O,
    qa: &[f64],
    qb: &[f64],
    margin: f64,
) -> Result<(), SweepHit> {
    let how = Sweep {
        margin,
        clearance: 0.0,
        pairs: None,
    };
    sweep(robot, obs, qa, qb, how)
}

/// How [`sweep`] tests a segment, beyond [`segment_free`]'s resolution.
#[derive(Debug, Clone, Copy)]
pub struct Sweep<'a> {
    /// The resolution: a pair touching at this inflation or less is a hit (m;
    /// must be positive, else 1 mm is used).
    pub margin: f64,
    /// Clearance kept to every obstacle (m): each tested capsule is inflated by it
    /// besides the motion bound (planner-made segments such as smoothing shortcuts
    /// keep the clearance the stored edges were checked with).
    pub clearance: f64,
    /// For a set of at most 32 obstacles, the (capsule, obstacle) pairs to test
    /// (`None`: every pair that is not exempt): a broad phase that already cleared
    /// some pairs (e.g. by swept boxes stored per graph edge) passes the rest.
    pub pairs: Option<&'a PairMask>,
}

/// [`segment_free`] as `how` says.
pub fn sweep<O: ObstacleSet + ?Sized>(
    robot: &Robot,
    obs: &O,
    qa: &[f64],
    qb: &[f64],
    how: Sweep<'_>,
) -> Result<(), SweepHit> {
    let Sweep {
        margin,
        clearance,
        pairs,
    } = how;
    let clearance = clearance.max(0.0);
    let refused = SweepHit {
        fraction: 0.0,
        capsule: 0,
        obstacle: 0,
    };
    if check_robot(robot).is_err() || qa.len() != robot.dof() || qb.len() != robot.dof() {
        return Err(refused);
    }
    let margin = if margin.is_finite() && margin > 0.0 {
        margin
    } else {
        1e-3
    };
    let nc = robot.n_capsules();
    let mut disp = [0.0; MAX_CAPSULES];
    robot.capsule_displacements(qa, qb, &mut disp);
    let no = obs.n_obstacles();
    for base in (0..no).step_by(CHUNK) {
        let chunk = (no - base).min(CHUNK);
        let all = if chunk == CHUNK {
            u32::MAX
        } else {
            (1u32 << chunk) - 1
        };
        let mut root = Node {
            t0: 0.0,
            t1: 1.0,
            depth: 0,
            pairs: [0; MAX_CAPSULES],
        };
        for c in 0..nc {
            root.pairs[c] = match pairs {
                Some(p) if base == 0 => p[c] & all,
                Some(_) => 0,
                None => (0..chunk)
                    .filter(|&o| !obs.exempt(robot, c, base + o))
                    .fold(0, |m, o| m | 1 << o),
            };
        }
        if root.pairs[..nc].iter().all(|m| *m == 0) {
            continue;
        }
        let chunk = Chunk {
            robot,
            obs,
            qa,
            qb,
            margin,
            clearance,
            disp: &disp[..nc],
            base,
        };
        chunk.run(root)?;
    }
    Ok(())
}

/// One chunk's sweep: what every node test of the bisection reads.
struct Chunk<'a, O: ?Sized> {
    robot: &'a Robot,
    obs: &'a O,
    qa: &'a [f64],
    qb: &'a [f64],
    /// The resolution ([`Sweep::margin`], made positive).
    margin: f64,
    /// The kept clearance ([`Sweep::clearance`], at least 0).
    clearance: f64,
    /// Per capsule, its largest point displacement over the whole segment.
    disp: &'a [f64],
    /// Index of the chunk's first obstacle in the set.
    base: usize,
}

impl<O: ObstacleSet + ?Sized> Chunk<'_, O> {
    /// Bisects from `root`; most segments clear at the root, so the stack is
    /// set up only when the root's interval must be halved.
    fn run(&self, root: Node) -> Result<(), SweepHit> {
        // The capsules of the state under test, set up once for every node.
        let mut segs = [ZERO_SEG; MAX_CAPSULES];
        let Some(pairs) = self.touching(&root, &mut segs)? else {
            return Ok(());
        };
        let mut stack = [root; MAX_DEPTH + 2];
        let mut top = push_halves(&mut stack, 0, &root, pairs);
        while top > 0 {
            top -= 1;
            let node = stack[top];
            if let Some(pairs) = self.touching(&node, &mut segs)? {
                top = push_halves(&mut stack, top, &node, pairs);
            }
        }
        Ok(())
    }

    /// Tests the midpoint state of `node`'s interval, each capsule inflated by
    /// how far it can move within the interval: the pairs that still touch
    /// (`None`: the interval is free), or a hit where a touching pair's
    /// inflation is already within the resolution.
    fn touching(
        &self,
        node: &Node,
        segs: &mut [CapsuleSegment; MAX_CAPSULES],
    ) -> Result<Option<PairMask>, SweepHit> {
        let (nc, dof) = (self.disp.len(), self.qa.len());
        let tm = 0.5 * (node.t0 + node.t1);
        let half = 0.5 * (node.t1 - node.t0);
        let mut q = [0.0; MAX_DOF];
        for ((x, a), b) in q.iter_mut().zip(self.qa).zip(self.qb) {
            *x = a + tm * (b - a);
        }
        self.robot.capsule_segments_fill(&q[..dof], &mut segs[..nc]);
        // Every touching pair of this state, not only the first.
        let mut touching = [0u32; MAX_CAPSULES];
        let mut any = false;
        for c in 0..nc {
            let mut bits = node.pairs[c];
            while bits != 0 {
                let o = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                let inflate = self.disp[c] * half + F32_SLACK_M + self.clearance;
                if segment_touches(self.obs, &segs[c], inflate, self.base + o) {
                    if self.disp[c] * half <= self.margin || node.depth >= MAX_DEPTH {
                        return Err(SweepHit {
                            fraction: tm,
                            capsule: c,
                            obstacle: self.base + o,
                        });
                    }
                    touching[c] |= 1 << o;
                    any = true;
                }
            }
        }
        Ok(any.then_some(touching))
    }
}

/// Pushes the two halves of `node` (testing `pairs`) at `top`, the right half
/// below the left so the left is examined first; returns the new top.
fn push_halves(stack: &mut [Node], top: usize, node: &Node, pairs: PairMask) -> usize {
    let tm = 0.5 * (node.t0 + node.t1);
    for (k, (t0, t1)) in [(tm, node.t1), (node.t0, tm)].into_iter().enumerate() {
        stack[top + k] = Node {
            t0,
            t1,
            depth: node.depth + 1,
            pairs,
        };
    }
    top + 2
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::obstacles::RequestObstacles;
    use crate::scene::Scene;
    use sonnplan_ipc::{Obstacle, MAX_OBSTACLES};

    fn one(o: Obstacle) -> RequestObstacles {
        let mut w = [Obstacle::default(); MAX_OBSTACLES];
        w[0] = o;
        RequestObstacles::from_wire(&w, 1).unwrap()
    }

    #[test]
    fn agrees_with_the_scene_check_on_the_barrier() {
        // The static scene through the same check (exemptions honoured: the base
        // stands on the table): a low sweep across the barrier fails both the
        // uniform-step scene check and this one; the same sweep lifted passes both.
        let r = Robot::ur3();
        let s = Scene::table_and_barrier();
        for (z, free) in [(1.9, false), (0.6, true)] {
            let qa = [-1.0, -1.2, z, -1.5, -1.57, 0.0];
            let qb = [0.3, -1.2, z, -1.5, -1.57, 0.0];
            let tool = r
                .capsules(&[0.0, -1.2, z, -1.5, -1.57, 0.0])
                .last()
                .unwrap()
                .b;
            let uniform = s.segment_free(&r, &qa, &qb, 0.005).is_ok();
            let adaptive = segment_free(&r, &s, &qa, &qb, 0.005).is_ok();
            assert_eq!(
                (uniform, adaptive),
                (free, free),
                "elbow {z}: tool at {tool:?}"
            );
            assert!(state_collides(&r, &s, &qa).is_none());
        }
    }

    #[test]
    fn never_passes_a_segment_the_dense_recheck_finds_touching() {
        use crate::scene::obstacle_spec::random_boxes;
        use crate::scene::recheck::path_clearance;
        use rand::{Rng, SeedableRng};
        let r = Robot::ur3();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let (mut passed, mut refused) = (0, 0);
        for k in 0..40 {
            let boxes = random_boxes(3, k, [0.0, -0.4, 0.0], [0.45, 0.4, 0.45]);
            let mut w = [Obstacle::default(); MAX_OBSTACLES];
            w[..3].copy_from_slice(&boxes);
            let obs = RequestObstacles::from_wire(&w, 3).unwrap();
            let qa: Vec<f64> = [0.0, -1.3, 1.3, -1.6, -1.57, 0.0]
                .iter()
                .map(|v| v + rng.random_range(-0.8..0.8))
                .collect();
            let qb: Vec<f64> = qa.iter().map(|v| v + rng.random_range(-0.4..0.4)).collect();
            let dense = path_clearance(&r, &boxes, None, &[qa.clone(), qb.clone()], 1e-3);
            match segment_free(&r, &obs, &qa, &qb, 0.003) {
                Ok(()) => {
                    assert!(dense.distance > 0.0, "passed but touches: {dense:?}");
                    passed += 1;
                }
                Err(h) => {
                    // A hit is a state near an obstacle: within the margin, up to the
                    // tolerance of parry's (conservative) capsule–box intersection test.
                    let q: Vec<f64> = qa
                        .iter()
                        .zip(&qb)
                        .map(|(a, b)| a + h.fraction * (b - a))
                        .collect();
                    let at = path_clearance(
                        &r,
                        &boxes[h.obstacle..=h.obstacle],
                        None,
                        &[q.clone(), q],
                        1.0,
                    );
                    assert!(at.distance <= 0.003 + 2e-3, "{h:?} {at:?}");
                    refused += 1;
                }
            }
        }
        assert!(
            passed > 5 && refused > 5,
            "passed {passed}, refused {refused}"
        );
    }

    #[test]
    fn a_box_on_the_tool_path_is_found_and_one_beside_it_is_not() {
        let r = Robot::ur3();
        let qa = [-0.5, -1.2, 1.2, -1.5, -1.57, 0.0];
        let qb = [0.5, -1.2, 1.2, -1.5, -1.57, 0.0];
        let qm = [0.0, -1.2, 1.2, -1.5, -1.57, 0.0];
        let tool = r.capsules(&qm).last().unwrap().b;
        let c = tool.map(|v| v as f32);
        let on = one(Obstacle::new_box(c, [0.02; 3], [0.0; 4]));
        let hit = segment_free(&r, &on, &qa, &qb, 0.002).unwrap_err();
        assert!((hit.fraction - 0.5).abs() < 0.2, "{hit:?}");
        assert!(state_collides(&r, &on, &qm).is_some());
        assert!(state_collides(&r, &on, &qa).is_none());
        // High above the arm: free, and the endpoints too.
        let above = one(Obstacle::new_sphere([c[0], c[1], c[2] + 0.5], 0.05));
        assert!(segment_free(&r, &above, &qa, &qb, 0.002).is_ok());
        // Degenerate segment: exactly the state check.
        assert!(segment_free(&r, &on, &qm, &qm, 0.002).is_err());
        assert!(segment_free(&r, &on, &qa, &qa, 0.002).is_ok());
    }
}
