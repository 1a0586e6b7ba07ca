//! Smoothing and timing on the demo graph, cross-barrier pairs from the
//! training data (first sample of one trajectory → last of the next):
//! length ratio smoothed / raw, an independent dense whole-arm re-check of
//! every smoothed path, timed durations and a 1 kHz limit check.
//!
//! usage: cargo run --release --example smooth_study -- [DIR (out/demo)] [PAIRS (200)]

use std::path::PathBuf;
use std::time::{Duration, Instant};

use sonnplan::graph::GraphFile;
use sonnplan::plan::smooth::{smooth, SegmentCheck};
use sonnplan::plan::timing::{time_path, Limits};
use sonnplan::robot::Robot;
use sonnplan::scene::{ConfigCheck, Scene};
use sonnplan::service::bench::pairs_from_csv;
use sonnplan::service::file_planner::FilePlanner;
use sonnplan::service::Planner;
use sonnplan_ipc::trajectory::{path_length, Trajectory};
use sonnplan_ipc::{PlanRequest, PlanResponse, Status, MAX_DOF};

struct Sweep<'a>(&'a Robot, &'a Scene);

fn f64s(q: &[f32]) -> Vec<f64> {
    q.iter().map(|&x| x as f64).collect()
}

impl SegmentCheck for Sweep<'_> {
    fn segment_free(&mut self, a: &[f32], b: &[f32]) -> bool {
        self.1
            .segment_free(self.0, &f64s(a), &f64s(b), 0.005)
            .is_ok()
    }
    fn config_free(&mut self, q: &[f32]) -> bool {
        !self.1.check(self.0, &f64s(q)).is_colliding()
    }
}

fn dense_free(r: &Robot, s: &Scene, rows: &[[f32; MAX_DOF]]) -> bool {
    rows.windows(2).all(|w| {
        let (a, b) = (f64s(&w[0][..6]), f64s(&w[1][..6]));
        let n = (r.max_point_displacement(&a, &b) / 0.001).ceil().max(1.0) as usize;
        (0..=n).all(|i| {
            let t = i as f64 / n as f64;
            let q: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x + t * (y - x)).collect();
            !matches!(s.check(r, &q), ConfigCheck::Colliding { .. })
        })
    })
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let dir = PathBuf::from(a.first().map(String::as_str).unwrap_or("out/demo"));
    let count: usize = a.get(1).map(|s| s.parse()).transpose()?.unwrap_or(200);
    let robot = Robot::ur3();
    let scene = Scene::table_and_barrier();
    let limits = Limits::from_robot(&robot)?;
    let file = GraphFile::open(dir.join("graph.sonn"))?;
    let lim: Vec<[f32; 2]> = robot
        .limits()
        .iter()
        .map(|l| [l.lower as f32, l.upper as f32])
        .collect();
    let mut planner = FilePlanner::new(file, Some(scene.clone()), &lim, 0.6, 64)?;
    let pairs = pairs_from_csv(&dir.join("data.csv"), 6)?;
    let mut out = Box::<PlanResponse>::default();
    let (mut ratios, mut durations, mut micros) = (vec![], vec![], vec![]);
    let (mut colliding, mut unfinished, mut over) = (0, 0, 0);
    let (mut checks, mut probed, mut rows_raw, mut rows_out) = (vec![], vec![], vec![], vec![]);
    for p in pairs.iter().take(count) {
        *out = PlanResponse::default();
        let req = PlanRequest::new(1, &p.start[..6], &p.goal[..6], 1_000_000);
        planner.plan(&req, Instant::now(), &mut out);
        if out.status() != Status::Ok {
            continue;
        }
        let n = out.n_waypoints as usize;
        let raw = path_length(&out.waypoints[..n], 6);
        let t0 = Instant::now();
        let sm = smooth(
            &mut out.waypoints,
            n,
            6,
            t0 + Duration::from_secs(10),
            &mut Sweep(&robot, &scene),
        );
        micros.push(t0.elapsed().as_secs_f64() * 1e6);
        unfinished += usize::from(!sm.finished);
        checks.push(sm.checks as f64);
        probed.push(sm.probed_out as f64);
        rows_raw.push(n as f64);
        rows_out.push(sm.n as f64);
        let rows = &out.waypoints[..sm.n];
        ratios.push(path_length(rows, 6) / raw);
        if !dense_free(&robot, &scene, rows) {
            colliding += 1;
        }
        let mut times = [0f32; 256];
        let d = time_path(rows, &limits, &mut times);
        durations.push(d);
        let tr = Trajectory::new(rows, &times, 6)?;
        let steps = (d * 1000.0).ceil() as usize;
        for k in 0..=steps {
            let s = tr.sample((k as f64 * 1e-3).min(d));
            for j in 0..6 {
                if s.qd[j].abs() > limits.velocity()[j] || s.qdd[j].abs() > limits.acceleration()[j]
                {
                    over += 1;
                }
            }
        }
    }
    let k = ratios.len();
    println!(
        "{k} OK paths: length ratio median {:.3} (p90 {:.3}), colliding after smoothing {colliding}, unfinished {unfinished}",
        median(&mut ratios.clone()),
        {
            let mut r = ratios.clone();
            r.sort_by(|a, b| a.partial_cmp(b).unwrap());
            r[k * 9 / 10]
        }
    );
    println!(
        "smoothing time (this example's dense scene check) median {:.0} µs; timed duration median {:.3} s; samples over a limit at 1 kHz: {over}",
        median(&mut micros),
        median(&mut durations)
    );
    println!(
        "median rows raw {} → smoothed {}; median sweep checks {}, candidates rejected by a probe {}",
        median(&mut rows_raw),
        median(&mut rows_out),
        median(&mut checks),
        median(&mut probed)
    );
    Ok(())
}
