//! Every motion of an `OK` answer is free: starts and goals drawn away from
//! a graph of real training trajectories (they cross the barrier), planned
//! with the production checks, and every returned segment re-checked densely
//! by another code path (FK + parry distance at ≤ 1 mm of motion per step),
//! not by the planner's bounds.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use sonnplan::graph::GraphFile;
use sonnplan::robot::Robot;
use sonnplan::scene::recheck::path_clearance;
use sonnplan::scene::Scene;
use sonnplan_ipc::{Detail, PlanRequest, PlanResponse, Status};

mod common;
use common::{scene_planner, tally, trajectory_graph};

/// The library's dense re-check (sampling, parry distances; not the planner's bound).
fn dense_collides(robot: &Robot, scene: &Scene, a: &[f64], b: &[f64]) -> bool {
    let path = [a.to_vec(), b.to_vec()];
    path_clearance(robot, &[], Some(scene), &path, 0.001).distance <= 0.0
}

#[test]
fn connecting_segments_through_the_barrier_never_come_back_ok() {
    let robot = Robot::ur3();
    let scene = Scene::table_and_barrier();
    let (g, trajectories) = trajectory_graph(&robot, &scene, 30);
    let snap = 0.6f32;
    let (img, mut p) = scene_planner(&robot, &scene, &g, snap);
    let file = GraphFile::from_bytes(&img, Default::default()).unwrap();
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    let (mut oks, mut seg_refusals, mut crossing_nearest) = (0, 0, 0);
    let mut out = Box::<PlanResponse>::default();
    let mut statuses = std::collections::BTreeMap::new();
    for i in 0..160 {
        // Both ends on one trajectory (so a path exists), which crosses the barrier.
        let r = trajectories[rng.random_range(0..trajectories.len())].clone();
        let a = rng.random_range(r.clone());
        let b = rng.random_range(r);
        let jitter = |q: &[f64], amp: f64, rng: &mut rand::rngs::StdRng| -> Vec<f32> {
            q.iter()
                .map(|x| (x + rng.random_range(-amp..amp)) as f32)
                .collect()
        };
        // Does the straight segment from `s` to its nearest neuron collide
        // while `s` itself is free (the case under test)?
        let crosses = |s: &[f32]| {
            let s64: Vec<f64> = s.iter().map(|&x| x as f64).collect();
            let (near, dist) = file.nearest_neuron(&s64);
            dist <= snap as f64
                && !scene.check(&robot, &s64).is_colliding()
                && dense_collides(&robot, &scene, &s64, g.weight(near))
        };
        let mut s = jitter(g.weight(a), 0.25, &mut rng);
        if i % 2 == 1 {
            // Every other start is searched for such a crossing (up to 60 draws).
            for _ in 0..60 {
                let c = jitter(g.weight(a), 0.5, &mut rng);
                if crosses(&c) {
                    s = c;
                    break;
                }
            }
        }
        let t = jitter(g.weight(b), 0.25, &mut rng);
        let crosses = crosses(&s);
        crossing_nearest += crosses as usize;
        *out = PlanResponse::default();
        p.plan(
            &PlanRequest::new(1, &s, &t, 1_000_000),
            Instant::now(),
            &mut out,
        );
        if out.status() == Status::InCollision && out.detail == Detail::StartSegmentCollides as u32
        {
            seg_refusals += 1;
        }
        if !tally(&mut statuses, &out) {
            continue;
        }
        oks += 1;
        let rows: Vec<Vec<f64>> = (0..out.n_waypoints as usize)
            .map(|i| out.waypoint(i).iter().map(|&x| x as f64).collect())
            .collect();
        for (k, w) in rows.windows(2).enumerate() {
            assert!(
                !dense_collides(&robot, &scene, &w[0], &w[1]),
                "OK path segment {k} of {} collides (start {s:?})",
                rows.len() - 1
            );
        }
    }
    assert!(oks > 50, "too few OK answers to say anything: {oks}");
    assert!(
        crossing_nearest > 0,
        "no start had a colliding segment to its nearest neuron: the test does not test"
    );
    assert!(seg_refusals + oks > 0);
    eprintln!("statuses: {statuses:?}");
    eprintln!("{oks} OK, {crossing_nearest} starts whose nearest-neuron segment collides, {seg_refusals} refused with StartSegmentCollides");
}
