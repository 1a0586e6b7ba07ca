//! Every motion of an `OK` answer is free: starts and goals drawn away from
//! a graph of real training trajectories (they cross the barrier), planned
//! with the production checks, and every returned segment re-checked densely
//! by the independent re-check (`scene::independent`: DH kinematics, its own
//! capsules and distances, 1 mrad joint steps), not by the planner's bounds. The same for smoothed paths (`FLAG_SMOOTH`):
//! never longer, never colliding, deterministic.

use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use sonnplan::client::bench::pairs_from_csv;
use sonnplan::graph::GraphFile;
use sonnplan::plan::check::SceneCheck;
use sonnplan::plan::smooth::smooth;
use sonnplan::plan::timing::Limits;
use sonnplan::robot::{ik::tool_down_pose, Robot};
use sonnplan::scene::Scene;
use sonnplan::service::{open_planner, ServiceConfig};
use sonnplan_ipc::trajectory::{path_length, Trajectory};
use sonnplan_ipc::{
    Detail, PlanRequest, PlanResponse, Status, FLAG_SMOOTH, FLAG_TIMED, MAX_DOF, MAX_WAYPOINTS,
};

use crate::support::trajectory::curve_clearance;
use crate::support::{scene_planner, tally, trajectory_graph};

/// The independent re-check (the UR3's; `_robot` is the UR3).
fn dense_collides(_robot: &Robot, scene: &Scene, a: &[f64], b: &[f64]) -> bool {
    crate::support::recheck::segment_collides(scene, a, b)
}

#[test]
fn connecting_segments_through_the_barrier_never_come_back_ok() {
    let robot = Robot::ur3();
    let scene = Scene::table_and_barrier();
    let (g, trajectories) = trajectory_graph(&robot, &scene, 30);
    let snap = 0.6f32;
    let (img, p) = scene_planner(&robot, &scene, &g, snap);
    let mut p = p.with_timing(Limits::from_robot(&robot).unwrap());
    let file = GraphFile::from_bytes(&img, Default::default()).unwrap();
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    let (mut smoothed, mut ratios) = (0, vec![]);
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
            let (near, dist) = file.view().nearest_neuron(&s64);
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
        // The same request smoothed and timed: the same path's ends, never
        // longer, every new segment free, and the same answer twice.
        let raw = (out.n_waypoints, out.path_length);
        let mut req = PlanRequest::new(1, &s, &t, 1_000_000);
        req.flags = FLAG_SMOOTH | FLAG_TIMED;
        let mut sm = Box::<PlanResponse>::default();
        p.plan(&req, Instant::now(), &mut sm);
        assert_eq!(sm.status(), Status::Ok);
        assert_eq!(sm.raw_waypoints, raw.0);
        assert!(sm.done_flags & FLAG_TIMED != 0);
        let n = sm.n_waypoints as usize;
        assert!((2..=MAX_WAYPOINTS).contains(&n));
        assert_eq!(sm.waypoint(0), &s[..]);
        assert_eq!(sm.waypoint(n - 1), &t[..]);
        assert!(
            sm.path_length <= raw.1 * (1.0 + 1e-6),
            "smoothed {} > raw {}",
            sm.path_length,
            raw.1
        );
        for (k, w) in sm.waypoints[..n].windows(2).enumerate() {
            let (a, b) = (f64s(&w[0][..6]), f64s(&w[1][..6]));
            assert!(
                !dense_collides(&robot, &scene, &a, &b),
                "smoothed segment {k} of {} collides (start {s:?})",
                n - 1
            );
        }
        // The curve the arm executes (blends included), re-checked densely.
        let tr = Trajectory::from_response(&sm).unwrap();
        let cl = curve_clearance(&scene, &tr);
        assert!(
            cl.distance > 0.0,
            "the executed curve collides (start {s:?}): {cl:?}"
        );
        if sm.done_flags & FLAG_SMOOTH != 0 {
            smoothed += 1;
            ratios.push(sm.path_length / raw.1);
            let mut again = Box::<PlanResponse>::default();
            p.plan(&req, Instant::now(), &mut again);
            if again.done_flags & FLAG_SMOOTH != 0 {
                assert_eq!(again.n_waypoints, sm.n_waypoints);
                assert_eq!(again.waypoints[..n], sm.waypoints[..n]);
                assert_eq!(again.times[..n], sm.times[..n]);
                assert_eq!(again.blends[..n], sm.blends[..n]);
            }
        }
    }
    assert!(smoothed > 50, "too few finished smoothings: {smoothed}");
    ratios.sort_by(f32::total_cmp);
    assert!(
        ratios[ratios.len() / 2] < 0.95,
        "smoothing hardly shortens: {ratios:?}"
    );
    eprintln!(
        "smoothed {smoothed}: median length ratio {:.3}",
        ratios[ratios.len() / 2]
    );
    assert!(oks > 50, "too few OK answers to say anything: {oks}");
    assert!(
        crossing_nearest > 0,
        "no start had a colliding segment to its nearest neuron: the test does not test"
    );
    assert!(seg_refusals + oks > 0);
    eprintln!("statuses: {statuses:?}");
    eprintln!("{oks} OK, {crossing_nearest} starts whose nearest-neuron segment collides, {seg_refusals} refused with StartSegmentCollides");
}

