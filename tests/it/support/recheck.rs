//! The re-check that verifies served paths: [`Ur3Recheck`] (its own DH
//! kinematics, capsule placement, distances and a fixed 1 mrad joint step;
//! nothing shared with the planner), and the executed timed curve sampled
//! along time as a client runs it.

use std::sync::OnceLock;

use sonnplan::scene::independent::Ur3Recheck;
use sonnplan::scene::recheck::Clearance;
use sonnplan::scene::Scene;
use sonnplan_ipc::trajectory::Trajectory;
use sonnplan_ipc::{Obstacle, PlanResponse};

/// The UR3 of `configs/robot.toml`, built once.
pub fn ur3_recheck() -> &'static Ur3Recheck {
    static R: OnceLock<Ur3Recheck> = OnceLock::new();
    R.get_or_init(Ur3Recheck::ur3)
}

/// The arm's clearance along `path` to `obstacles` and (when given) the scene.
pub fn clearance(obstacles: &[Obstacle], scene: Option<&Scene>, path: &[Vec<f64>]) -> Clearance {
    ur3_recheck().clearance(obstacles, scene, path)
}

/// Whether the straight segment `a → b` touches the scene.
pub fn segment_collides(scene: &Scene, a: &[f64], b: &[f64]) -> bool {
    clearance(&[], Some(scene), &[a.to_vec(), b.to_vec()]).distance <= 0.0
}

/// The timed trajectory of `r` (`FLAG_TIMED` done) sampled every millisecond
/// of its duration, as a client executes it ([`super::trajectory::executed_states`]).
pub fn executed_states(r: &PlanResponse) -> Vec<Vec<f64>> {
    let t = Trajectory::from_response(r).expect("a timed OK response");
    super::trajectory::executed_states(&t, 1000.0)
}
