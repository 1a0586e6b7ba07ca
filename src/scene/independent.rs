//! A re-check of joint-space paths for the UR3 that shares no code with what
//! it checks: the planner, the export's bounds and [`super::recheck`] all
//! place the arm by [`crate::robot::Robot`] (URDF chain, nalgebra, the
//! capsule binding of `robot/collision.rs`), measure with parry and space
//! their samples by [`crate::robot::Robot::max_point_displacement`]. Here:
//!
//! * forward kinematics from the UR3's Denavit–Hartenberg table (UR3.md of
//!   the brief: d1, a2, a3, d4, d5, d6), plain `f64` arrays;
//! * capsules read from `configs/robot.toml` by this module's own parser and
//!   placed in the DH frames by hand-derived constant transforms (where each
//!   URDF link frame sits in its DH frame, see [`link_in_dh`]);
//! * capsule–box and capsule–sphere distances computed here (the box
//!   distance of a segment is convex along it: golden-section search), no
//!   parry, no `f32`;
//! * a fixed joint-space step: no joint turns more than [`JOINT_STEP_RAD`]
//!   between samples, whatever the planner's motion bound says.
//!
//! So a wrong FK, capsule or motion bound in the product cannot hide in the
//! re-check too. [`Clearance::slack_m`] bounds how far the arm between two
//! samples can be from the nearer sample, from a reach computed from the DH
//! table alone. UR3 only (the DH table is this arm's); other robots use
//! [`super::recheck::path_clearance`].

use serde::Deserialize;
use sonnplan_ipc::{Obstacle, OBSTACLE_SPHERE};

use super::recheck::Clearance;
use super::Scene;

/// Largest joint step between two samples of the re-check (rad).
pub const JOINT_STEP_RAD: f64 = 1e-3;

/// The UR3's DH table (UR3.md): `(d, a, alpha)` per joint, θ = q (no offsets).
const DH: [(f64, f64, f64); 6] = [
    (0.1519, 0.0, std::f64::consts::FRAC_PI_2),
    (0.0, -0.24365, 0.0),
    (0.0, -0.21325, 0.0),
    (0.11235, 0.0, std::f64::consts::FRAC_PI_2),
    (0.08535, 0.0, -std::f64::consts::FRAC_PI_2),
    (0.0819, 0.0, 0.0),
];

/// The collision model file, embedded by this module (not through the robot's loader).
const ROBOT_TOML: &str = include_str!("../../configs/robot.toml");

/// A rigid transform: rotation rows `r` and translation `t`.
#[derive(Debug, Clone, Copy)]
struct Frame {
    r: [[f64; 3]; 3],
    t: [f64; 3],
}

impl Frame {
    const IDENTITY: Frame = Frame {
        r: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        t: [0.0; 3],
    };

    fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| {
            self.r[i][0] * p[0] + self.r[i][1] * p[1] + self.r[i][2] * p[2] + self.t[i]
        })
    }

    fn then(&self, o: &Frame) -> Frame {
        let mut r = [[0.0; 3]; 3];
        for (i, row) in r.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = (0..3).map(|k| self.r[i][k] * o.r[k][j]).sum();
            }
        }
        Frame {
            r,
            t: self.apply(o.t),
        }
    }

    /// The DH step `Rz(θ) Tz(d) Tx(a) Rx(α)`.
    fn dh(theta: f64, d: f64, a: f64, alpha: f64) -> Frame {
        let (st, ct) = theta.sin_cos();
        let (sa, ca) = alpha.sin_cos();
        Frame {
            r: [
                [ct, -st * ca, st * sa],
                [st, ct * ca, -ct * sa],
                [0.0, sa, ca],
            ],
            t: [a * ct, a * st, d],
        }
    }
}

/// DH frames 0..=6 of `q` in the world (`base_link`) frame. The DH base is
/// `base_link` turned by π about z (UR3.md), so x and y change sign.
fn dh_frames(q: &[f64]) -> [Frame; 7] {
    let mut f = [Frame::IDENTITY; 7];
    f[0].r = [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]];
    for (i, &(d, a, alpha)) in DH.iter().enumerate() {
        f[i + 1] = f[i].then(&Frame::dh(q[i], d, a, alpha));
    }
    f
}

