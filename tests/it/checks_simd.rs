//! The vectorized whole-arm checker against the capsule model it stands for:
//! the spheres never miss a capsule contact, the checker never passes a state
//! or motion the capsules (parry, densely sampled) find touching, and where it
//! refuses, the capsules are within the stated margin — on the AVX2 lanes and
//! on the scalar fallback, with rotated boxes and spheres.

use rand::{Rng, SeedableRng};
use sonnplan::plan::check::MIN_INFLATE_M;
use sonnplan::robot::spheres::SPHERE_EXCESS_M;
use sonnplan::robot::Robot;
use sonnplan::scene::obstacle_spec::random_boxes;
use sonnplan::scene::obstacles::RequestObstacles;
use sonnplan::scene::recheck::path_clearance;
use sonnplan::scene::simd::{SimdChecker, F32_SLACK_M};
use sonnplan::scene::sweep::Sweep;
use sonnplan::scene::Scene;
use sonnplan_ipc::{Obstacle, MAX_OBSTACLES};

/// How much closer than the capsules the checker may refuse (m): the sphere
/// model's excess, the resolution, the f32 slack, and parry's f32 distance.
const MARGIN_M: f64 = SPHERE_EXCESS_M + MIN_INFLATE_M + F32_SLACK_M + 2e-4;

const HOW: Sweep<'static> = Sweep {
    margin: MIN_INFLATE_M,
    clearance: 0.0,
    pairs: None,
};

/// Random boxes (turned about z) and spheres around the barrier.
fn obstacles(k: u64, rng: &mut impl Rng) -> Vec<Obstacle> {
    let mut v = random_boxes(3, k, [0.0, -0.4, 0.0], [0.45, 0.4, 0.45]);
    // One box turned about a slanted axis, one sphere.
    let c: [f32; 3] =
        std::array::from_fn(|i| rng.random_range([0.1, -0.3, 0.05][i]..[0.4, 0.3, 0.4][i]));
    let (s, w) = (0.3f32.sin(), 0.3f32.cos());
    v.push(Obstacle::new_box(
        c,
        [0.05, 0.02, 0.03],
        [s * 0.6, s * 0.8, 0.0, w],
    ));
    let c: [f32; 3] =
        std::array::from_fn(|i| rng.random_range([0.1, -0.3, 0.05][i]..[0.4, 0.3, 0.4][i]));
    v.push(Obstacle::new_sphere(c, rng.random_range(0.02..0.06)));
    v
}

fn request(list: &[Obstacle]) -> RequestObstacles {
    let mut w = [Obstacle::default(); MAX_OBSTACLES];
    w[..list.len()].copy_from_slice(list);
    RequestObstacles::from_wire(&w, list.len() as u32).unwrap()
}

fn near_front(rng: &mut impl Rng) -> Vec<f64> {
    [0.0, -1.3, 1.3, -1.6, -1.57, 0.0]
        .iter()
        .map(|c| c + rng.random_range(-0.9..0.9))
        .collect()
}

#[test]
fn states_the_spheres_pass_are_free_and_refusals_are_within_the_margin() {
    let r = Robot::ur3();
    let s = Scene::table_and_barrier();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
    for scalar in [false, true] {
        let mut ch = SimdChecker::new(&r, &s).unwrap().force_scalar(scalar);
        let (mut free, mut refused, mut close) = (0, 0, 0);
        for k in 0..150 {
            let obs = obstacles(k, &mut rng);
            ch.set_request(&request(&obs));
            for _ in 0..10 {
                let q = near_front(&mut rng);
                let dense = path_clearance(&r, &obs, Some(&s), &[q.clone(), q.clone()], 1.0);
                match ch.state_free(&q) {
                    Ok(()) => {
                        assert!(
                            dense.distance > 0.0,
                            "spheres free, capsules touch: {dense:?} at {q:?}"
                        );
                        free += 1;
                        close += (dense.distance < 0.02) as usize;
                    }
                    Err(h) => {
                        assert!(
                            dense.distance <= MARGIN_M,
                            "refused at {:.4} m: {h:?} {dense:?}",
                            dense.distance
                        );
                        refused += 1;
                    }
                }
            }
        }
        // Both outcomes are exercised, and free states come close to obstacles.
        assert!(
            free > 100 && refused > 100 && close > 10,
            "free {free}, refused {refused}, close {close}"
        );
    }
}

