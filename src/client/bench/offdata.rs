//! Off-data pairs (`sonnplan bench --off-data SIGMA`): starts and goals
//! drawn with a Gaussian jitter of `SIGMA` rad per joint around samples of
//! the training data, kept only inside the URDF limits and free for the
//! whole arm against the static scene; and (`--rrt-reference`) the answers
//! against an offline RRT-Connect with a large budget on the same requests.

use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use serde::Serialize;
use sonnplan_ipc::{PlanResponse, Status};

use super::Pair;
use crate::data::Dataset;
use crate::plan::bridge::{Bridge, NO_NEURON};
use crate::plan::check::SceneCheck;
use crate::plan::MotionCheck;
use crate::robot::Robot;
use crate::scene::Scene;
use crate::service::Planner;

/// Nodes per tree of the offline reference RRT-Connect.
pub const REFERENCE_NODES: usize = 20_000;
/// Time the reference may take per pair.
pub const REFERENCE_TIME: Duration = Duration::from_secs(3);

/// `count` pairs around the samples of `data` (σ = `sigma` rad per joint),
/// each end inside `robot`'s limits and free of `scene` (whole arm; `None`:
/// no scene); seeded.
pub fn off_data_pairs(
    data: &Dataset,
    robot: &Robot,
    scene: Option<&Scene>,
    count: usize,
    sigma: f64,
    seed: u64,
) -> Vec<Pair> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let dof = data.dof().min(sonnplan_ipc::MAX_DOF);
    let limits = robot.limits();
    let end = |rng: &mut rand_chacha::ChaCha8Rng| loop {
        let s = data.sample(rng.random_range(0..data.n_samples()));
        let mut q = [0f32; sonnplan_ipc::MAX_DOF];
        for j in 0..dof {
            q[j] = (s[j] + sigma * gauss(rng)) as f32;
        }
        let qd: Vec<f64> = q[..dof].iter().map(|&v| v as f64).collect();
        let inside = qd
            .iter()
            .zip(limits)
            .all(|(v, l)| *v >= l.lower && *v <= l.upper);
        let free =
            scene.is_none_or(|s| crate::scene::sweep::state_collides(robot, s, &qd).is_none());
        if inside && free {
            return q;
        }
    };
    (0..count)
        .map(|_| {
            let mut p = Pair::empty(dof);
            p.start = end(&mut rng);
            p.goal = end(&mut rng);
            p
        })
        .collect()
}

/// A standard normal draw (Box–Muller).
pub fn gauss(rng: &mut impl Rng) -> f64 {
    let u: f64 = 1.0 - rng.random::<f64>();
    let v: f64 = rng.random();
    (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
}

/// The planner's answers against the offline reference.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Reference {
    /// Pairs checked.
    pub pairs: u64,
    /// Answered `OK` by the benchmarked planner (solvable: the path was checked).
    pub answered_ok: u64,
    /// Of the others, solved by the reference RRT-Connect.
    pub solved_by_reference: u64,
    /// Answered `OK` with a bridged end.
    pub bridged: u64,
}

impl Reference {
    /// Share of the solvable pairs (answered or solved by the reference) answered `OK`.
    pub fn share(&self) -> f64 {
        self.answered_ok as f64 / (self.answered_ok + self.solved_by_reference).max(1) as f64
    }
}

/// Plans each pair once with `planner`; every pair it does not answer `OK`
/// is given to an RRT-Connect between start and goal ([`Bridge`], the
/// planner's own bridge code with [`REFERENCE_NODES`] per tree and
/// [`REFERENCE_TIME`]) over `check` — the same robot and scene, so the
/// reference is an independent planner but not an independent collision check.
pub fn reference_check(
    planner: &mut dyn Planner,
    check: &mut SceneCheck,
    limits: &[[f32; 2]],
    pairs: &[Pair],
    deadline_us: u32,
    flags: u32,
) -> Reference {
    let mut x = Reference::default();
    let mut out = Box::<PlanResponse>::default();
    let mut rrt = Bridge::new(limits, REFERENCE_NODES);
    for (i, pair) in pairs.iter().enumerate() {
        *out = PlanResponse::default();
        let req = pair.request(i as u64 + 1, deadline_us, flags);
        planner.plan(&req, Instant::now(), &mut out);
        x.pairs += 1;
        if out.status() == Status::Ok {
            x.answered_ok += 1;
            let b = sonnplan_ipc::DONE_BRIDGED_START | sonnplan_ipc::DONE_BRIDGED_GOAL;
            x.bridged += (out.done_flags & b != 0) as u64;
            continue;
        }
        if check.begin(&req).is_err() {
            continue;
        }
        let dof = pair.dof;
        let s: Vec<f64> = pair.start[..dof].iter().map(|&v| v as f64).collect();
        let g: Vec<f64> = pair.goal[..dof].iter().map(|&v| v as f64).collect();
        if check.config_free(&s).is_err() || check.config_free(&g).is_err() {
            continue;
        }
        rrt.clear();
        rrt.add_root(false, &s, NO_NEURON);
        rrt.add_root(true, &g, NO_NEURON);
        let until = Instant::now() + REFERENCE_TIME;
        x.solved_by_reference += rrt.run(check, None, i as u64, until).is_ok() as u64;
    }
    x
}