/// For a URDF link of the UR3: the DH frame it moves with and the point `p`
/// (given in the URDF link's frame) in that DH frame's coordinates. Derived by
/// hand at q = 0 from the joint table of UR3.md (origins and rpy), where both
/// chains are written out; the URDF joint angles equal the DH ones (same axes,
/// same signs). Offsets: the shoulder's 0.1198 m and the elbow's −0.0925 m
/// along the lift axis, which the DH table folds into d4.
fn link_in_dh(link: &str, p: [f64; 3]) -> Option<(usize, [f64; 3])> {
    let [x, y, z] = p;
    let (a2, a3) = (0.24365, 0.21325);
    let (shoulder, elbow, wrist1, wrist2, flange) = (0.1198, 0.0925, 0.08505, 0.08535, 0.0819);
    Some(match link {
        "base_link" => (0, [-x, -y, z]),
        "shoulder_link" => (1, [-x, z, y]),
        "upper_arm_link" => (2, [a2 - z, -x, shoulder + y]),
        "forearm_link" => (3, [a3 - z, -x, shoulder - elbow + y]),
        "wrist_1_link" => (4, [x, y - wrist1, z]),
        "wrist_2_link" => (5, [x, wrist2 - z, y]),
        "wrist_3_link" => (6, [x, -z, y - flange]),
        "tool0" => (6, [x, y, z]),
        _ => return None,
    })
}

#[derive(Deserialize)]
struct CapsuleRow {
    link: String,
    a: [f64; 3],
    b: [f64; 3],
    radius: f64,
}

#[derive(Deserialize)]
struct RobotToml {
    capsule: Vec<CapsuleRow>,
    tool: CapsuleRow,
}

/// Why a collision model cannot be used by the independent re-check.
#[derive(Debug, thiserror::Error)]
pub enum IndependentError {
    /// The TOML text does not parse as a capsule list.
    #[error("the collision model does not parse: {0}; give `[[capsule]]` rows and a `[tool]` (configs/robot.toml)")]
    Parse(#[source] toml::de::Error),
    /// A capsule sits on a link that is not one of the UR3's.
    #[error("capsule on `{0}`: the independent re-check knows only the UR3's links (base_link … wrist_3_link, tool0)")]
    UnknownLink(String),
}

/// One capsule in its DH frame.
#[derive(Debug, Clone)]
struct DhCapsule {
    link: String,
    frame: usize,
    a: [f64; 3],
    b: [f64; 3],
    radius: f64,
}

/// The UR3 as this module sees it: DH kinematics and the capsules of a
/// collision model placed in the DH frames.
#[derive(Debug, Clone)]
pub struct Ur3Recheck {
    capsules: Vec<DhCapsule>,
    /// Bound on the distance from any joint axis to any arm point (m).
    reach: f64,
}

/// A capsule in the world frame: `(link, a, b, radius)`.
pub type PlacedCapsule<'a> = (&'a str, [f64; 3], [f64; 3], f64);

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

fn lerp3(a: [f64; 3], b: [f64; 3], t: f64) -> [f64; 3] {
    std::array::from_fn(|i| a[i] + t * (b[i] - a[i]))
}

/// Distance from point `p` to the box `[-h, h]`.
fn point_box(p: [f64; 3], h: [f64; 3]) -> f64 {
    norm(std::array::from_fn(|i| (p[i].abs() - h[i]).max(0.0)))
}

/// Distance from segment `a–b` to the box `[-h, h]`: the point-box distance
/// is convex along the segment, so a golden-section search finds its minimum
/// (to far below a micrometre; the value is a real distance, never an
/// underestimate by more than rounding).
fn segment_box(a: [f64; 3], b: [f64; 3], h: [f64; 3]) -> f64 {
    let f = |t: f64| point_box(lerp3(a, b, t), h);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut lo, mut hi) = (0.0, 1.0);
    let (mut x1, mut x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..60 {
        if f1 <= f2 {
            hi = x2;
            (x2, f2) = (x1, f1);
            x1 = hi - g * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            (x1, f1) = (x2, f2);
            x2 = lo + g * (hi - lo);
            f2 = f(x2);
        }
    }
    f1.min(f2).min(f(0.0)).min(f(1.0))
}

