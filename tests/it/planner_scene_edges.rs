//! Safety on a graph whose edges cut through the scene: the trajectory graph
//! plus long start-to-target edges (most pass through the barrier or the
//! table). The production planner must find the blocked edges, never put one
//! on a path, and every `OK` path — raw, smoothed, and the timed curve sampled
//! along time as a client executes it; with jittered ends and with request
//! obstacles — must pass the independent re-check
//! (`scene::independent`: its own DH kinematics, capsules, distances and a
//! fixed 1 mrad joint step). The stored whole-arm bounds are checked against
//! the same re-check.

use std::collections::{BTreeMap, HashSet};
use std::time::Instant;

use rand::{Rng, SeedableRng};
use sonnplan::client::bench::barrier_region;
use sonnplan::graph::GraphFile;
use sonnplan::plan::check::arm_sections;
use sonnplan::plan::timing::Limits;
use sonnplan::plan::MotionCheck;
use sonnplan::robot::Robot;
use sonnplan::scene::obstacle_spec::random_boxes;
use sonnplan::scene::Scene;
use sonnplan_ipc::{Obstacle, PlanRequest, PlanResponse, Status, FLAG_SMOOTH, FLAG_TIMED};

use crate::support::recheck::{clearance, executed_states, segment_collides, ur3_recheck};
use crate::support::{rows, scene_crossing_graph, scene_planner, tally};

fn f64s(q: &[f32]) -> Vec<f64> {
    q.iter().map(|&x| x as f64).collect()
}

#[test]
fn independent_kinematics_match_the_urdf_chain() {
    let robot = Robot::ur3();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for _ in 0..200 {
        let q: Vec<f64> = robot
            .limits()
            .iter()
            .map(|l| rng.random_range(l.lower.max(-3.2)..l.upper.min(3.2)))
            .collect();
        let ours = ur3_recheck().capsules(&q);
        let theirs = robot.capsules(&q);
        assert_eq!(ours.len(), theirs.len());
        for ((link, a, b, r), c) in ours.iter().zip(&theirs) {
            assert_eq!(*link, c.link);
            assert_eq!(*r, c.radius);
            for k in 0..3 {
                assert!(
                    (a[k] - c.a[k]).abs() < 1e-9 && (b[k] - c.b[k]).abs() < 1e-9,
                    "{link} at {q:?}: DH {a:?}–{b:?}, URDF {:?}–{:?}",
                    c.a,
                    c.b
                );
            }
        }
        let tool = robot.tool_pose(&q).translation.vector;
        let f = ur3_recheck().flange(&q);
        assert!((0..3).all(|k| (f[k] - tool[k]).abs() < 1e-9));
    }
}

/// The product's motion bound (`Robot::max_point_displacement`, per capsule
/// `capsule_displacements`) holds for the independently placed arm: no
/// capsule end's path, sampled every 1 mrad, is longer. Single-joint moves
/// from the outstretched arm (all joints 0) and from random poses are where
/// the bound is nearly tight, so a bound too small by half fails here.
#[test]
fn the_motion_bound_holds_for_the_independently_placed_arm() {
    let robot = Robot::ur3();
    let re = ur3_recheck();
    let nc = robot.n_capsules();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(31);
    let mut per = vec![0.0; nc];
    let mut tightest = 0.0f64;
    for k in 0..150 {
        let qa: Vec<f64> = if k < 12 {
            vec![0.0; 6]
        } else {
            (0..6).map(|_| rng.random_range(-3.0..3.0)).collect()
        };
        let mut qb = qa.clone();
        if k % 2 == 0 || k < 12 {
            qb[k % 6] += if k < 6 { 0.3 } else { -0.3 };
        } else {
            for v in &mut qb {
                *v += rng.random_range(-0.3..0.3);
            }
        }
        let bound = robot.max_point_displacement(&qa, &qb);
        robot.capsule_displacements(&qa, &qb, &mut per);
        let widest = qa
            .iter()
            .zip(&qb)
            .map(|(a, b)| (b - a).abs())
            .fold(0.0, f64::max);
        let steps = (widest / 1e-3).ceil() as usize;
        let at = |i: usize| -> Vec<f64> {
            let s = i as f64 / steps as f64;
            qa.iter().zip(&qb).map(|(a, b)| a + s * (b - a)).collect()
        };
        let mut prev = re.capsules(&qa);
        let mut len = vec![[0.0f64; 2]; nc];
        for i in 1..=steps {
            let cur = re.capsules(&at(i));
            for (l, (p, c)) in len.iter_mut().zip(prev.iter().zip(&cur)) {
                let d = |x: [f64; 3], y: [f64; 3]| {
                    ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2)).sqrt()
                };
                l[0] += d(p.1, c.1);
                l[1] += d(p.2, c.2);
            }
            prev = cur;
        }
        for (c, l) in len.iter().enumerate() {
            let moved = l[0].max(l[1]);
            assert!(
                moved <= per[c] + 1e-9 && moved <= bound + 1e-9,
                "{qa:?} → {qb:?}: capsule {c} ({}) moved {moved:.4} m, bound {:.4} m (all: {bound:.4} m)",
                prev[c].0,
                per[c]
            );
            if per[c] > 0.0 {
                tightest = tightest.max(moved / per[c]);
            }
        }
    }
    println!(
        "tightest capsule bound: moved {:.0} % of it",
        100.0 * tightest
    );
}

