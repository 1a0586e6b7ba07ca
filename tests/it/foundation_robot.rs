//! Robot model: FK against UR3.md's check value and an independent DH computation.

use nalgebra::{Matrix4, Vector3};
use rand::{Rng, SeedableRng};
use sonnplan::robot::Robot;

#[test]
fn tool0_at_zero_matches_check_value() {
    let r = Robot::ur3();
    let t = r.tool_pose(&[0.0; 6]);
    let p = t.translation.vector;
    let want = Vector3::new(0.4569, 0.19425, 0.06655);
    assert!((p - want).norm() < 1e-6, "tool0 at q=0 is {p}, want {want}");
    let q = t.rotation.quaternion().coords; // (x, y, z, w)
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let want_q = nalgebra::Vector4::new(0.0, h, h, 0.0);
    let d = (q - want_q).norm().min((q + want_q).norm());
    assert!(d < 1e-6, "quaternion {q} != ±{want_q}");
}

/// Standard DH link transform, written here independently of the library.
fn dh(theta: f64, d: f64, a: f64, alpha: f64) -> Matrix4<f64> {
    let (st, ct) = theta.sin_cos();
    let (sa, ca) = alpha.sin_cos();
    Matrix4::new(
        ct,
        -st * ca,
        st * sa,
        a * ct, //
        st,
        ct * ca,
        -ct * sa,
        a * st, //
        0.0,
        sa,
        ca,
        d, //
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

#[test]
fn fk_agrees_with_independent_dh() {
    use std::f64::consts::FRAC_PI_2;
    let d = [0.1519, 0.0, 0.0, 0.11235, 0.08535, 0.0819];
    let a = [0.0, -0.24365, -0.21325, 0.0, 0.0, 0.0];
    let alpha = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];
    // base_link -> base: rotation by pi about z (x and y change sign).
    let base = Matrix4::new(
        -1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
    );
    let r = Robot::ur3();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    for _ in 0..20 {
        let q: Vec<f64> = (0..6).map(|_| rng.random_range(-6.0..6.0)).collect();
        let mut t = base;
        for j in 0..6 {
            t *= dh(q[j], d[j], a[j], alpha[j]);
        }
        let got = r.tool_pose(&q).to_homogeneous();
        let dp = (got.fixed_view::<3, 1>(0, 3) - t.fixed_view::<3, 1>(0, 3)).norm();
        assert!(dp < 1e-6, "q={q:?}: position differs by {dp} m");
        let dr = (got.fixed_view::<3, 3>(0, 0) - t.fixed_view::<3, 3>(0, 0)).norm();
        assert!(dr < 1e-6, "q={q:?}: orientation differs by {dr}");
    }
}

#[test]
fn link_frames_start_at_base_and_end_at_tool0() {
    let r = Robot::ur3();
    let q = [0.4, -1.2, 1.0, -0.5, 0.3, 0.1];
    let f = r.link_frames(&q);
    assert_eq!(f.len(), r.link_names().len());
    assert_eq!(r.link_names()[0], "base_link");
    assert!(f[0].translation.vector.norm() < 1e-12);
    assert_eq!(*f.last().unwrap(), r.tool_pose(&q));
    let from_name = r.frame_pose(&q, "tool0").unwrap();
    assert_eq!(from_name, r.tool_pose(&q));
}

#[test]
fn ik_round_trip_tool_down_grid() {
    let r = Robot::ur3();
    let reference = [0.5, -1.3, 1.6, -1.9, -1.57, 0.0];
    for x in [0.15, 0.25, 0.35] {
        for y in [0.1, 0.2, -0.2] {
            let pose = sonnplan::robot::ik::tool_down_pose([x, y, 0.08], 0.0);
            let q = r.ik_nearest(&pose, &reference).expect("reachable pose");
            let back = r.tool_pose(&q);
            assert!((back.translation.vector - pose.translation.vector).norm() < 1e-6);
            assert!(back.rotation.angle_to(&pose.rotation) < 1e-6);
            r.check_limits(&q).unwrap();
        }
    }
}

#[test]
fn from_urdf_file_reads_the_shipped_file() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/ur3.urdf");
    let r = Robot::from_urdf_file(&path, "tool0").unwrap();
    assert_eq!(r.dof(), 6);
    let e = Robot::from_urdf_file(std::path::Path::new("/nonexistent.urdf"), "tool0");
    assert!(e.is_err());
}