/// Distance from segment `a–b` to point `c`.
fn segment_point(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    let (ab, ac) = (sub(b, a), sub(c, a));
    let l2 = ab.iter().map(|v| v * v).sum::<f64>();
    let t = if l2 > 0.0 {
        (ab.iter().zip(&ac).map(|(x, y)| x * y).sum::<f64>() / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    norm(sub(lerp3(a, b, t), c))
}

/// An obstacle in this module's terms.
enum Solid {
    /// World → box frame, and half extents.
    Box {
        to_box: Frame,
        half: [f64; 3],
    },
    Sphere {
        center: [f64; 3],
        radius: f64,
    },
}

impl Solid {
    fn from_wire(o: &Obstacle) -> Solid {
        let c = o.center.map(f64::from);
        if o.kind == OBSTACLE_SPHERE {
            return Solid::Sphere {
                center: c,
                radius: o.half_extents[0] as f64,
            };
        }
        let mut q = o.rotation.map(f64::from);
        if q == [0.0; 4] {
            q = [0.0, 0.0, 0.0, 1.0];
        }
        let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        let [x, y, z, w] = q.map(|v| v / n);
        // Rotation box → world, rows; its transpose maps world → box.
        let r = [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - z * w),
                2.0 * (x * z + y * w),
            ],
            [
                2.0 * (x * y + z * w),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - x * w),
            ],
            [
                2.0 * (x * z - y * w),
                2.0 * (y * z + x * w),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ];
        let rt: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| r[j][i]));
        let mc = Frame { r: rt, t: [0.0; 3] }.apply(c);
        Solid::Box {
            to_box: Frame {
                r: rt,
                t: mc.map(|v| -v),
            },
            half: o.half_extents.map(f64::from),
        }
    }

    fn scene_box(center: [f64; 3], half: [f64; 3]) -> Solid {
        Solid::Box {
            to_box: Frame {
                r: Frame::IDENTITY.r,
                t: center.map(|v| -v),
            },
            half,
        }
    }

    /// Distance (m, negative = overlapping) from the capsule `a–b`, `r`;
    /// `None` when a cheap lower bound already reaches `beat`.
    fn distance(&self, a: [f64; 3], b: [f64; 3], r: f64, beat: f64) -> Option<f64> {
        match self {
            Solid::Box { to_box, half } => {
                let (a, b) = (to_box.apply(a), to_box.apply(b));
                // The segment's own bounding box against the box: a lower bound.
                let gap = norm(std::array::from_fn(|i| {
                    (a[i].abs().min(b[i].abs()) - half[i]).max(0.0)
                        * f64::from(a[i].signum() == b[i].signum())
                }));
                if gap - r >= beat {
                    return None;
                }
                Some(segment_box(a, b, *half) - r)
            }
            Solid::Sphere { center, radius } => Some(segment_point(a, b, *center) - radius - r),
        }
    }
}

impl Ur3Recheck {
    /// The UR3 with the capsules of `configs/robot.toml` (embedded).
    pub fn ur3() -> Self {
        Self::from_toml(ROBOT_TOML).expect("configs/robot.toml is the UR3's collision model")
    }

    /// The UR3 with the capsules of a collision model (robot.toml's format;
    /// other tables are ignored).
    pub fn from_toml(text: &str) -> Result<Self, IndependentError> {
        let file: RobotToml = toml::from_str(text).map_err(IndependentError::Parse)?;
        let mut capsules = Vec::new();
        for c in file.capsule.iter().chain(std::iter::once(&file.tool)) {
            let (frame, a) = link_in_dh(&c.link, c.a)
                .ok_or_else(|| IndependentError::UnknownLink(c.link.clone()))?;
            let (_, b) = link_in_dh(&c.link, c.b).expect("same link");
            capsules.push(DhCapsule {
                link: c.link.clone(),
                frame,
                a,
                b,
                radius: c.radius,
            });
        }
        // Any arm point is within the chain's total length of any joint axis
        // (triangle inequality through the DH origins) plus its offset in its frame.
        let chain: f64 = DH.iter().map(|(d, a, _)| d.abs() + a.abs()).sum();
        let far = capsules
            .iter()
            .map(|c| norm(c.a).max(norm(c.b)) + c.radius)
            .fold(0.0, f64::max);
        Ok(Ur3Recheck {
            capsules,
            reach: chain + far,
        })
    }

    /// The tool0 (DH flange) frame's origin at `q` (world, m).
    pub fn flange(&self, q: &[f64]) -> [f64; 3] {
        dh_frames(q)[6].t
    }

