//! Graphs and planners for tests: a graph of generated (collision-free) UR3
//! trajectories, the small dof-2 graphs of the service tests, and `.sonn`
//! files written from them.

use sonnplan::data::generate::{generate, GenerateConfig};
use std::path::{Path, PathBuf};

use sonnplan::graph::file::GraphMeta;
use sonnplan::graph::{Graph, GraphFile};
use sonnplan::plan::check::SceneCheck;
use sonnplan::plan::export::{build_image, write_graph, ToolFk, WriteOptions};
use sonnplan::plan::Planner;
use sonnplan::robot::Robot;
use sonnplan::scene::Scene;
use sonnplan_ipc::swap::version_file_name;

use super::graph_file::{synth_graph, TestArm};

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

/// [`trajectory_graph`] plus long edges that cut across the scene: each
/// trajectory's first sample joined straight to its own last sample and to
/// the next trajectory's last sample (start on one side of the barrier,
/// target on the other). Most of them pass through the barrier or the table;
/// a planner that trusted them would serve colliding paths. With the added
/// edges' endpoints.
pub fn scene_crossing_graph(
    robot: &Robot,
    scene: &Scene,
    trajectories: usize,
) -> (Graph, Vec<std::ops::Range<usize>>, Vec<[u32; 2]>) {
    let (g, ranges) = trajectory_graph(robot, scene, trajectories);
    let mut added = Vec::new();
    for (k, r) in ranges.iter().enumerate() {
        let next = &ranges[(k + 1) % ranges.len()];
        added.push([r.start as u32, (r.end - 1) as u32]);
        added.push([r.start as u32, (next.end - 1) as u32]);
    }
    let mut edges = g.edges().to_vec();
    edges.extend(added.iter().copied());
    let w: Vec<f64> = (0..g.n_neurons())
        .flat_map(|i| g.weight(i).to_vec())
        .collect();
    (Graph::new(6, w, edges).unwrap(), ranges, added)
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

/// The status test graph (dof 2):
/// - a chain of 300 neurons (0,0) → (2.99,0), step 0.01 (OK, PATH_TOO_LONG,
///   IN_COLLISION with a joint box across x = 1.0);
/// - an isolated neuron at (0,2) (NO_PATH);
/// - a 100 × 100 grid in [3,4) × [3,4) (makes nearest-neuron search take
///   several µs, so a 1 µs deadline expires: DEADLINE_EXCEEDED).
pub fn status_graph() -> Graph {
    let mut w = Vec::new();
    let mut e = Vec::new();
    for i in 0..300 {
        w.extend([i as f64 * 0.01, 0.0]);
        if i > 0 {
            e.push([i - 1, i]);
        }
    }
    w.extend([0.0, 2.0]);
    let base = 301u32;
    for r in 0..100u32 {
        for c in 0..100u32 {
            w.extend([3.0 + c as f64 * 0.01, 3.0 + r as f64 * 0.01]);
            let i = base + r * 100 + c;
            if c > 0 {
                e.push([i - 1, i]);
            }
            if r > 0 {
                e.push([i - 100, i]);
            }
        }
    }
    Graph::new(2, w, e).unwrap()
}

/// The UR3 pointing straight up (clear of the table).
pub const UPRIGHT: [f64; 6] = [
    0.0,
    -std::f64::consts::FRAC_PI_2,
    0.0,
    -std::f64::consts::FRAC_PI_2,
    0.0,
    0.0,
];

/// The tool tip of the UR3 at `q` (m, base frame): the end of its last capsule.
pub fn tool_tip(robot: &Robot, q: &[f64]) -> [f32; 3] {
    robot.capsules(q).last().unwrap().b.map(|v| v as f32)
}

/// A small `.sonn` graph near the UR3's upright pose (clear of the table),
/// written with the UR3's tool-sweep bounds.
pub fn write_sonn(path: &Path, n: usize) -> Graph {
    let g = sonnplan::client::bench::synthetic_graph(n, 6, 8, -0.4, 0.4, 3);
    let w: Vec<f64> = g
        .weights()
        .iter()
        .enumerate()
        .map(|(i, x)| x + UPRIGHT[i % 6])
        .collect();
    let g = Graph::new(6, w, g.edges().to_vec()).unwrap();
    let meta = GraphMeta {
        model_kind: "synthetic".into(),
        graph_version: 42,
        ..Default::default()
    };
    write_graph(path, &g, &meta, &Robot::ur3(), &WriteOptions::default()).unwrap();
    g
}

/// A planar two-link arm (links 0.3 m, 0.2 m) as the writer's tool FK.
pub struct Arm2;

impl ToolFk for Arm2 {
    fn dof(&self) -> usize {
        2
    }
    fn tool_ball(&self, q: &[f64]) -> ([f64; 3], f64) {
        let (a, b) = (q[0], q[0] + q[1]);
        (
            [
                0.3 * a.cos() + 0.2 * b.cos(),
                0.3 * a.sin() + 0.2 * b.sin(),
                0.1,
            ],
            0.03,
        )
    }
    fn max_point_displacement(&self, qa: &[f64], qb: &[f64]) -> f64 {
        // Joint 0 moves every point by at most 0.5 m/rad, joint 1 by 0.2 m/rad.
        0.5 * (qa[0] - qb[0]).abs() + 0.2 * (qa[1] - qb[1]).abs()
    }
}

/// A dof-2 test graph: a chain of `chain` neurons (0,0) → (0.01·(chain-1), 0)
/// plus `extra` isolated neurons at y = 1 (so versions differ in size).
pub fn chain_graph(chain: usize, extra: usize) -> Graph {
    let mut w = Vec::new();
    let mut e = Vec::new();
    for i in 0..chain {
        w.extend([i as f64 * 0.01, 0.0]);
        if i > 0 {
            e.push([i as u32 - 1, i as u32]);
        }
    }
    for k in 0..extra {
        w.extend([k as f64 * 0.01, 1.0]);
    }
    Graph::new(2, w, e).unwrap()
}

/// Writes `g` as version `v` into `dir` (atomically, as a trainer does).
pub fn write_version(dir: &Path, g: &Graph, v: u64) -> PathBuf {
    let p = dir.join(version_file_name(v));
    let meta = GraphMeta {
        model_kind: "test".into(),
        graph_version: v,
        ..GraphMeta::default()
    };
    write_graph(&p, g, &meta, &Arm2, &WriteOptions::default()).unwrap();
    p
}

/// A `.sonn` image of [`synth_graph`]`(n, 2, seed)` for the test arm, as a
/// GNG with empty JSON metadata.
pub fn synth_image(n: usize, seed: u64) -> Vec<u8> {
    let meta = GraphMeta {
        model_kind: "gng".into(),
        meta_json: Some("{}".into()),
        ..GraphMeta::default()
    };
    build_image(
        &synth_graph(n, 2, seed),
        &meta,
        &TestArm,
        &WriteOptions::default(),
    )
    .unwrap()
    .0
}
