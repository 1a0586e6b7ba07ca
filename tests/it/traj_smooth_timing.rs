//! Timing against the joint limits, sampled at 1 kHz: on random paths, and
//! on smoothed, timed answers of a real `sonnplan serve` over iceoryx2
//! (never longer than the raw path, deterministic, at rest exactly at both
//! ends, free for the whole arm along the executed curve, the deadline
//! honoured with `done_flags` telling an unfinished smoothing).
//! That smoothed paths never collide is in `planner_safety.rs` (dense re-check).

use std::time::{Duration, Instant};

use crate::support::recheck::{clearance, segment_collides};
use crate::support::trajectory::{
    assert_rest_at_ends, check_limits_1khz, curve_clearance, executed_states,
};
use crate::support::*;
use rand::{Rng, SeedableRng};
use sonnplan::plan::check::{MotionCheck, NoChecks, SceneCheck};
use sonnplan::plan::timing::{time_path, Limits};
use sonnplan::robot::Robot;
use sonnplan::scene::Scene;
use sonnplan_ipc::trajectory::Trajectory;
use sonnplan_ipc::{
    ClientWait, Detail, PlanRequest, Status, FLAG_SMOOTH, FLAG_TIMED, MAX_DOF, MAX_WAYPOINTS,
};

#[test]
fn timing_respects_the_limits_on_random_paths_at_1_khz() {
    let robot = Robot::ur3();
    let lim = Limits::from_robot(&robot).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut best = (0.0f64, 0.0f64);
    let far = Instant::now() + Duration::from_secs(60);
    for case in 0..40 {
        let n = rng.random_range(2..12);
        let mut rows = vec![[0f32; MAX_DOF]; MAX_WAYPOINTS];
        let scale = [0.01, 0.3, 2.0][case % 3];
        for i in 1..n {
            let prev = rows[i - 1];
            for (d, p) in rows[i].iter_mut().zip(&prev).take(6) {
                *d = p + rng.random_range(-scale..scale);
            }
        }
        if case % 7 == 0 {
            rows[n - 1] = rows[n - 2]; // a zero-length segment
        }
        let (start, goal) = (rows[0], rows[n - 1]);
        let (mut times, mut blends) = (vec![0f32; MAX_WAYPOINTS], vec![0f32; MAX_WAYPOINTS]);
        let t = time_path(
            &mut rows,
            n,
            &lim,
            &mut times,
            &mut blends,
            far,
            &mut NoChecks,
        )
        .unwrap();
        assert_eq!(
            (t.n, t.stops, t.all_stops),
            (n, 0, false),
            "nothing collides"
        );
        let tr = Trajectory::new(&rows[..n], &times[..n], &blends[..n], 6).unwrap();
        assert_eq!(t.duration, tr.duration());
        let (pv, pa) = check_limits_1khz(&tr, &lim);
        assert_rest_at_ends(&tr, &start[..6], &goal[..6]);
        best = (best.0.max(pv), best.1.max(pa));
    }
    // Not trivially slow: the binding limit is (nearly) reached.
    assert!(best.0 > 0.99 && best.1 > 0.98, "{best:?}");
}

