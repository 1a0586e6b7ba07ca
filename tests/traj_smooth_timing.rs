//! Smoothing against the real scene and timing against the joint limits.
//!
//! Smoothing uses the conservative sweep check (`Scene::segment_free`, the
//! inflated-capsule bound) as its segment check; the result is re-checked by
//! a different code path: FK + parry distance queries (`Scene::check`) at
//! every configuration 1 mm of capsule motion apart.

use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use sonnplan::plan::smooth::{smooth, SegmentCheck};
use sonnplan::plan::timing::{time_path, Limits};
use sonnplan::robot::{ik::tool_down_pose, Robot};
use sonnplan::scene::Scene;
use sonnplan_ipc::trajectory::{path_length, Trajectory};
use sonnplan_ipc::{MAX_DOF, MAX_WAYPOINTS};

const REF: [f64; 6] = [0.5, -1.3, 1.6, -1.9, -1.57, 0.0];
const MARGIN: f64 = 0.005;

fn f64s(q: &[f32]) -> Vec<f64> {
    q.iter().map(|&x| x as f64).collect()
}

fn sweep_free(r: &Robot, s: &Scene, a: &[f32], b: &[f32]) -> bool {
    s.segment_free(r, &f64s(a), &f64s(b), MARGIN).is_ok()
}

/// The conservative sweep check, with configuration probes.
struct Sweep<'a>(&'a Robot, &'a Scene);

impl SegmentCheck for Sweep<'_> {
    fn segment_free(&mut self, a: &[f32], b: &[f32]) -> bool {
        sweep_free(self.0, self.1, a, b)
    }
    fn config_free(&mut self, q: &[f32]) -> bool {
        !self.1.check(self.0, &f64s(q)).is_colliding()
    }
}

