//! Forward kinematics of the sphere model ([`super::spheres`]) for a batch of
//! configurations at once, one configuration per `f32` SIMD lane (`pulp`:
//! 8 lanes with AVX2+FMA, 1 lane in the scalar fallback).
//!
//! # The chain, compiled
//! Every revolute joint is turned into a rotation about its frame's `z` axis:
//! with a constant rotation `M_j` that maps `z` onto joint `j`'s axis,
//! `Rot(a_j, q) = M_j·Rz(q)·M_jᵀ`, so the frame after joint `j`, times `M_j`,
//! is `J_j = J_{j−1}·C_j·Rz(q_j)` with one constant transform `C_j` (the
//! fixed origins since the previous joint, the two `M`s folded in). A sphere
//! centre is a constant point in the frame of the last joint that moves it.
//! Per joint that is one constant 3×4 product and one `Rz` (a sine and a
//! cosine per lane, [`sin_cos`]).
//!
//! # Accuracy
//! Everything runs in `f32`; [`F32_SLACK_M`] bounds the difference to the
//! `f64` chain for joint angles within ±4π (the test compares the two), and
//! the checker adds it to every radius.

use std::mem::MaybeUninit;

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use pulp::Simd;

use super::spheres::SphereModel;
use super::Robot;

/// Added to every tested radius for the `f32` arithmetic of the lane FK (m).
pub const F32_SLACK_M: f64 = 2e-5;

/// One lane vector of `S`.
pub type V<S> = <S as Simd>::f32s;

/// A sphere of the compiled model: its centre in the frame of `frame`
/// (0 = the fixed base, `j + 1` = after joint `j`) and its radius.
#[derive(Debug, Clone, Copy)]
pub struct LaneSphere {
    /// Frame index (0 = base, `j + 1` = after joint `j`).
    pub frame: usize,
    /// Centre in that frame (m).
    pub p: [f32; 3],
    /// Radius (m).
    pub r: f32,
}

/// The chain and sphere model compiled for lane FK.
#[derive(Debug, Clone)]
pub struct LaneArm {
    /// Per joint `C_j`: row-major rotation and translation.
    joints: Vec<([f32; 9], [f32; 3])>,
    /// Per capsule: its axis end points (as spheres of the capsule's radius).
    pub ends: Vec<[LaneSphere; 2]>,
    /// Covering spheres, capsule after capsule.
    pub cover: Vec<LaneSphere>,
    /// Per capsule: its range in `cover`.
    pub cover_range: Vec<(usize, usize)>,
}

/// Frames after each joint for every lane: `r[frame]` row-major, `t[frame]`.
/// Only the frames a check reads are written (by [`LaneArm::frames`]):
/// filling all [`MAX_FRAMES`] up front cost about a tenth of a state check.
pub struct Frames<S: Simd> {
    r: [MaybeUninit<[V<S>; 9]>; MAX_FRAMES],
    t: [MaybeUninit<[V<S>; 3]>; MAX_FRAMES],
    /// Frames `0..set` are written.
    set: usize,
}

impl<S: Simd> Frames<S> {
    /// Frame `i` (rotation rows, translation).
    ///
    /// # Panics
    /// If frame `i` was not written.
    #[inline(always)]
    fn get(&self, i: usize) -> (&[V<S>; 9], &[V<S>; 3]) {
        assert!(i < self.set, "frame {i} read before it was computed");
        // SAFETY: frames `0..set` were written (by `LaneArm::frames`).
        unsafe { (self.r[i].assume_init_ref(), self.t[i].assume_init_ref()) }
    }
}

/// Frames a [`LaneArm`] holds at most (the base and one per joint).
pub const MAX_FRAMES: usize = sonnplan_ipc::MAX_DOF + 1;

fn rot_to_z(axis: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::z(), axis).unwrap_or_else(|| {
        // Antiparallel: half a turn about x.
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    })
}