/// Random joint segments near the table, short and long.
fn segments(n: usize, seed: u64) -> Vec<(Vec<f64>, Vec<f64>)> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let centre = [0.5, -1.3, 1.6, -1.9, -1.57, 0.0];
    (0..n)
        .map(|i| {
            let a: Vec<f64> = centre
                .iter()
                .map(|c| c + rng.random_range(-0.8..0.8))
                .collect();
            let span = if i % 2 == 0 { 0.05 } else { 1.2 };
            let b: Vec<f64> = a
                .iter()
                .map(|v| v + rng.random_range(-span..span))
                .collect();
            (a, b)
        })
        .collect()
}

#[test]
fn stored_swept_bounds_hold_the_densely_sampled_arm_and_free_flags_are_free() {
    let (robot, scene) = (Robot::ur3(), Scene::table_and_barrier());
    let segs = segments(120, 11);
    let mut w = Vec::new();
    let mut edges = Vec::new();
    for (k, (a, b)) in segs.iter().enumerate() {
        w.extend(a.iter().chain(b));
        edges.push([2 * k as u32, 2 * k as u32 + 1]);
    }
    let (boxes, free) = arm_sections(&robot, &scene, &w, 6, &edges);
    let nc = robot.n_capsules();
    assert_eq!(boxes.len(), edges.len() * nc);
    let (mut blocked, mut colliding) = (0, 0);
    for (k, (a, b)) in segs.iter().enumerate() {
        // Every capsule at 1 mrad steps inside its stored box.
        let n = a
            .iter()
            .zip(b)
            .map(|(x, y)| ((y - x).abs() / 1e-3).ceil() as usize)
            .max()
            .unwrap()
            .max(1);
        for i in 0..=n {
            let s = i as f64 / n as f64;
            let q: Vec<f64> = a.iter().zip(b).map(|(x, y)| x + s * (y - x)).collect();
            for (c, (link, p, e, r)) in ur3_recheck().capsules(&q).iter().enumerate() {
                let x = &boxes[k * nc + c];
                for j in 0..3 {
                    let (lo, hi) = (p[j].min(e[j]) - r, p[j].max(e[j]) + r);
                    assert!(
                        lo >= x[j] as f64 && hi <= x[j + 3] as f64,
                        "segment {k}, {link} at s = {s}: [{lo}, {hi}] not in [{}, {}] (axis {j})",
                        x[j],
                        x[j + 3]
                    );
                }
            }
        }
        let touches = clearance(&[], Some(&scene), &[a.clone(), b.clone()]).distance <= 0.0;
        colliding += touches as usize;
        blocked += (free[k] == 0) as usize;
        assert!(
            !(touches && free[k] == 1),
            "segment {k} collides (independent re-check) but is stored as free"
        );
    }
    assert!(
        colliding > 10,
        "too few colliding segments to test: {colliding}"
    );
    assert!(blocked >= colliding);
}

