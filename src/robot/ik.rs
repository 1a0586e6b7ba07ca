//! Analytic inverse kinematics of UR-type arms (up to 8 branches).
//!
//! The closed form follows Hawkins, "Analytic Inverse Kinematics for the Universal
//! Robots UR-5/UR-10 Arms" (2013), with the UR3's DH parameters from UR3.md. The DH
//! chain is expressed in the URDF's `base` frame (base_link rotated by π about z), and
//! its last frame may differ from the URDF tip by a constant transform: both are
//! measured once from the robot's own FK at q = 0, so the IK stays consistent with the
//! URDF. Every solution is verified by an FK round trip on the URDF chain and dropped
//! if it misses the pose by more than 1e-6 m / 1e-6 rad, so a non-UR URDF gets no
//! (wrong) answers, only `None`.

use super::Robot;
use nalgebra::{Isometry3, Matrix4, UnitQuaternion, Vector3};
use std::f64::consts::{PI, TAU};

/// UR DH parameters (m); α = [π/2, 0, 0, π/2, −π/2, 0].
#[derive(Debug, Clone, Copy)]
pub struct UrDh {
    /// Base to shoulder height.
    pub d1: f64,
    /// Upper arm length (negative in the UR convention).
    pub a2: f64,
    /// Forearm length (negative).
    pub a3: f64,
    /// Wrist 1 offset.
    pub d4: f64,
    /// Wrist 2 offset.
    pub d5: f64,
    /// Wrist 3 (flange) offset.
    pub d6: f64,
}

impl UrDh {
    /// The UR3 (UR3.md).
    pub const UR3: UrDh = UrDh {
        d1: 0.1519,
        a2: -0.24365,
        a3: -0.21325,
        d4: 0.11235,
        d5: 0.08535,
        d6: 0.0819,
    };

    fn params(&self) -> [(f64, f64, f64); 6] {
        // (d, a, alpha) per joint.
        [
            (self.d1, 0.0, PI / 2.0),
            (0.0, self.a2, 0.0),
            (0.0, self.a3, 0.0),
            (self.d4, 0.0, PI / 2.0),
            (self.d5, 0.0, -PI / 2.0),
            (self.d6, 0.0, 0.0),
        ]
    }

    /// The DH link transform `Rz(θ) Tz(d) Tx(a) Rx(α)`.
    pub fn link(theta: f64, d: f64, a: f64, alpha: f64) -> Matrix4<f64> {
        let (st, ct) = theta.sin_cos();
        let (sa, ca) = alpha.sin_cos();
        Matrix4::new(
            ct,
            -st * ca,
            st * sa,
            a * ct,
            st,
            ct * ca,
            -ct * sa,
            a * st,
            0.0,
            sa,
            ca,
            d,
            0.0,
            0.0,
            0.0,
            1.0,
        )
    }

    /// DH forward kinematics: flange pose in the DH base frame.
    pub fn fk(&self, q: &[f64]) -> Matrix4<f64> {
        self.params()
            .iter()
            .zip(q)
            .fold(Matrix4::identity(), |t, ((d, a, al), th)| {
                t * Self::link(*th, *d, *a, *al)
            })
    }

