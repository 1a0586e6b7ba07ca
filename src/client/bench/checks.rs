//! `sonnplan bench --checks`: the collision checker on its own, no service.
//! On the default robot and scene with 0, 1 and 8 random request boxes (the
//! region `--obstacles` draws from, [`super::barrier_region`]), the same
//! random states and 0.3-rad straight motions go through the vectorized
//! checker of the request path ([`SimdChecker`]) and through the capsule
//! reference check it replaced ([`crate::scene::sweep`]), each call timed on
//! its own.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use serde::Serialize;
use sonnplan_ipc::{Obstacle, MAX_OBSTACLES};

use super::report::Percentiles;
use crate::plan::check::MIN_INFLATE_M;
use crate::robot::Robot;
use crate::scene::obstacle_spec::random_boxes;
use crate::scene::obstacles::RequestObstacles;
use crate::scene::simd::SimdChecker;
use crate::scene::sweep::{self, SceneWithRequest, Sweep};
use crate::scene::Scene;

/// Length of every benchmarked motion (rad, Euclidean in joint space).
pub const MOTION_RAD: f64 = 0.3;
/// Request box counts measured.
pub const BOX_COUNTS: [usize; 3] = [0, 1, 8];

/// p50 and p99 of one checker (ns).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct P50P99 {
    /// Median.
    pub p50: f64,
    /// 99th percentile.
    pub p99: f64,
}

/// Both checkers on the same calls.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Compared {
    /// The vectorized checker.
    pub simd: P50P99,
    /// The capsule checker it replaced.
    pub scalar: P50P99,
    /// `scalar.p50 / simd.p50`.
    pub ratio_p50: f64,
    /// `scalar.p99 / simd.p99`.
    pub ratio_p99: f64,
}

/// One box count.
#[derive(Debug, Clone, Serialize)]
pub struct ChecksRun {
    /// Random request boxes.
    pub boxes: usize,
    /// Motions (and states) checked by each checker.
    pub motions: usize,
    /// A state check.
    pub state_check_ns: Compared,
    /// A 0.3-rad straight motion check.
    pub motion_check_ns: Compared,
    /// Motions each checker found free (the vectorized one may refuse more:
    /// its spheres reach a few millimetres beyond the capsules).
    pub free: FreeCounts,
}

/// Motions found free.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct FreeCounts {
    /// By the vectorized checker.
    pub simd: usize,
    /// By the capsule checker.
    pub scalar: usize,
}

/// The whole report.
#[derive(Debug, Clone, Serialize)]
pub struct ChecksReport {
    /// SIMD lanes of this CPU (8 with AVX2+FMA, 1 for the scalar fallback).
    pub lanes: usize,
    /// Per box count.
    pub runs: Vec<ChecksRun>,
}

impl ChecksReport {
    /// A few lines for a terminal.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "collision checks, {} SIMD lanes (times per call, ns; capsule = the scalar checker replaced)\n",
            self.lanes
        );
        for r in &self.runs {
            let line = |what: &str, p: &Compared| {
                format!(
                    "  {:>7}: simd p50 {:>7.0} p99 {:>7.0} | capsule p50 {:>8.0} p99 {:>8.0} | {:.1}× / {:.1}×\n",
                    what, p.simd.p50, p.simd.p99, p.scalar.p50, p.scalar.p99, p.ratio_p50, p.ratio_p99
                )
            };
            s += &format!(
                "{} boxes, {} motions of {MOTION_RAD} rad (free: simd {}, capsule {})\n",
                r.boxes, r.motions, r.free.simd, r.free.scalar
            );
            s += &line("state", &r.state_check_ns);
            s += &line("motion", &r.motion_check_ns);
        }
        s
    }
}

fn stats(mut ns: Vec<u64>) -> P50P99 {
    // `Percentiles` reports µs.
    let p = Percentiles::from_ns(&mut ns);
    P50P99 {
        p50: p.p50 * 1e3,
        p99: p.p99 * 1e3,
    }
}

fn compared(simd: Vec<u64>, scalar: Vec<u64>) -> Compared {
    let (simd, scalar) = (stats(simd), stats(scalar));
    Compared {
        ratio_p50: scalar.p50 / simd.p50,
        ratio_p99: scalar.p99 / simd.p99,
        simd,
        scalar,
    }
}

/// Random arm states in front of the robot, over and around the barrier,
/// and a 0.3-rad motion from each (seeded).
pub fn motions(n: usize, seed: u64) -> Vec<(Vec<f64>, Vec<f64>)> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let centre = [0.0, -1.3, 1.3, -1.6, -1.57, 0.0];
    (0..n)
        .map(|_| {
            let qa: Vec<f64> = centre
                .iter()
                .map(|c| c + rng.random_range(-0.8..0.8))
                .collect();
            let dir: Vec<f64> = (0..qa.len()).map(|_| rng.random_range(-1.0..1.0)).collect();
            let norm = dir.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-9);
            let qb = qa
                .iter()
                .zip(&dir)
                .map(|(a, d)| a + MOTION_RAD * d / norm)
                .collect();
            (qa, qb)
        })
        .collect()
}

/// Runs both checkers on `n` motions per box count (seeded by `seed`).
pub fn run(n: usize, seed: u64) -> ChecksReport {
    let robot = Robot::ur3();
    let scene = Scene::table_and_barrier();
    let mask = scene.pair_mask(&robot);
    let mut simd = SimdChecker::new(&robot, &scene).expect("the default robot and scene fit");
    let lanes = simd.lanes();
    let list = motions(n, seed);
    let (lo, hi) = super::barrier_region(&scene);
    let how = Sweep {
        margin: MIN_INFLATE_M,
        clearance: 0.0,
        pairs: None,
    };
    let runs = BOX_COUNTS
        .iter()
        .map(|&k| {
            let boxes = random_boxes(k, seed.wrapping_add(k as u64), lo, hi);
            let mut wire = [Obstacle::default(); MAX_OBSTACLES];
            wire[..k].copy_from_slice(&boxes);
            let req = RequestObstacles::from_wire(&wire, k as u32).expect("valid boxes");
            simd.set_request(&req);
            let set = SceneWithRequest {
                scene: &scene,
                mask: &mask,
                req: &req,
            };
            let t = |f: &mut dyn FnMut() -> bool| {
                let t0 = Instant::now();
                let free = f();
                (t0.elapsed().as_nanos() as u64, free)
            };
            let (mut ss, mut sc, mut ms, mut mc) = (vec![], vec![], vec![], vec![]);
            let mut free = FreeCounts { simd: 0, scalar: 0 };
            for (qa, qb) in &list {
                ss.push(t(&mut || simd.state_free(qa).is_ok()).0);
                sc.push(t(&mut || sweep::state_collides(&robot, &set, qa).is_none()).0);
                let (ns, ok) = t(&mut || simd.motion_free(qa, qb, how).is_ok());
                ms.push(ns);
                free.simd += ok as usize;
                let (ns, ok) = t(&mut || sweep::sweep(&robot, &set, qa, qb, how).is_ok());
                mc.push(ns);
                free.scalar += ok as usize;
            }
            ChecksRun {
                boxes: k,
                motions: list.len(),
                state_check_ns: compared(ss, sc),
                motion_check_ns: compared(ms, mc),
                free,
            }
        })
        .collect();
    ChecksReport { lanes, runs }
}