/// A zig-zag joint path from one side of the barrier to the other, over it:
/// tool-down poses along up–across–down with joint noise, every segment free.
fn raw_path(r: &Robot, s: &Scene, seed: u64) -> Vec<[f32; MAX_DOF]> {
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
        let ok = |c: &[f32; MAX_DOF]| {
            !s.check(r, &f64s(&c[..6])).is_colliding()
                && last.is_none_or(|l| sweep_free(r, s, &l[..6], &c[..6]))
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

/// Independent dense re-check: no penetration at any configuration along the
/// path, sampled so that no capsule point moves more than 1 mm between samples.
fn densely_free(r: &Robot, s: &Scene, rows: &[[f32; MAX_DOF]]) -> Result<(), String> {
    for (k, w) in rows.windows(2).enumerate() {
        let (a, b) = (f64s(&w[0][..6]), f64s(&w[1][..6]));
        let n = (r.max_point_displacement(&a, &b) / 0.001).ceil().max(1.0) as usize;
        for i in 0..=n {
            let t = i as f64 / n as f64;
            let q: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x + t * (y - x)).collect();
            if let c @ sonnplan::scene::ConfigCheck::Colliding { .. } = s.check(r, &q) {
                return Err(format!("segment {k} at {t:.3}: {c:?}"));
            }
        }
    }
    Ok(())
}

#[test]
fn smoothing_shortens_never_lengthens_and_never_collides() {
    let (r, s) = (Robot::ur3(), Scene::table_and_barrier());
    let mut ratios = vec![];
    let mut probed = 0;
    for seed in 0..6 {
        let raw = raw_path(&r, &s, seed);
        let n = raw.len();
        let mut rows = [[0f32; MAX_DOF]; MAX_WAYPOINTS];
        rows[..n].copy_from_slice(&raw);
        let until = Instant::now() + Duration::from_secs(60);
        let out = smooth(&mut rows, n, 6, until, &mut Sweep(&r, &s));
        assert!(out.finished && out.n >= 2);
        let smoothed = &rows[..out.n];
        assert_eq!(smoothed[0], raw[0]);
        assert_eq!(smoothed[out.n - 1], raw[n - 1]);
        let (l0, l1) = (path_length(&raw, 6), path_length(smoothed, 6));
        assert!(l1 <= l0 * (1.0 + 1e-6), "seed {seed}: {l1} > {l0}");
        // Through the barrier is not free, so a corner must remain.
        assert!(
            out.n >= 3,
            "seed {seed}: shortcut straight through the barrier"
        );
        densely_free(&r, &s, smoothed).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        // Deterministic: the same input gives the same output.
        let mut again = [[0f32; MAX_DOF]; MAX_WAYPOINTS];
        again[..n].copy_from_slice(&raw);
        let out2 = smooth(&mut again, n, 6, until, &mut Sweep(&r, &s));
        assert_eq!(out, out2);
        assert_eq!(&again[..out2.n], smoothed);
        ratios.push(l1 / l0);
        probed += out.probed_out;
    }
    assert!(probed > 0, "the probes never rejected a candidate");
    // The zig-zag noise is worth removing: every path gets clearly shorter.
    assert!(ratios.iter().all(|&x| x < 0.9), "{ratios:?}");
}

#[test]
fn the_raw_path_recheck_catches_a_shortcut_through_the_barrier() {
    // The re-check itself must be able to fail: start → goal straight collides.
    let (r, s) = (Robot::ur3(), Scene::table_and_barrier());
    let raw = raw_path(&r, &s, 1);
    assert!(densely_free(&r, &s, &raw).is_ok());
    assert!(densely_free(&r, &s, &[raw[0], *raw.last().unwrap()]).is_err());
}

fn check_limits(rows: &[[f32; MAX_DOF]], lim: &Limits, times: &[f32]) -> (f64, f64, f64) {
    let dof = lim.dof();
    let tr = Trajectory::new(rows, times, dof).unwrap();
    let (mut pv, mut pa) = (0.0f64, 0.0f64);
    let steps = (tr.duration() * 1000.0).ceil() as usize;
    let mut prev = tr.sample(0.0);
    for k in 0..=steps {
        let t = (k as f64 * 1e-3).min(tr.duration());
        let st = tr.sample(t);
        for j in 0..dof {
            let (v, a) = (st.qd[j].abs(), st.qdd[j].abs());
            assert!(v <= lim.velocity()[j], "t {t} joint {j}: |v| {v}");
            assert!(a <= lim.acceleration()[j], "t {t} joint {j}: |a| {a}");
            pv = pv.max(v / lim.velocity()[j]);
            pa = pa.max(a / lim.acceleration()[j]);
            if let Some(jk) = lim.jerk() {
                // Jerk from consecutive samples (1 ms apart) stays within the limit.
                let jerk = (st.qdd[j] - prev.qdd[j]).abs() / 1e-3;
                assert!(jerk <= jk[j] * (1.0 + 1e-6), "t {t} joint {j}: jerk {jerk}");
            }
        }
        prev = st;
    }
    (pv, pa, tr.duration())
}

#[test]
fn timing_respects_the_limits_on_random_paths_at_1_khz() {
    let robot = Robot::ur3();
    let lim = Limits::from_robot(&robot).unwrap();
    let jerky = Limits::new(lim.velocity(), lim.acceleration(), Some(&[40.0; 6])).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut best = (0.0f64, 0.0f64);
    for case in 0..40 {
        let n = rng.random_range(2..12);
        let mut rows = vec![[0f32; MAX_DOF]; n];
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
        for l in [&lim, &jerky] {
            let mut times = vec![0f32; n];
            let d = time_path(&rows, l, &mut times);
            assert_eq!(times[0], 0.0);
            assert_eq!(d, times[n - 1] as f64);
            assert!(times.windows(2).all(|w| w[1] >= w[0]));
            let (pv, pa, _) = check_limits(&rows, l, &times);
            best = (best.0.max(pv), best.1.max(pa));
        }
    }
    // Not trivially slow: the binding limit is (nearly) reached.
    assert!(best.0 > 0.99 && best.1 > 0.99, "{best:?}");
}
