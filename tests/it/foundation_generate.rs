//! Generated training data: limits, continuity, collisions, determinism.

use sonnplan::data::{generate, interpolate, GenerateConfig};
use sonnplan::robot::Robot;
use sonnplan::scene::Scene;

/// The continuity bound the generator guarantees (rad per step, every joint).
const MAX_STEP: f64 = 0.17;

fn small(seed: u64) -> sonnplan::data::Dataset {
    let cfg = GenerateConfig {
        seed,
        trajectories: Some(12),
        ..Default::default()
    };
    let (d, rep) = generate(&cfg, &Robot::ur3(), &Scene::table_and_barrier()).unwrap();
    assert_eq!(rep.kept, 12);
    assert_eq!(d.n_trajectories(), 12);
    assert!(rep.max_step_seen <= MAX_STEP);
    d
}

#[test]
fn small_set_is_within_limits_continuous_and_collision_free() {
    let (r, s) = (Robot::ur3(), Scene::table_and_barrier());
    let d = small(5);
    assert_eq!(GenerateConfig::default().max_step, MAX_STEP);
    for t in 0..d.n_trajectories() {
        let pts: Vec<&[f64]> = d.trajectory_points(t).collect();
        assert!(pts.len() >= 21, "trajectory {t} has {} samples", pts.len());
        for q in &pts {
            r.check_limits(q).unwrap();
            assert!(!s.check(&r, q).is_colliding(), "trajectory {t} collides");
        }
        for w in pts.windows(2) {
            for (j, (a, b)) in w[0].iter().zip(w[1]).enumerate() {
                let step = (b - a).abs();
                assert!(step <= MAX_STEP, "trajectory {t}, joint {j}: step {step}");
                assert!(step / 0.1 <= r.limits()[j].velocity);
            }
            s.segment_free(&r, w[0], w[1], 0.005).unwrap();
        }
        // Starts and ends with the tool pointing down near the table, on opposite
        // sides of the barrier, and passes above the barrier top in between.
        let p0 = r.tool_pose(pts[0]).translation.vector;
        let p1 = r.tool_pose(pts[pts.len() - 1]).translation.vector;
        assert!(p0.z < 0.15 && p1.z < 0.15);
        assert!(p0.y * p1.y < 0.0, "start and target on the same side");
        let top = pts
            .iter()
            .map(|q| r.tool_pose(q).translation.vector.z)
            .fold(0.0, f64::max);
        assert!(top > 0.2, "the tool never rises above the barrier: {top}");
    }
}

#[test]
fn generation_is_deterministic_for_a_seed() {
    let a = small(5);
    let b = small(5);
    assert_eq!(a.digest(), b.digest());
    let c = small(6);
    assert_ne!(a.digest(), c.digest());
}

#[test]
fn interpolation_of_generated_data_keeps_the_bound() {
    let d = interpolate(&small(7), 2);
    for t in 0..d.n_trajectories() {
        let pts: Vec<&[f64]> = d.trajectory_points(t).collect();
        for w in pts.windows(2) {
            for (a, b) in w[0].iter().zip(w[1]) {
                assert!((b - a).abs() <= MAX_STEP / 4.0 + 1e-12);
            }
        }
    }
}
