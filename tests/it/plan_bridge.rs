//! Ends away from the training data: with the production checks on a graph
//! of real training trajectories, ends drawn 0.25 rad (σ, per joint) around
//! its neurons are answered; the bridged ones' paths, bridge segments
//! included, pass the dense independent re-check, and the same request
//! gives the same path. The service counts bridged answers, logs their
//! paths (opt-in), and `sonnplan retrain --also-data` learns from them.

use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use sonnplan::client::bench::offdata::gauss;
use sonnplan::robot::Robot;
use sonnplan::scene::recheck::path_clearance;
use sonnplan::scene::Scene;
use sonnplan_ipc::{
    ClientWait, PlanRequest, PlanResponse, Status, DONE_BRIDGED_GOAL, DONE_BRIDGED_START,
};

use crate::support::*;

fn rows(out: &PlanResponse) -> Vec<Vec<f64>> {
    (0..out.n_waypoints as usize)
        .map(|i| out.waypoint(i).iter().map(|&x| x as f64).collect())
        .collect()
}

#[test]
fn off_data_ends_are_bridged_on_checked_deterministic_paths() {
    let robot = Robot::ur3();
    let scene = Scene::table_and_barrier();
    let (g, trajectories) = trajectory_graph(&robot, &scene, 20);
    let (_, mut p) = scene_planner(&robot, &scene, &g, 0.6);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(24);
    let lim = robot.limits();
    // A free end within the limits, σ rad per joint around a neuron of
    // trajectory `t` (both ends on one trajectory: a path exists).
    let end = |rng: &mut rand_chacha::ChaCha8Rng, t: usize, sigma: f64| loop {
        let w = g.weight(rng.random_range(trajectories[t].clone()));
        let q: Vec<f32> = w.iter().map(|x| (x + sigma * gauss(rng)) as f32).collect();
        let q64: Vec<f64> = q.iter().map(|&x| x as f64).collect();
        let inside = q64
            .iter()
            .zip(lim)
            .all(|(v, l)| *v >= l.lower && *v <= l.upper);
        if inside && !scene.check(&robot, &q64).is_colliding() {
            return q;
        }
    };
    let mut statuses = std::collections::BTreeMap::new();
    let (mut oks, mut bridged) = (0, 0);
    let mut out = Box::<PlanResponse>::default();
    let n = 120;
    for i in 0..n {
        // Every other start far off the data (often beyond the reach radius).
        let tr = rng.random_range(0..trajectories.len());
        let sigma = if i % 2 == 0 { 0.25 } else { 0.8 };
        let (s, t) = (end(&mut rng, tr, sigma), end(&mut rng, tr, 0.25));
        let req = PlanRequest::new(1, &s, &t, 200_000);
        *out = PlanResponse::default();
        p.plan(&req, Instant::now(), &mut out);
        if !tally(&mut statuses, &out) {
            continue;
        }
        oks += 1;
        if out.done_flags & (DONE_BRIDGED_START | DONE_BRIDGED_GOAL) == 0 {
            continue;
        }
        bridged += 1;
        // Every segment, the bridge's included, densely re-checked.
        let path = rows(&out);
        let c = path_clearance(&robot, &[], Some(&scene), &path, 0.001);
        assert!(c.distance > 0.0, "bridged path touches {c:?}");
        // The same request, the same path.
        let mut again = Box::<PlanResponse>::default();
        p.plan(&req, Instant::now(), &mut again);
        let k = out.n_waypoints as usize;
        assert_eq!(again.n_waypoints, out.n_waypoints);
        assert_eq!(again.waypoints[..k], out.waypoints[..k]);
    }
    eprintln!("{oks} of {n} OK, {bridged} bridged; statuses {statuses:?}");
    assert!(
        bridged > 0,
        "no end needed a bridge: the test does not test"
    );
    // Unreachable ends are now the bridge's failures only, never a refusal
    // without trying.
    for k in statuses.keys() {
        assert!(
            !k.starts_with("StartUnreachable/0") && !k.starts_with("GoalUnreachable/0"),
            "{statuses:?}"
        );
    }
}