/// A corner over the barrier whose blend, timed without checks, clips it:
/// timed with the scene's checks the blend there is made smaller (its legs
/// split, the parts next to the corner slowed), not a collision and not a
/// stop; the curve is free by the independent re-check and within limits.
#[test]
fn a_blend_that_would_clip_the_barrier_gets_smaller() {
    let (robot, scene) = (Robot::ur3(), Scene::table_and_barrier());
    let lim = Limits::from_robot(&robot).unwrap();
    let mut check = SceneCheck::new(robot.clone(), scene.clone());
    let far = Instant::now() + Duration::from_secs(60);
    // The demo's cross-barrier motion (README): straight, it hits the barrier.
    let a = [-1.902f32, -1.380, 2.756, -2.947, -1.571, -2.147];
    let b = [-0.041f32, -1.106, 2.183, -2.648, -1.571, -1.934];
    let w = |r: &[f32]| r.iter().map(|&x| x as f64).collect::<Vec<f64>>();
    assert!(segment_collides(&scene, &w(&a), &w(&b)));
    let time = |rows: &mut Vec<[f32; MAX_DOF]>, check: &mut dyn MotionCheck| {
        let (mut times, mut blends) = (vec![0f32; MAX_WAYPOINTS], vec![0f32; MAX_WAYPOINTS]);
        let t = time_path(rows, 3, &lim, &mut times, &mut blends, far, check).unwrap();
        (t, times, blends)
    };
    // The corner: the midpoint lifted (shoulder and elbow) just enough for
    // both legs to clear the barrier, so the corner's blend, which cuts
    // towards the straight motion, dips into it.
    let lifts: [[f32; 2]; 4] = [[-1.0, 0.0], [-1.0, -1.0], [0.0, -1.0], [-1.0, 1.0]];
    let places = [0.5f32, 0.35, 0.65, 0.2, 0.8];
    for (u, lift) in places.iter().flat_map(|u| lifts.map(|l| (*u, l))) {
        for step in 1..60 {
            let mut rows = vec![[0f32; MAX_DOF]; MAX_WAYPOINTS];
            rows[0][..6].copy_from_slice(&a);
            rows[2][..6].copy_from_slice(&b);
            for j in 0..6 {
                rows[1][j] = a[j] + u * (b[j] - a[j]);
            }
            rows[1][1] += lift[0] * 0.02 * step as f32;
            rows[1][2] += lift[1] * 0.02 * step as f32;
            let legs = (
                check.shortcut_free(&w(&rows[0][..6]), &w(&rows[1][..6])),
                check.shortcut_free(&w(&rows[1][..6]), &w(&rows[2][..6])),
            );
            if legs.0.is_err() || legs.1.is_err() {
                continue;
            }
            let mut free_rows = rows.clone();
            let (t, times, blends) = time(&mut free_rows, &mut NoChecks);
            let tr = Trajectory::new(&free_rows[..3], &times[..3], &blends[..3], 6).unwrap();
            let cl = clearance(&[], Some(&scene), &executed_states(&tr, 1000.0));
            if cl.distance > 0.0 {
                eprintln!(
                    "at {u}, lift {lift:?} x {step}: the blend clears by {:.4} m",
                    cl.distance
                );
                break; // this lift's first free corner does not clip: the next lift
            }
            let corner = rows[1];
            let (s, times, blends) = time(&mut rows, &mut check);
            assert!(
                s.splits == 1 && s.shrinks > 0 && s.stops == 0 && !s.all_stops,
                "{s:?}"
            );
            assert!(s.duration > t.duration);
            let n = s.n;
            let tr = Trajectory::new(&rows[..n], &times[..n], &blends[..n], 6).unwrap();
            let cl = clearance(&[], Some(&scene), &executed_states(&tr, 1000.0));
            assert!(cl.distance > 0.0, "the smaller blend touches: {cl:?}");
            check_limits_1khz(&tr, &lim);
            assert_rest_at_ends(&tr, &a, &b);
            // Through the corner without stopping.
            let k = (0..n)
                .find(|&k| rows[k] == corner)
                .expect("the corner is kept");
            let at = tr.sample(times[k] as f64);
            assert!(at.qd[..6].iter().any(|v| v.abs() > 0.01), "{at:?}");
            eprintln!(
                "at {u}, lift {lift:?} x {step}: {s:?}; clearance {:.4} m",
                cl.distance
            );
            return;
        }
    }
    panic!("no lifted corner over the barrier whose blend clips it");
}

/// Served over iceoryx2 on a graph of generated training trajectories, from
/// the first sample of one to the last of the next where the tool is on the
/// other side of the barrier: smoothed paths keep corners round the barrier,
/// so the blends (and the non-stop claim) are exercised.
#[test]
fn served_smoothed_timed_trajectories_respect_the_limits_and_are_free() {
    let mut sv = serve_trajectories("traj");
    let (g, c) = (&sv.graph, &mut sv.client);
    let robot = Robot::ur3();
    let scene = Scene::table_and_barrier();
    let lim = Limits::from_robot(&robot).unwrap();
    let q = |i: usize| g.weight(i).iter().map(|&x| x as f32).collect::<Vec<f32>>();
    let side = |i: usize| tool_tip(&robot, g.weight(i))[1] > 0.0;
    let (mut oks, mut shorter, mut durations) = (0, 0, vec![]);
    let (mut corners, mut through) = (0, 0);
    let nt = sv.trajectories.len();
    for k in 0..nt {
        let (a, b) = (
            sv.trajectories[k].start,
            sv.trajectories[(k + 1) % nt].end - 1,
        );
        if side(a) == side(b) {
            continue;
        }
        let (s, t) = (q(a), q(b));
        let raw = ask(c, &PlanRequest::new(k as u64, &s, &t, 1_000_000));
        if raw.status() != Status::Ok {
            continue;
        }
        let mut req = PlanRequest::new(1000 + k as u64, &s, &t, 1_000_000);
        req.flags = FLAG_SMOOTH | FLAG_TIMED;
        let r = ask(c, &req);
        assert_eq!(r.status(), Status::Ok, "pair {k}");
        assert!(r.done_flags & FLAG_TIMED != 0);
        assert_eq!(r.raw_waypoints, raw.n_waypoints);
        assert!(r.path_length <= raw.path_length * (1.0 + 1e-6));
        shorter += usize::from(r.path_length < raw.path_length * 0.99);
        let n = r.n_waypoints as usize;
        assert_eq!((r.waypoint(0), r.waypoint(n - 1)), (&s[..], &t[..]));
        let tr = Trajectory::from_response(&r).unwrap();
        assert_eq!(r.duration_s, tr.duration() as f32);
        let (pv, pa) = check_limits_1khz(&tr, &lim);
        assert!(pv <= 1.0 && pa <= 1.0);
        assert_rest_at_ends(&tr, &s, &t);
        // Non-stop: no row repeats (no stop) and the arm is moving at every
        // interior waypoint's time.
        let stops = r.waypoints[..n].windows(2).any(|w| w[0] == w[1]);
        if n > 2 {
            corners += 1;
            through += usize::from(
                !stops
                    && (1..n - 1).all(|i| {
                        let st = tr.sample(r.times[i] as f64);
                        st.qd[..6].iter().any(|v| v.abs() > 0.05)
                    }),
            );
        }
        // The executed curve, re-checked densely: free for the whole arm.
        let cl = curve_clearance(&scene, &tr);
        assert!(
            cl.distance > 0.0,
            "pair {k}: the executed curve touches {cl:?}"
        );
        durations.push(tr.duration());
        // Deterministic: the same request, the same answer (when both finished).
        let again = ask(c, &req);
        if r.done_flags & FLAG_SMOOTH != 0 && again.done_flags & FLAG_SMOOTH != 0 {
            assert_eq!(again.n_waypoints, r.n_waypoints);
            assert_eq!(again.waypoints[..n], r.waypoints[..n]);
            assert_eq!(again.times[..n], r.times[..n]);
            assert_eq!(again.blends[..n], r.blends[..n]);
        }
        oks += 1;
    }
    assert!(oks >= 5, "only {oks} OK cross-barrier answers");
    assert!(shorter > 0, "smoothing never shortened a path");
    assert!(
        corners >= 3 && through == corners,
        "{through} of {corners} trajectories with corners ran through them without stopping"
    );
    durations.sort_by(f64::total_cmp);
    eprintln!(
        "{oks} smoothed, timed cross-barrier answers ({corners} with corners); median duration {:.3} s",
        durations[durations.len() / 2]
    );
}