    /// All (up to 8) raw solutions for a flange pose `t06` in the DH base frame.
    pub fn solve(&self, t06: &Matrix4<f64>, q6_free: f64) -> Vec<[f64; 6]> {
        let UrDh {
            d1: _,
            a2,
            a3,
            d4,
            d6,
            ..
        } = *self;
        let p = [t06[(0, 3)], t06[(1, 3)], t06[(2, 3)]];
        let z = [t06[(0, 2)], t06[(1, 2)], t06[(2, 2)]];
        let p05 = [p[0] - d6 * z[0], p[1] - d6 * z[1]];
        let r05 = (p05[0] * p05[0] + p05[1] * p05[1]).sqrt();
        if r05 < d4.abs() {
            return Vec::new();
        }
        let psi = p05[1].atan2(p05[0]);
        let phi = (d4 / r05).clamp(-1.0, 1.0).acos();
        let Some(t60) = t06.try_inverse() else {
            return Vec::new();
        };
        let prm = self.params();
        let mut out = Vec::new();
        for s1 in [1.0, -1.0] {
            let th1 = psi + s1 * phi + PI / 2.0;
            let (sn1, cs1) = th1.sin_cos();
            let c5 = (p[0] * sn1 - p[1] * cs1 - d4) / d6;
            if c5.abs() > 1.0 + 1e-9 {
                continue;
            }
            let c5 = c5.clamp(-1.0, 1.0);
            for s5 in [1.0, -1.0] {
                let th5 = s5 * c5.acos();
                let sn5 = th5.sin();
                let th6 = if sn5.abs() < 1e-9 {
                    q6_free // wrist singularity: θ6 is free, keep the caller's
                } else {
                    let y = (-t60[(1, 0)] * sn1 + t60[(1, 1)] * cs1) / sn5;
                    let x = (t60[(0, 0)] * sn1 - t60[(0, 1)] * cs1) / sn5;
                    y.atan2(x)
                };
                let t01 = Self::link(th1, prm[0].0, prm[0].1, prm[0].2);
                let t45 = Self::link(th5, prm[4].0, prm[4].1, prm[4].2);
                let t56 = Self::link(th6, prm[5].0, prm[5].1, prm[5].2);
                let (Some(i01), Some(i45), Some(i56)) =
                    (t01.try_inverse(), t45.try_inverse(), t56.try_inverse())
                else {
                    continue;
                };
                let t14 = i01 * t06 * i56 * i45;
                // Joints 2 and 3 turn about axes parallel to z1: a planar 2-link arm in
                // frame 1's x-y plane (d4 is the offset along z1).
                let (px, py) = (t14[(0, 3)], t14[(1, 3)]);
                let rxz = (px * px + py * py).sqrt();
                let c3 = (rxz * rxz - a2 * a2 - a3 * a3) / (2.0 * a2 * a3);
                if c3.abs() > 1.0 + 1e-9 || rxz < 1e-12 {
                    continue;
                }
                let c3 = c3.clamp(-1.0, 1.0);
                for s3 in [1.0, -1.0] {
                    let th3 = s3 * c3.acos();
                    let th2 = py.atan2(px) - (a3 * th3.sin()).atan2(a2 + a3 * th3.cos());
                    let t12 = Self::link(th2, prm[1].0, prm[1].1, prm[1].2);
                    let t23 = Self::link(th3, prm[2].0, prm[2].1, prm[2].2);
                    let Some(i13) = (t12 * t23).try_inverse() else {
                        continue;
                    };
                    let t34 = i13 * t14;
                    let th4 = t34[(1, 0)].atan2(t34[(0, 0)]);
                    out.push([th1, th2, th3, th4, th5, th6]);
                }
            }
        }
        out
    }
}

fn iso_to_mat(t: &Isometry3<f64>) -> Matrix4<f64> {
    t.to_homogeneous()
}

/// Puts `v` at the 2π-equivalent value inside `[lo, hi]` closest to `reference`, if any.
fn wrap_near(v: f64, reference: f64, lo: f64, hi: f64) -> Option<f64> {
    let base = v + ((reference - v) / TAU).round() * TAU;
    [base, base - TAU, base + TAU]
        .into_iter()
        .filter(|c| *c >= lo && *c <= hi)
        .min_by(|a, b| (a - reference).abs().total_cmp(&(b - reference).abs()))
}

