//! Training data and graphs for tests: synthetic trajectories, a graph of
//! generated (collision-free) UR3 trajectories, and the built binary.
#![allow(dead_code)]

use std::process::Command;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sonnplan::data::generate::{generate, GenerateConfig};
use sonnplan::data::Dataset;
use sonnplan::graph::file::{build_image, GraphMeta, WriteOptions};
use sonnplan::graph::{Graph, GraphFile};
use sonnplan::plan::check::SceneCheck;
use sonnplan::plan::Planner;
use sonnplan::robot::Robot;
use sonnplan::scene::Scene;

/// The `sonnplan` binary built for this test run.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sonnplan"))
}

/// Runs the binary with `args`: (success, stdout, stderr).
pub fn run(args: &[&str]) -> (bool, String, String) {
    let o = bin().args(args).output().unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// `m` smooth 6-D trajectories of `len` samples each: straight-ish joint moves
/// between random configurations with a sinusoidal bend.
pub fn synthetic(m: usize, len: usize, seed: u64) -> Dataset {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut d = Dataset::new(6);
    for _ in 0..m {
        let a: Vec<f64> = (0..6).map(|_| rng.random_range(-1.5..1.5)).collect();
        let b: Vec<f64> = (0..6).map(|_| rng.random_range(-1.5..1.5)).collect();
        let bend: Vec<f64> = (0..6).map(|_| rng.random_range(-0.3..0.3)).collect();
        let mut flat = Vec::with_capacity(len * 6);
        for k in 0..len {
            let s = k as f64 / (len - 1).max(1) as f64;
            for j in 0..6 {
                flat.push(a[j] + (b[j] - a[j]) * s + bend[j] * (std::f64::consts::PI * s).sin());
            }
        }
        d.push_trajectory(&flat).unwrap();
    }
    d
}

/// Neurons = the samples of some training trajectories, edges = consecutive
/// samples; with each trajectory's neuron range (trajectories are not joined).
pub fn trajectory_graph(
    robot: &Robot,
    scene: &Scene,
    trajectories: usize,
) -> (Graph, Vec<std::ops::Range<usize>>) {
    let cfg = GenerateConfig {
        trajectories: Some(trajectories),
        ..GenerateConfig::default()
    };
    let (data, _) = generate(&cfg, robot, scene).expect("training data");
    let mut w = Vec::new();
    let mut e = Vec::new();
    let mut ranges = Vec::new();
    for t in 0..data.n_trajectories() {
        let base = (w.len() / 6) as u32;
        let len = data.trajectory_len(t) as u32;
        w.extend_from_slice(data.trajectory(t));
        e.extend((1..len).map(|k| [base + k - 1, base + k]));
        ranges.push(base as usize..(base + len) as usize);
    }
    // Trajectories share start and end poses: join samples closer than 0.05
    // rad so that the graph is connected as a learned one would be.
    let n = w.len() / 6;
    let d2 = |i: usize, j: usize| {
        (0..6)
            .map(|k| (w[i * 6 + k] - w[j * 6 + k]).powi(2))
            .sum::<f64>()
    };
    for i in 0..n {
        for j in i + 1..n {
            if d2(i, j) < 0.05f64.powi(2) && !e.contains(&[i as u32, j as u32]) {
                e.push([i as u32, j as u32]);
            }
        }
    }
    (Graph::new(6, w, e).unwrap(), ranges)
}

/// The production planner (whole-arm checks against `scene`, joint limits of
/// `robot`, 64 searches) on `g` written as a `.sonn` image; with the image.
pub fn scene_planner(
    robot: &Robot,
    scene: &Scene,
    g: &Graph,
    snap: f32,
) -> (Vec<u8>, Planner<SceneCheck>) {
    let (img, _) = build_image(g, &GraphMeta::default(), robot, &WriteOptions::default()).unwrap();
    let limits: Vec<[f32; 2]> = robot
        .limits()
        .iter()
        .map(|l| [l.lower as f32, l.upper as f32])
        .collect();
    let p = Planner::new(
        GraphFile::from_bytes(&img, Default::default()).unwrap(),
        SceneCheck::new(robot.clone(), scene.clone()),
        &limits,
        snap,
        64,
    )
    .unwrap();
    (img, p)
}

/// Counts `out`'s status and detail in `statuses`; true for `OK` (any other
/// status must carry no waypoints: never a partial path).
pub fn tally(
    statuses: &mut std::collections::BTreeMap<String, usize>,
    out: &sonnplan_ipc::PlanResponse,
) -> bool {
    *statuses
        .entry(format!("{:?}/{}", out.status(), out.detail))
        .or_insert(0) += 1;
    if out.status() != sonnplan_ipc::Status::Ok {
        assert_eq!(out.n_waypoints, 0);
        return false;
    }
    true
}