/// `n` straight joint-space trajectories of 30 samples (6 joints) within
/// ±0.5 rad of the origin.
fn csv(n: usize) -> String {
    let mut s = String::from("trajectory,step,q0,q1,q2,q3,q4,q5\n");
    for t in 0..n {
        for k in 0..30 {
            let f = k as f64 / 29.0;
            s.push_str(&format!("{t},{k}"));
            for j in 0..6 {
                let a = ((t * 7 + j * 3) as f64 * 0.37).sin() * 0.5;
                let b = ((t * 5 + j * 11) as f64 * 0.23).cos() * 0.5;
                s.push_str(&format!(",{:.6}", a + f * (b - a)));
            }
            s.push('\n');
        }
    }
    s
}

#[test]
fn serve_log_retrain_publish_learns_the_bridged_region() {
    const T: Duration = Duration::from_secs(120);
    let dir = tempfile::tempdir().unwrap();
    let graphs = dir.path().join("graphs");
    std::fs::create_dir(&graphs).unwrap();
    let cfg = dir.path().join("service.toml");
    std::fs::write(&cfg, "scene = \"none\"\nbridge_log = 100\n").unwrap();
    let prefix = unique_prefix("bridgelog");
    let _srv = serve_graph_dir(&prefix, "event", Some(&cfg), &graphs);
    let mut c = connect(&prefix, ClientWait::Event);
    let data = dir.path().join("train.csv");
    std::fs::write(&data, csv(12)).unwrap();
    let ck = dir.path().join("model.ckpt");
    let (gd, cf) = (graphs.display().to_string(), cfg.display().to_string());
    let retrain = |extra: &[&str]| {
        let mut args = vec![
            "retrain",
            "--json",
            "--quiet",
            "--data",
            data.to_str().unwrap(),
            "--runs",
            "3",
            "--graph-dir",
            &gd,
            "--config",
            &cf,
            "--prefix",
            &prefix,
        ];
        args.extend_from_slice(extra);
        let (ok, out, err) = run(&args, T);
        assert!(ok, "retrain failed: {out} {err}");
        serde_json::from_str::<serde_json::Value>(out.trim()).unwrap()
    };
    let j = retrain(&["--checkpoint-out", ck.to_str().unwrap()]);
    assert_eq!(j["result"]["outcome"], "active", "{j}");
    // An end 2 rad off the data on joint 0: no neuron within reach, bridged.
    let far = [2.0f32, 0.0, 0.0, 0.0, 0.0, 0.0];
    let near = [0.0f32; 6];
    let req = PlanRequest::new(c.next_id(), &far, &near, 100_000);
    let out = c.request_with(&req, T, |r| *r).unwrap();
    assert_eq!(out.status(), Status::Ok, "detail {}", out.detail);
    assert_ne!(out.done_flags & DONE_BRIDGED_START, 0);
    let st = c.status(T).unwrap();
    assert_eq!(st.bridged, 1);
    // The log reaches the file at the next housekeeping (about 1 s).
    let log = graphs.join("bridged.csv");
    let t0 = Instant::now();
    let text = loop {
        let t = std::fs::read_to_string(&log).unwrap_or_default();
        if t.lines().count() > 1 || t0.elapsed() > T {
            break t;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let logged = sonnplan::data::read_csv(&log, None).unwrap();
    assert_eq!(logged.n_trajectories(), 1, "{text}");
    assert_eq!(logged.trajectory_len(0), out.n_waypoints as usize);
    assert_eq!(logged.sample(0)[0], 2.0);
    // Retrain on the data and the log, continuing the checkpoint: the new
    // graph has neurons where the bridge went.
    let j2 = retrain(&[
        "--resume",
        ck.to_str().unwrap(),
        "--also-data",
        log.to_str().unwrap(),
    ]);
    assert_eq!(j2["result"]["outcome"], "active", "{j2}");
    assert_eq!(j2["trajectories"], 13, "{j2}");
    let f = sonnplan::graph::GraphFile::open(j2["path"].as_str().unwrap()).unwrap();
    let q: Vec<f64> = far.iter().map(|&x| x as f64).collect();
    let (_, d_new) = f.view().nearest_neuron(&q);
    let f1 = sonnplan::graph::GraphFile::open(j["path"].as_str().unwrap()).unwrap();
    let (_, d_old) = f1.view().nearest_neuron(&q);
    assert!(
        d_new < d_old,
        "retrained graph no nearer the bridged end: {d_new} vs {d_old}"
    );
}