#[test]
fn served_smoothing_honours_the_deadline() {
    let mut sv = serve_sonn("trajdl", 400);
    let (g, c) = (&sv.graph, &mut sv.client);
    let q = |i: usize| g.weight(i).iter().map(|&x| x as f32).collect::<Vec<f32>>();
    let (s, t) = (q(3), q(396));
    let raw = ask(c, &PlanRequest::new(1, &s, &t, 1_000_000));
    assert_eq!(raw.status(), Status::Ok);
    // Ever larger deadlines: too short to plan, time to plan but not to
    // finish smoothing, time for both. Each answer is a refusal or a whole,
    // never longer path; done_flags tells which smoothings finished.
    // Every µs up to 600, then doubling until a smoothing finished (a slow
    // or loaded machine needs longer; nothing here depends on its speed).
    let (mut exceeded, mut unfinished, mut finished) = (0, 0, 0);
    let doubling = std::iter::successors(Some(1200u32), |d| d.checked_mul(2));
    for us in (1..=600u32).chain(doubling) {
        if us > 600 && finished > 0 {
            break;
        }
        assert!(us <= 10_000_000, "no smoothing finished within 10 s");
        let mut req = PlanRequest::new(10 + us as u64, &s, &t, us);
        req.flags = FLAG_SMOOTH;
        let r = ask(c, &req);
        match r.status() {
            Status::DeadlineExceeded => {
                exceeded += 1;
                continue;
            }
            Status::Ok => {}
            other => panic!("deadline {us} µs: {other:?}"),
        }
        let n = r.n_waypoints as usize;
        assert!(n >= 2 && r.raw_waypoints == raw.n_waypoints);
        assert_eq!((r.waypoint(0), r.waypoint(n - 1)), (&s[..], &t[..]));
        assert!(r.path_length <= raw.path_length * (1.0 + 1e-6));
        if r.done_flags & FLAG_SMOOTH != 0 {
            finished += 1;
        } else {
            unfinished += 1;
        }
    }
    eprintln!("deadline sweep: {exceeded} exceeded, {unfinished} unfinished, {finished} finished");
    // The window between a found path and a finished smoothing is a few µs
    // here, so an unfinished answer is not certain; the deterministic case is
    // the unit test `an_expired_deadline_returns_the_whole_path`.
    assert!(exceeded > 0 && finished > 0, "{exceeded} {finished}");
}

#[test]
fn timing_without_limits_is_a_clear_refusal() {
    // A JSON graph has no robot, so no velocity or acceleration limits.
    let (_dir, _srv, prefix) = serve_status("trajjson", "event");
    let c = &mut connect(&prefix, ClientWait::Event);
    let mut req = PlanRequest::new(1, &[0.001, 0.0], &[0.5, 0.0], 100_000);
    req.flags = FLAG_TIMED | FLAG_SMOOTH;
    let r = ask(c, &req);
    assert_eq!(
        (r.status(), r.detail, r.n_waypoints),
        (Status::InvalidRequest, Detail::FlagCombination as u32, 0)
    );
    // Smoothing alone needs no limits: the joint boxes are its checks.
    req.flags = FLAG_SMOOTH;
    let r = ask(c, &req);
    let raw = ask(c, &PlanRequest::new(2, &[0.001, 0.0], &[0.5, 0.0], 100_000));
    assert_eq!(r.status(), Status::Ok);
    assert!(r.done_flags & FLAG_SMOOTH != 0 && r.done_flags & FLAG_TIMED == 0);
    assert!(
        r.n_waypoints < raw.n_waypoints,
        "{} vs {}",
        r.n_waypoints,
        raw.n_waypoints
    );
}