impl Robot {
    /// The constant corrections between the DH chain and the URDF chain:
    /// `tool_pose(q) = pre · DH(q) · post`, with `pre` = pose of the URDF `base` frame
    /// (Rz(π) if the URDF has no `base`) and `post` measured at q = 0.
    fn dh_frames(&self) -> (Isometry3<f64>, Matrix4<f64>, Matrix4<f64>) {
        let pre = self
            .frame_pose(&[0.0; 6][..self.dof().min(6)], "base")
            .unwrap_or_else(|_| {
                Isometry3::from_parts(
                    Default::default(),
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), PI),
                )
            });
        let dh0 = UrDh::UR3.fk(&[0.0; 6]);
        let pre_m = iso_to_mat(&pre);
        let tool0 = iso_to_mat(&self.tool_pose(&[0.0; 6]));
        let post = (pre_m * dh0)
            .try_inverse()
            .unwrap_or_else(Matrix4::identity)
            * tool0;
        (pre, pre_m, post)
    }

    /// All IK solutions (UR3 closed form) for a tip pose, each inside the joint limits
    /// at the 2π-equivalent nearest `reference` and verified by FK.
    /// Returns an empty list for unreachable poses or a robot that is not a 6-joint UR.
    pub fn ik_all(&self, pose: &Isometry3<f64>, reference: &[f64]) -> Vec<Vec<f64>> {
        if self.dof() != 6 || reference.len() != 6 {
            return Vec::new();
        }
        let (_, pre_m, post) = self.dh_frames();
        let (Some(ipre), Some(ipost)) = (pre_m.try_inverse(), post.try_inverse()) else {
            return Vec::new();
        };
        let t06 = ipre * iso_to_mat(pose) * ipost;
        let mut out = Vec::new();
        for raw in UrDh::UR3.solve(&t06, reference[5]) {
            let mut q = Vec::with_capacity(6);
            for (j, v) in raw.iter().enumerate() {
                let l = self.limits()[j];
                match wrap_near(*v, reference[j], l.lower, l.upper) {
                    Some(w) => q.push(w),
                    None => break,
                }
            }
            if q.len() != 6 {
                continue;
            }
            let got = self.tool_pose(&q);
            let dp = (got.translation.vector - pose.translation.vector).norm();
            let dr = got.rotation.angle_to(&pose.rotation);
            if dp < 1e-6 && dr < 1e-6 {
                out.push(q);
            }
        }
        out
    }

    /// The IK solution nearest `reference_q` (smallest Σ|Δq|): consecutive poses solved
    /// with the previous solution as reference give continuous joint paths.
    pub fn ik_nearest(&self, pose: &Isometry3<f64>, reference_q: &[f64]) -> Option<Vec<f64>> {
        self.ik_all(pose, reference_q).into_iter().min_by(|a, b| {
            let da: f64 = a.iter().zip(reference_q).map(|(x, y)| (x - y).abs()).sum();
            let db: f64 = b.iter().zip(reference_q).map(|(x, y)| (x - y).abs()).sum();
            da.total_cmp(&db)
        })
    }
}

/// A tool pose with the tool (tool0's z axis) pointing straight down at `position`;
/// `yaw` turns the tool about the vertical.
pub fn tool_down_pose(position: [f64; 3], yaw: f64) -> Isometry3<f64> {
    // Rx(π) points z down; then yaw about world z.
    let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI);
    Isometry3::from_parts(Vector3::from(position).into(), r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn round_trip_random_configurations() {
        let r = Robot::ur3();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut found = 0;
        for _ in 0..100 {
            let q: Vec<f64> = (0..6).map(|_| rng.random_range(-3.0..3.0)).collect();
            let pose = r.tool_pose(&q);
            let sols = r.ik_all(&pose, &q);
            assert!(!sols.is_empty(), "no IK for reachable q = {q:?}");
            let best = r.ik_nearest(&pose, &q).unwrap();
            let d: f64 = best
                .iter()
                .zip(&q)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            if d < 1e-6 {
                found += 1;
            }
            for s in sols {
                let p = r.tool_pose(&s);
                assert!((p.translation.vector - pose.translation.vector).norm() < 1e-6);
            }
        }
        // The original branch is recovered except at rare near-singular draws.
        assert!(
            found >= 95,
            "original branch recovered only {found}/100 times"
        );
    }

    #[test]
    fn tool_down_pose_is_reachable_and_points_down() {
        let r = Robot::ur3();
        let reference = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0];
        let q = r
            .ik_nearest(&tool_down_pose([0.3, 0.2, 0.1], 0.0), &reference)
            .expect("reachable");
        let z = r.tool_pose(&q).rotation * Vector3::z();
        assert!((z - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-6);
        assert!(r
            .ik_nearest(&tool_down_pose([2.0, 0.0, 0.1], 0.0), &reference)
            .is_none());
    }
}