#[test]
fn edges_through_the_scene_are_excluded_and_every_served_path_is_free() {
    let (robot, scene) = (Robot::ur3(), Scene::table_and_barrier());
    let (g, trajectories, added) = scene_crossing_graph(&robot, &scene, 30);
    let (img, p) = scene_planner(&robot, &scene, &g, 0.6);
    let mut p = p.with_timing(Limits::from_robot(&robot).unwrap());
    let file = GraphFile::from_bytes(&img, Default::default()).unwrap();
    let view = file.view();

    // Which file edges collide, by the independent re-check on the served (f32) weights.
    let mut blocked = HashSet::new();
    p.checker_mut()
        .begin(&PlanRequest::new(0, &[0.0; 6], &[0.0; 6], 1_000_000))
        .unwrap();
    for (e, [a, b]) in file.edges().iter().enumerate() {
        let (qa, qb) = (
            f64s(view.weight_f32(*a as usize)),
            f64s(view.weight_f32(*b as usize)),
        );
        if segment_collides(&scene, &qa, &qb) {
            blocked.insert((*a.min(b), *a.max(b)));
            assert!(
                !p.checker_mut().edge_free(&file, e as u32),
                "edge {e} ({a}–{b}) collides but the checker calls it free"
            );
        }
    }
    let long_blocked = added
        .iter()
        .filter(|[a, b]| blocked.contains(&(*a.min(b), *a.max(b))))
        .count();
    assert!(
        long_blocked >= added.len() / 3,
        "only {long_blocked} of {} long edges cross the scene: the test does not test",
        added.len()
    );
    assert!(
        p.always_excluded() >= blocked.len(),
        "{} edges excluded, {} collide",
        p.always_excluded(),
        blocked.len()
    );

    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let mut statuses = BTreeMap::new();
    let (mut oks, mut timed, mut detours, mut long_used) = (0, 0, 0, 0);
    let mut obstacle_oks = 0;
    let mut out = Box::<PlanResponse>::default();
    for i in 0..60 {
        // From near a trajectory's start to near its (or the next one's) target:
        // the long edge between them is the shortest way, and it is blocked or free.
        let k = i % trajectories.len();
        let r = &trajectories[k];
        let target = if i % 2 == 0 {
            r.end - 1
        } else {
            trajectories[(k + 1) % trajectories.len()].end - 1
        };
        let jitter = |q: &[f64], rng: &mut rand::rngs::StdRng| -> Vec<f32> {
            q.iter()
                .map(|x| (x + rng.random_range(-0.05..0.05)) as f32)
                .collect()
        };
        let s = jitter(g.weight(r.start), &mut rng);
        let t = jitter(g.weight(target), &mut rng);
        *out = PlanResponse::default();
        p.plan(
            &PlanRequest::new(1, &s, &t, 1_000_000),
            Instant::now(),
            &mut out,
        );
        if !tally(&mut statuses, &out) {
            continue;
        }
        oks += 1;
        for w in p.last_path().windows(2) {
            let key = (w[0].min(w[1]), w[0].max(w[1]));
            assert!(!blocked.contains(&key), "path uses blocked edge {key:?}");
            long_used += added.iter().any(|[a, b]| (*a.min(b), *a.max(b)) == key) as usize;
        }
        let raw = rows(&out);
        let c = clearance(&[], Some(&scene), &raw);
        assert!(c.distance > 0.0, "raw path {i} collides: {c:?}");

        let mut req = PlanRequest::new(2, &s, &t, 1_000_000);
        req.flags = FLAG_SMOOTH | FLAG_TIMED;
        let mut sm = Box::<PlanResponse>::default();
        p.plan(&req, Instant::now(), &mut sm);
        assert_eq!(sm.status(), Status::Ok);
        let c = clearance(&[], Some(&scene), &rows(&sm));
        assert!(c.distance > 0.0, "smoothed path {i} collides: {c:?}");
        if sm.done_flags & FLAG_TIMED != 0 {
            timed += 1;
            let c = clearance(&[], Some(&scene), &executed_states(&sm));
            assert!(c.distance > 0.0, "executed timed path {i} collides: {c:?}");
        }

        // A 3 cm box around the tool tip a quarter, half and three quarters
        // along the raw path: planned around or refused, never touched.
        // And random boxes near the barrier (most leave a path).
        let (lo, hi) = barrier_region(&scene);
        for frac in [1, 2, 3, 0] {
            let boxes = if frac == 0 {
                random_boxes(1 + i % 4, i as u64, lo, hi)
            } else {
                let tip = ur3_recheck()
                    .capsules(&raw[raw.len() * frac / 4])
                    .last()
                    .unwrap()
                    .2;
                vec![Obstacle::new_box(
                    tip.map(|v| v as f32),
                    [0.03; 3],
                    [0.0; 4],
                )]
            };
            let mut req = PlanRequest::new(3, &s, &t, 1_000_000).with_obstacles(&boxes);
            req.flags |= FLAG_SMOOTH | FLAG_TIMED;
            let mut ob = Box::<PlanResponse>::default();
            p.plan(&req, Instant::now(), &mut ob);
            if !tally(&mut statuses, &ob) {
                continue;
            }
            obstacle_oks += 1;
            detours += (ob.excluded_edges > 0) as usize;
            let c = clearance(&boxes, Some(&scene), &rows(&ob));
            assert!(c.distance > 0.0, "path {i} around the box collides: {c:?}");
            if ob.done_flags & FLAG_TIMED != 0 {
                let c = clearance(&boxes, Some(&scene), &executed_states(&ob));
                assert!(
                    c.distance > 0.0,
                    "timed path {i} around the box collides: {c:?}"
                );
            }
        }
    }
    eprintln!(
        "{} edges blocked ({long_blocked} of {} long ones), {} excluded; {oks} OK, {timed} timed, \
         {obstacle_oks} with boxes ({detours} detours), long edges used {long_used}; {statuses:?}",
        blocked.len(),
        added.len(),
        p.always_excluded()
    );
    assert!(
        oks >= 20 && timed >= 20 && obstacle_oks >= 10 && detours >= 1,
        "too few answers to say anything"
    );
}