fn f64s(q: &[f32]) -> Vec<f64> {
    q.iter().map(|&x| x as f64).collect()
}

/// Whether every segment of `rows` (6 joints) is free by the dense re-check.
fn densely_free(robot: &Robot, scene: &Scene, rows: &[[f32; MAX_DOF]]) -> bool {
    rows.windows(2)
        .all(|w| !dense_collides(robot, scene, &f64s(&w[0][..6]), &f64s(&w[1][..6])))
}

const REF: [f64; 6] = [0.5, -1.3, 1.6, -1.9, -1.57, 0.0];

/// A zig-zag joint path from one side of the barrier to the other, over it:
/// tool-down poses along up–across–down with joint noise, every segment
/// passing the production segment check.
fn zigzag(r: &Robot, check: &mut SceneCheck, seed: u64) -> Vec<[f32; MAX_DOF]> {
    use sonnplan::plan::MotionCheck;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let x = rng.random_range(0.26..0.40);
    let (y0, y1) = (rng.random_range(0.11..0.2), -rng.random_range(0.11..0.2));
    let (z0, top) = (rng.random_range(0.10..0.14), rng.random_range(0.24..0.32));
    let mut tool = vec![];
    let k = 8;
    for i in 0..=k {
        tool.push([x, y0, z0 + (top - z0) * i as f64 / k as f64]);
    }
    for i in 1..=k {
        tool.push([x, y0 + (y1 - y0) * i as f64 / k as f64, top]);
    }
    for i in 1..=k {
        tool.push([x, y1, top + (z0 - top) * i as f64 / k as f64]);
    }
    let mut prev = REF.to_vec();
    let mut path: Vec<[f32; MAX_DOF]> = vec![];
    for (i, p) in tool.iter().enumerate() {
        let q = r
            .ik_nearest(&tool_down_pose(*p, 0.0), &prev)
            .expect("reachable");
        prev = q.clone();
        let mut row = [0f32; MAX_DOF];
        for j in 0..6 {
            row[j] = q[j] as f32;
        }
        let ends = i == 0 || i + 1 == tool.len();
        let mut noisy = row;
        if !ends {
            for v in noisy.iter_mut().take(6) {
                *v += rng.random_range(-0.08..0.08);
            }
        }
        let last = path.last().copied();
        let mut ok = |c: &[f32; MAX_DOF]| {
            check.config_free(&f64s(&c[..6])).is_ok()
                && last.is_none_or(|l| check.segment_free(&f64s(&l[..6]), &f64s(&c[..6])).is_ok())
        };
        if ok(&noisy) {
            path.push(noisy);
        } else {
            assert!(
                ok(&row),
                "seed {seed}: the unperturbed pose {i} must be free"
            );
            path.push(row);
        }
    }
    path
}