#[test]
fn motions_the_checker_passes_are_free_when_densely_resampled() {
    let r = Robot::ur3();
    let s = Scene::table_and_barrier();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
    for scalar in [false, true] {
        let mut ch = SimdChecker::new(&r, &s).unwrap().force_scalar(scalar);
        let (mut passed, mut refused, mut grazing) = (0, 0, 0);
        for k in 0..80 {
            let obs = obstacles(100 + k, &mut rng);
            ch.set_request(&request(&obs));
            for _ in 0..4 {
                let qa = near_front(&mut rng);
                let qb: Vec<f64> = qa.iter().map(|v| v + rng.random_range(-0.4..0.4)).collect();
                let path = [qa.clone(), qb.clone()];
                let dense = path_clearance(&r, &obs, Some(&s), &path, 5e-4);
                match ch.motion_free(&qa, &qb, HOW) {
                    Ok(()) => {
                        assert!(dense.distance > 0.0, "passed but touches: {dense:?}");
                        passed += 1;
                        grazing += (dense.distance < 0.01) as usize;
                    }
                    Err(h) => {
                        // The reported state is within the margin of an obstacle.
                        let q: Vec<f64> = qa
                            .iter()
                            .zip(&qb)
                            .map(|(a, b)| a + h.fraction * (b - a))
                            .collect();
                        let at = path_clearance(&r, &obs, Some(&s), &[q.clone(), q], 1.0);
                        assert!(at.distance <= MARGIN_M, "{h:?}: {at:?}");
                        refused += 1;
                    }
                }
            }
        }
        assert!(
            passed > 40 && refused > 40 && grazing > 3,
            "passed {passed}, refused {refused}, grazing {grazing}"
        );
    }
}

#[test]
fn the_lanes_and_the_scalar_fallback_give_the_same_verdicts() {
    let r = Robot::ur3();
    let s = Scene::table_and_barrier();
    let mut simd = SimdChecker::new(&r, &s).unwrap();
    let mut one = SimdChecker::new(&r, &s).unwrap().force_scalar(true);
    assert_eq!(one.lanes(), 1);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    let mut differ = 0;
    for k in 0..200 {
        let obs = obstacles(300 + k, &mut rng);
        simd.set_request(&request(&obs));
        one.set_request(&request(&obs));
        let qa = near_front(&mut rng);
        let qb: Vec<f64> = qa.iter().map(|v| v + rng.random_range(-0.3..0.3)).collect();
        // The same parts in a different grouping: verdicts can differ only
        // by f32 rounding at a boundary.
        differ += (simd.motion_free(&qa, &qb, HOW).is_ok()
            != one.motion_free(&qa, &qb, HOW).is_ok()) as usize;
    }
    assert!(differ <= 2, "{differ} of 200 differ");
}

#[test]
fn a_motion_that_grazes_a_sphere_between_naive_samples_is_caught() {
    // The base turns 3 rad: the tool sweeps an arc of about a metre. A 1 cm
    // sphere on the arc between two of ten equally spaced states is missed by
    // checking those states, and must be caught by the bound.
    let r = Robot::ur3();
    let s = Scene::table_and_barrier();
    let qa = [-1.5, -1.2, 1.2, -1.5, -1.57, 0.0];
    let qb = [1.5, -1.2, 1.2, -1.5, -1.57, 0.0];
    let at = |t: f64| -> Vec<f64> { qa.iter().zip(&qb).map(|(a, b)| a + t * (b - a)).collect() };
    let tip = r.capsules(&at(0.55)).last().unwrap().b;
    let ball = [Obstacle::new_sphere(tip.map(|v| v as f32), 0.01)];
    let naive = (0..=10).all(|i| {
        let q = at(i as f64 / 10.0);
        path_clearance(&r, &ball, None, &[q.clone(), q], 1.0).distance > 0.0
    });
    assert!(
        naive,
        "the naive fixed step must miss it for the test to mean anything"
    );
    for scalar in [false, true] {
        let mut ch = SimdChecker::new(&r, &s).unwrap().force_scalar(scalar);
        ch.set_request(&request(&ball));
        let hit = ch.motion_free(&qa, &qb, HOW).unwrap_err();
        assert_eq!(hit.obstacle, s.obstacles().len(), "{hit:?}");
        assert!((hit.fraction - 0.55).abs() < 0.03, "{hit:?}");
    }
}

#[test]
fn the_checks_benchmark_runs_as_documented_and_reports_both_checkers() {
    // docs/service.md: `sonnplan bench --checks [--requests N] [--json]`.
    let j = crate::support::process::json_ok(crate::support::process::sonnplan().args([
        "bench",
        "--checks",
        "--requests",
        "40",
        "--json",
    ]));
    assert!(j["lanes"].as_u64().unwrap() >= 1, "{j}");
    let runs = j["runs"].as_array().unwrap();
    let boxes: Vec<u64> = runs.iter().map(|r| r["boxes"].as_u64().unwrap()).collect();
    assert_eq!(boxes, [0, 1, 8]);
    for r in runs {
        assert_eq!(r["motions"], 40, "{r}");
        for k in ["state_check_ns", "motion_check_ns"] {
            for c in ["simd", "scalar"] {
                let (p50, p99) = (
                    r[k][c]["p50"].as_f64().unwrap(),
                    r[k][c]["p99"].as_f64().unwrap(),
                );
                assert!(p50 > 0.0 && p50 <= p99, "{k} {c}: {r}");
            }
        }
        assert!(r["free"]["simd"].as_u64().unwrap() <= 40, "{r}");
    }
}