    /// The capsules at `q` in the world frame, in the order of the model file
    /// (the tool last).
    pub fn capsules(&self, q: &[f64]) -> Vec<PlacedCapsule<'_>> {
        let f = dh_frames(q);
        self.capsules
            .iter()
            .map(|c| {
                let t = &f[c.frame];
                (c.link.as_str(), t.apply(c.a), t.apply(c.b), c.radius)
            })
            .collect()
    }

    /// The smallest distance from the arm to `obstacles` and (when given) the
    /// scene's boxes (its exemptions honoured) over `path`, each straight
    /// joint segment sampled so that no joint turns more than
    /// [`JOINT_STEP_RAD`] between samples. `distance <= 0` means the arm
    /// touches something; `slack_m` bounds how much closer the arm can come
    /// between samples. Allocates; not for the hot path.
    pub fn clearance(
        &self,
        obstacles: &[Obstacle],
        scene: Option<&Scene>,
        path: &[Vec<f64>],
    ) -> Clearance {
        let mut solids: Vec<(Solid, String)> = obstacles
            .iter()
            .enumerate()
            .map(|(k, o)| (Solid::from_wire(o), format!("obstacle {k}")))
            .collect();
        if let Some(s) = scene {
            for o in s.obstacles() {
                solids.push((Solid::scene_box(o.center, o.half_extents), o.name.clone()));
            }
        }
        let exempt = |link: &str, name: &str| {
            scene.is_some_and(|s| s.exempt_pairs().iter().any(|(l, o)| l == link && o == name))
        };
        let mut best = Clearance {
            distance: f64::INFINITY,
            segment: 0,
            fraction: 0.0,
            link: String::new(),
            obstacle: String::new(),
            samples: 0,
            slack_m: 0.0,
        };
        for (k, w) in path.windows(2).enumerate() {
            let (qa, qb) = (&w[0], &w[1]);
            let max_step = qa
                .iter()
                .zip(qb)
                .map(|(a, b)| (b - a).abs())
                .fold(0.0, f64::max);
            let n = ((max_step / JOINT_STEP_RAD).ceil() as usize).max(1);
            let turn: f64 = qa.iter().zip(qb).map(|(a, b)| (b - a).abs()).sum();
            best.slack_m = best.slack_m.max(0.5 * self.reach * turn / n as f64);
            for i in 0..=n {
                let s = i as f64 / n as f64;
                let q: Vec<f64> = qa.iter().zip(qb).map(|(a, b)| a + s * (b - a)).collect();
                best.samples += 1;
                for (link, a, b, r) in self.capsules(&q) {
                    for (solid, name) in &solids {
                        if exempt(link, name) {
                            continue;
                        }
                        let Some(d) = solid.distance(a, b, r, best.distance) else {
                            continue;
                        };
                        if d < best.distance {
                            best.distance = d;
                            best.segment = k;
                            best.fraction = s;
                            best.link = link.to_string();
                            best.obstacle = name.clone();
                        }
                    }
                }
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flange_at_zero_is_the_brief_check_value() {
        let p = Ur3Recheck::ur3().flange(&[0.0; 6]);
        let want = [0.4569, 0.19425, 0.06655];
        for i in 0..3 {
            assert!((p[i] - want[i]).abs() < 1e-9, "{p:?} vs {want:?}");
        }
    }

    #[test]
    fn segment_box_distances_by_hand() {
        let h = [0.1, 0.2, 0.3];
        // Parallel to a face, 0.05 above it.
        assert!((segment_box([-1.0, 0.0, 0.35], [1.0, 0.0, 0.35], h) - 0.05).abs() < 1e-12);
        // Past a corner: the nearest point is the end (0.2, 0.3, 0.4) → corner (0.1, 0.2, 0.3).
        let d = segment_box([0.2, 0.3, 0.4], [0.5, 0.6, 0.7], h);
        assert!((d - 3f64.sqrt() * 0.1).abs() < 1e-12, "{d}");
        // Through the box.
        assert_eq!(segment_box([-1.0, -1.0, -1.0], [1.0, 1.0, 1.0], h), 0.0);
        // A rotated box (45° about z) of half extent 0.1 seen along x: the corner at 0.1·√2.
        let s = std::f32::consts::FRAC_PI_8;
        let o = Obstacle::new_box([0.0; 3], [0.1, 0.1, 0.1], [0.0, 0.0, s.sin(), s.cos()]);
        let d = Solid::from_wire(&o)
            .distance([0.5, -1.0, 0.0], [0.5, 1.0, 0.0], 0.01, f64::INFINITY)
            .unwrap();
        assert!((d - (0.5 - 0.1 * 2f64.sqrt() - 0.01)).abs() < 1e-6, "{d}");
        let ball = Obstacle::new_sphere([0.0, 0.0, 1.0], 0.25);
        let d = Solid::from_wire(&ball)
            .distance([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.05, f64::INFINITY)
            .unwrap();
        assert!((d - 0.7).abs() < 1e-6, "{d}");
    }

    #[test]
    fn unknown_links_are_refused() {
        let text = ROBOT_TOML.replace("link = \"wrist_2_link\"", "link = \"gripper\"");
        assert!(matches!(
            Ur3Recheck::from_toml(&text),
            Err(IndependentError::UnknownLink(l)) if l == "gripper"
        ));
    }
}