/// Below this, a constant of the compiled chain is the rounding residue of
/// an exact 0 (a URDF's `rpy` of ±π/2 gives cosines of 6e-17, which `f32`
/// keeps, where a residue next to ±1 rounds to ±1 by itself): snapped, so
/// that [`LaneArm::frames`] skips the term (half the multiplications of a
/// UR's chain). The change is below 1e-12 m per metre of the chain, far
/// under [`F32_SLACK_M`].
const SNAP: f64 = 1e-12;

fn snap(x: f64) -> f32 {
    if x.abs() < SNAP {
        0.0
    } else {
        x as f32
    }
}

fn f32_iso(t: &Isometry3<f64>) -> ([f32; 9], [f32; 3]) {
    let m = t.rotation.to_rotation_matrix();
    let m = m.matrix();
    let v = t.translation.vector;
    (
        std::array::from_fn(|k| snap(m[(k / 3, k % 3)])),
        [snap(v.x), snap(v.y), snap(v.z)],
    )
}

impl LaneArm {
    /// Compiles `robot`'s chain and `model` (from [`Robot::sphere_model`]).
    ///
    /// # Panics
    /// If the robot has more joints than [`sonnplan_ipc::MAX_DOF`].
    pub fn new(robot: &Robot, model: &SphereModel) -> LaneArm {
        assert!(robot.dof() <= sonnplan_ipc::MAX_DOF, "too many joints");
        // Per chain link: (frame index, constant offset from that frame).
        let mut link_at = Vec::with_capacity(robot.steps.len() + 1);
        link_at.push((0usize, Isometry3::identity()));
        let mut joints = Vec::new();
        let mut since = Isometry3::<f64>::identity(); // fixed origins since the last joint
        let mut m_prev = UnitQuaternion::<f64>::identity();
        for s in &robot.steps {
            since *= s.origin;
            match s.axis {
                Some(axis) => {
                    let m = rot_to_z(&axis);
                    let c = Isometry3::from_parts(Default::default(), m_prev.inverse())
                        * since
                        * Isometry3::from_parts(Default::default(), m);
                    joints.push(f32_iso(&c));
                    m_prev = m;
                    since = Isometry3::identity();
                    // The link after the joint: the new frame, undone by Mᵀ.
                    link_at.push((
                        joints.len(),
                        Isometry3::from_parts(Default::default(), m.inverse()),
                    ));
                }
                None => {
                    let (f, _) = *link_at.last().expect("root pushed");
                    let off = if f == 0 {
                        since
                    } else {
                        Isometry3::from_parts(Default::default(), m_prev.inverse()) * since
                    };
                    link_at.push((f, off));
                }
            }
        }
        let place = |link: usize, p: [f64; 3], r: f64| {
            let (frame, off) = &link_at[link];
            let q = off * Point3::from(p);
            LaneSphere {
                frame: *frame,
                p: [q.x as f32, q.y as f32, q.z as f32],
                r: r as f32,
            }
        };
        let mut cover = Vec::new();
        let mut cover_range = Vec::new();
        let mut ends = Vec::new();
        for c in &model.capsules {
            ends.push(c.axis.map(|p| place(c.link_index, p, c.radius)));
            let start = cover.len();
            cover.extend(
                c.cover
                    .iter()
                    .map(|s| place(c.link_index, s.center, s.radius)),
            );
            cover_range.push((start, cover.len()));
        }
        LaneArm {
            joints,
            ends,
            cover,
            cover_range,
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Room for the frames, filled by [`LaneArm::frames`] (none readable
    /// before).
    #[inline(always)]
    pub fn new_frames<S: Simd>(&self, _: S) -> Frames<S> {
        Frames {
            r: [MaybeUninit::uninit(); MAX_FRAMES],
            t: [MaybeUninit::uninit(); MAX_FRAMES],
            set: 0,
        }
    }

    /// The frames of every joint for the configurations in the lanes of
    /// `q[..dof]` (radians), into `f` (from [`LaneArm::new_frames`]).
    #[inline(always)]
    pub fn frames<S: Simd>(&self, s: S, q: &[V<S>], f: &mut Frames<S>) {
        let zero = s.splat_f32s(0.0);
        let one = s.splat_f32s(1.0);
        f.r[0].write([one, zero, zero, zero, one, zero, zero, zero, one]);
        f.t[0].write([zero; 3]);
        f.set = 1;
        for (j, (cr, ct)) in self.joints.iter().enumerate() {
            let (pr, t) = f.get(j);
            let (pr, mut t) = (*pr, *t);
            // R = P·C, t = P·c + p (terms of C that are 0 skipped: the UR's
            // origins are axis-aligned, so each column of `C` has one term).
            let mut r = [zero; 9];
            for row in 0..3 {
                for col in 0..3 {
                    let mut acc = zero;
                    for m in 0..3 {
                        let c = cr[m * 3 + col];
                        if c != 0.0 {
                            acc = s.mul_add_f32s(pr[row * 3 + m], s.splat_f32s(c), acc);
                        }
                    }
                    r[row * 3 + col] = acc;
                }
                for m in 0..3 {
                    if ct[m] != 0.0 {
                        t[row] = s.mul_add_f32s(pr[row * 3 + m], s.splat_f32s(ct[m]), t[row]);
                    }
                }
            }
            // · Rz(q): column 0 ← c·col0 + s·col1, column 1 ← c·col1 − s·col0.
            let (sn, cs) = sin_cos(s, q[j]);
            for row in 0..3 {
                let (a, b) = (r[row * 3], r[row * 3 + 1]);
                r[row * 3] = s.mul_add_f32s(cs, a, s.mul_f32s(sn, b));
                r[row * 3 + 1] = s.negate_mul_add_f32s(sn, a, s.mul_f32s(cs, b));
            }
            f.r[j + 1].write(r);
            f.t[j + 1].write(t);
            f.set = j + 2;
        }
    }

    /// The world centre of `sphere` in every lane.
    #[inline(always)]
    pub fn center<S: Simd>(&self, s: S, f: &Frames<S>, sphere: &LaneSphere) -> [V<S>; 3] {
        let (r, t) = f.get(sphere.frame);
        let (x, y, z) = (
            s.splat_f32s(sphere.p[0]),
            s.splat_f32s(sphere.p[1]),
            s.splat_f32s(sphere.p[2]),
        );
        [
            s.mul_add_f32s(
                r[0],
                x,
                s.mul_add_f32s(r[1], y, s.mul_add_f32s(r[2], z, t[0])),
            ),
            s.mul_add_f32s(
                r[3],
                x,
                s.mul_add_f32s(r[4], y, s.mul_add_f32s(r[5], z, t[1])),
            ),
            s.mul_add_f32s(
                r[6],
                x,
                s.mul_add_f32s(r[7], y, s.mul_add_f32s(r[8], z, t[2])),
            ),
        ]
    }
}

/// `(sin x, cos x)` per lane, for |x| ≤ 4π to about 1e-7 (Cody–Waite reduction
/// by π/2, Cephes' single-precision polynomials on [−π/4, π/4]).
#[inline(always)]
pub fn sin_cos<S: Simd>(s: S, x: V<S>) -> (V<S>, V<S>) {
    // Adding 1.5·2²³ rounds to an integer and leaves it in the low mantissa bits.
    const MAGIC: f32 = 12_582_912.0;
    let y = s.mul_add_f32s(
        x,
        s.splat_f32s(std::f32::consts::FRAC_2_PI),
        s.splat_f32s(MAGIC),
    );
    let k = s.sub_f32s(y, s.splat_f32s(MAGIC));
    let bits: <S as Simd>::u32s = bytemuck::cast(y);
    let r = s.negate_mul_add_f32s(k, s.splat_f32s(1.570_312_5), x);
    let r = s.negate_mul_add_f32s(k, s.splat_f32s(4.837_513e-4), r);
    let r = s.negate_mul_add_f32s(k, s.splat_f32s(7.549_79e-8), r);
    let z = s.mul_f32s(r, r);
    let sp = s.mul_add_f32s(z, s.splat_f32s(-1.951_529_6e-4), s.splat_f32s(8.332_161e-3));
    let sp = s.mul_add_f32s(z, sp, s.splat_f32s(-1.666_665_5e-1));
    let sin_r = s.mul_add_f32s(s.mul_f32s(r, z), sp, r);
    let cp = s.mul_add_f32s(
        z,
        s.splat_f32s(2.443_315_7e-5),
        s.splat_f32s(-1.388_731_6e-3),
    );
    let cp = s.mul_add_f32s(z, cp, s.splat_f32s(4.166_664_6e-2));
    let cos_r = s.mul_add_f32s(
        s.mul_f32s(z, z),
        cp,
        s.negate_mul_add_f32s(z, s.splat_f32s(0.5), s.splat_f32s(1.0)),
    );
    let one = s.splat_u32s(1);
    let two = s.splat_u32s(2);
    let odd = s.equal_u32s(s.and_u32s(bits, one), one);
    let sin_neg = s.equal_u32s(s.and_u32s(bits, two), two);
    let cos_neg = s.equal_u32s(s.and_u32s(s.add_u32s(bits, one), two), two);
    let sn = s.select_f32s(odd, cos_r, sin_r);
    let cs = s.select_f32s(odd, sin_r, cos_r);
    (
        s.select_f32s(sin_neg, s.neg_f32s(sn), sn),
        s.select_f32s(cos_neg, s.neg_f32s(cs), cs),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::spheres::SPHERE_EXCESS_M;

    #[test]
    fn lane_sin_cos_matches_libm() {
        let s = pulp::Scalar::new();
        for i in 0..20_000 {
            let x =
                -4.0 * std::f32::consts::PI + i as f32 * (8.0 * std::f32::consts::PI / 20_000.0);
            let (sn, cs) = sin_cos(s, x);
            assert!((sn as f64 - (x as f64).sin()).abs() < 3e-7, "sin {x}");
            assert!((cs as f64 - (x as f64).cos()).abs() < 3e-7, "cos {x}");
        }
    }

    /// The lane FK against the f64 chain: every sphere centre where the
    /// capsule's own frame puts it, within the f32 slack.
    #[test]
    fn lane_centres_match_the_f64_chain() {
        use rand::{Rng, SeedableRng};
        let robot = Robot::ur3();
        let model = robot.sphere_model(SPHERE_EXCESS_M);
        let arm = LaneArm::new(&robot, &model);
        let s = pulp::Scalar::new();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut worst = 0.0f64;
        for _ in 0..500 {
            let q: Vec<f64> = (0..6)
                .map(|_| rng.random_range(-std::f64::consts::TAU..std::f64::consts::TAU))
                .collect();
            let frames64 = robot.link_frames(&q);
            let qf: Vec<f32> = q.iter().map(|v| *v as f32).collect();
            let mut f = arm.new_frames(s);
            arm.frames(s, &qf, &mut f);
            for (c, caps) in model.capsules.iter().enumerate() {
                let (lo, hi) = arm.cover_range[c];
                for (sph, lane) in caps.cover.iter().zip(&arm.cover[lo..hi]) {
                    let want = frames64[caps.link_index] * Point3::from(sph.center);
                    let got = arm.center(s, &f, lane);
                    for k in 0..3 {
                        worst = worst.max((got[k] as f64 - want[k]).abs());
                    }
                }
            }
        }
        assert!(worst < F32_SLACK_M / 2.0, "worst {worst}");
    }
}
