//! A timed trajectory run as a controller runs it: sampled at a fixed rate,
//! checked against the limits, at rest at its ends, and its executed curve
//! re-checked densely for collisions.

use sonnplan::plan::timing::Limits;
use sonnplan::scene::recheck::Clearance;
use sonnplan::scene::Scene;
use sonnplan_ipc::trajectory::Trajectory;

/// Samples `tr` at 1 kHz from 0 to its end; asserts every sample within the
/// velocity and acceleration limits; returns the peak shares of the limits.
pub fn check_limits_1khz(tr: &Trajectory, lim: &Limits) -> (f64, f64) {
    let (mut pv, mut pa) = (0.0f64, 0.0f64);
    let steps = (tr.duration() * 1000.0).ceil() as usize;
    for k in 0..=steps {
        let t = (k as f64 * 1e-3).min(tr.duration());
        let st = tr.sample(t);
        for j in 0..lim.dof() {
            let (v, a) = (st.qd[j].abs(), st.qdd[j].abs());
            assert!(v <= lim.velocity()[j], "t {t} joint {j}: |v| {v}");
            assert!(a <= lim.acceleration()[j], "t {t} joint {j}: |a| {a}");
            pv = pv.max(v / lim.velocity()[j]);
            pa = pa.max(a / lim.acceleration()[j]);
        }
    }
    (pv, pa)
}

/// Asserts that `tr` starts at `start` and ends at `goal` exactly, at rest.
pub fn assert_rest_at_ends(tr: &Trajectory, start: &[f32], goal: &[f32]) {
    for (at, q) in [(0.0, start), (tr.duration(), goal)] {
        let st = tr.sample(at);
        for (j, &qj) in q.iter().enumerate() {
            assert_eq!(st.q[j], qj as f64, "t {at} joint {j}");
            assert_eq!((st.qd[j], st.qdd[j]), (0.0, 0.0), "t {at} joint {j}");
        }
    }
    // And just inside both ends: still within a hair of them, hardly moving.
    let (a, b) = (tr.sample(1e-4), tr.sample(tr.duration() - 1e-4));
    for (j, (&s, &g)) in start.iter().zip(goal).enumerate() {
        assert!((a.q[j] - s as f64).abs() < 1e-6 && (b.q[j] - g as f64).abs() < 1e-6);
        assert!(a.qd[j].abs() < 1e-2 && b.qd[j].abs() < 1e-2, "joint {j}");
    }
}

/// The states the arm passes through, sampled at `hz`, both ends included.
pub fn executed_states(tr: &Trajectory, hz: f64) -> Vec<Vec<f64>> {
    let steps = (tr.duration() * hz).ceil() as usize;
    (0..=steps)
        .map(|k| {
            let s = tr.sample((k as f64 / hz).min(tr.duration()));
            s.q[..tr.dof()].to_vec()
        })
        .collect()
}

/// The executed curve's clearance from `scene`: its 1 kHz states re-checked
/// by the independent UR3 re-check ([`super::recheck::clearance`]: its own
/// DH kinematics and distances, ≤ 1 mrad per joint between checked states;
/// between 1 kHz samples the curve leaves their chord by under 1 µm at
/// these accelerations).
pub fn curve_clearance(scene: &Scene, tr: &Trajectory) -> Clearance {
    super::recheck::clearance(&[], Some(scene), &executed_states(tr, 1000.0))
}