#[test]
fn smoothing_over_the_barrier_shortens_and_never_collides() {
    let (r, s) = (Robot::ur3(), Scene::table_and_barrier());
    let mut check = SceneCheck::new(r.clone(), s.clone());
    let mut ratios = vec![];
    for seed in 0..6 {
        let raw = zigzag(&r, &mut check, seed);
        assert!(densely_free(&r, &s, &raw), "seed {seed}: raw path collides");
        // The re-check can fail: straight from start to goal goes through the barrier.
        assert!(!densely_free(&r, &s, &[raw[0], *raw.last().unwrap()]));
        let n = raw.len();
        let mut rows = [[0f32; MAX_DOF]; MAX_WAYPOINTS];
        rows[..n].copy_from_slice(&raw);
        let until = Instant::now() + Duration::from_secs(60);
        let out = smooth(&mut rows, n, 6, until, &mut check);
        assert!(out.finished && out.n >= 3, "seed {seed}: {out:?}");
        let smoothed = &rows[..out.n];
        assert_eq!((smoothed[0], smoothed[out.n - 1]), (raw[0], raw[n - 1]));
        let (l0, l1) = (path_length(&raw, 6), path_length(smoothed, 6));
        assert!(l1 <= l0 * (1.0 + 1e-6), "seed {seed}: {l1} > {l0}");
        assert!(
            densely_free(&r, &s, smoothed),
            "seed {seed}: smoothed path collides"
        );
        let mut again = [[0f32; MAX_DOF]; MAX_WAYPOINTS];
        again[..n].copy_from_slice(&raw);
        let out2 = smooth(&mut again, n, 6, until, &mut check);
        assert_eq!(out, out2);
        assert_eq!(&again[..out2.n], smoothed);
        ratios.push(l1 / l0);
    }
    // The zig-zag noise is worth removing: every path gets clearly shorter.
    assert!(ratios.iter().all(|&x| x < 0.9), "{ratios:?}");
}

/// The aim, measured on the demo graph (`cargo run --release -- demo`):
/// cross-barrier pairs from its training data, smoothed and timed by the
/// service planner, every smoothed path re-checked densely. Prints the
/// figures; asserts only safety. Run with
/// `cargo test --release --test it planner_safety:: -- --ignored --nocapture`
/// (`SONNPLAN_DEMO` = the demo directory, default `out/demo`).
#[test]
#[ignore = "needs out/demo (cargo run --release -- demo)"]
fn smoothing_on_the_demo_graph() {
    let dir = std::path::PathBuf::from(
        std::env::var("SONNPLAN_DEMO").unwrap_or_else(|_| "out/demo".into()),
    );
    let (robot, scene) = (Robot::ur3(), Scene::table_and_barrier());
    let cfg = ServiceConfig::default();
    let mut p = open_planner(&dir.join("graph.sonn"), &cfg).unwrap().planner;
    let pairs = pairs_from_csv(&dir.join("data.csv"), 6).unwrap();
    let (mut ratios, mut durations, mut unfinished, mut rows) = (vec![], vec![], 0, vec![]);
    let mut out = Box::<PlanResponse>::default();
    for q in pairs.iter().take(200) {
        let mut req = PlanRequest::new(1, &q.start[..6], &q.goal[..6], 1_000_000);
        *out = PlanResponse::default();
        p.plan(&req, Instant::now(), &mut out);
        if out.status() != Status::Ok {
            continue;
        }
        let raw = (out.n_waypoints, out.path_length);
        req.flags = FLAG_SMOOTH | FLAG_TIMED;
        *out = PlanResponse::default();
        p.plan(&req, Instant::now(), &mut out);
        assert_eq!(out.status(), Status::Ok);
        let n = out.n_waypoints as usize;
        assert!(
            densely_free(&robot, &scene, &out.waypoints[..n]),
            "a smoothed path collides: {:?} → {:?}",
            &q.start[..6],
            &q.goal[..6]
        );
        unfinished += usize::from(out.done_flags & FLAG_SMOOTH == 0);
        ratios.push(out.path_length / raw.1);
        durations.push(out.duration_s);
        rows.push((raw.0, out.n_waypoints));
    }
    let med = |v: &mut Vec<f32>| {
        v.sort_by(f32::total_cmp);
        v[v.len() / 2]
    };
    let k = ratios.len();
    let mut sorted = ratios.clone();
    sorted.sort_by(f32::total_cmp);
    rows.sort();
    println!(
        "{k} OK pairs of {}: length ratio smoothed/raw median {:.3} (p10 {:.3}, p90 {:.3}); \
         colliding after smoothing 0 (dense re-check); unfinished {unfinished}; \
         median duration {:.3} s; median rows raw → smoothed {} → {}",
        pairs.len().min(200),
        med(&mut ratios),
        sorted[k / 10],
        sorted[k * 9 / 10],
        med(&mut durations),
        rows[k / 2].0,
        {
            let mut r: Vec<u32> = rows.iter().map(|r| r.1).collect();
            r.sort();
            r[k / 2]
        }
    );
}
