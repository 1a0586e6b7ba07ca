//! The arm from its URDF: a serial kinematic chain (FK), joint limits, velocity
//! limits, a capsule collision model and a conservative motion bound.
//!
//! The chain runs from the URDF's root link to a tip frame (`tool0` for the UR3).
//! Fixed joints that branch off the chain (the UR's `ee_link` and `base`) are kept
//! as extra named frames for [`Robot::frame_pose`]; a movable joint off the chain
//! makes the model non-serial and is refused.
//!
//! * [`urdf`]: loading the chain from a URDF;
//! * [`kinematics`]: forward kinematics and limit checks;
//! * [`collision`]: the capsule model (`configs/robot.toml`) and the capsules' poses;
//! * [`motion_bound`]: how far any capsule point moves along a joint-space segment;
//! * [`ik`]: the UR3's analytic inverse kinematics;
//! * [`error`]: the error types.

pub mod collision;
pub mod error;
pub mod ik;
pub mod kinematics;
pub mod lanes;
pub mod motion_bound;
pub mod spheres;
pub mod urdf;

use nalgebra::Isometry3;
use std::collections::HashMap;

use collision::BoundCapsule;
use urdf::ChainStep;

pub use collision::{Capsule, CapsuleSpec, CollisionConfig, Dynamics, WorldCapsule};
pub use error::{LimitError, RobotError};

/// The default UR3 URDF, embedded so [`Robot::ur3`] works from any directory.
pub const UR3_URDF: &str = include_str!("../../configs/ur3.urdf");
/// The default UR3 collision model (capsule radii), embedded.
pub const UR3_COLLISION_TOML: &str = include_str!("../../configs/robot.toml");

/// Position and velocity limits of one movable joint (from the URDF `<limit>`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimit {
    /// Lower position limit (rad).
    pub lower: f64,
    /// Upper position limit (rad).
    pub upper: f64,
    /// Maximum speed (rad/s); infinite when the URDF gives none.
    pub velocity: f64,
}

/// A serial arm loaded from URDF, with its collision capsules.
#[derive(Debug, Clone)]
pub struct Robot {
    name: String,
    /// Link names along the chain, root first, tip last.
    links: Vec<String>,
    /// `steps[k]` connects `links[k]` to `links[k + 1]`.
    steps: Vec<ChainStep>,
    /// Movable joint names, in chain order.
    joint_names: Vec<String>,
    limits: Vec<JointLimit>,
    /// For movable joint `j`: the chain step index.
    joint_step: Vec<usize>,
    /// Frames attached by fixed joints off the chain: name -> (chain link index, offset).
    side_frames: HashMap<String, (usize, Isometry3<f64>)>,
    capsules: Vec<BoundCapsule>,
    dynamics: Option<Dynamics>,
    /// `reach[j]`: an upper bound on the distance from joint `j`'s origin to any point
    /// of any capsule moved by joint `j` (radius included).
    reach: Vec<f64>,
    /// `capsule_reach[j * n_capsules + c]`: the same bound for capsule `c` alone
    /// (0 when joint `j` does not move it).
    capsule_reach: Vec<f64>,
}

/// A capsule's world segment and radius: `(a, b, radius)` (m).
pub type CapsuleSegment = ([f64; 3], [f64; 3], f64);

impl Robot {
    /// Robot name from the URDF.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of movable joints.
    pub fn dof(&self) -> usize {
        self.joint_names.len()
    }

    /// Movable joint names in chain order.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// Link names along the chain, root first, tip last (the order of [`Robot::link_frames`]).
    pub fn link_names(&self) -> &[String] {
        &self.links
    }

    /// Joint limits in chain order.
    pub fn limits(&self) -> &[JointLimit] {
        &self.limits
    }

    /// Acceleration and jerk limits (`[dynamics]` of the collision config), if given.
    pub fn dynamics(&self) -> Option<&Dynamics> {
        self.dynamics.as_ref()
    }

    /// Name of the tip frame.
    pub fn tip(&self) -> &str {
        self.links.last().expect("chain has a root")
    }

    /// Number of chain links (root and tip included): the length of [`Robot::link_frames`].
    pub fn n_links(&self) -> usize {
        self.links.len()
    }

    /// Names of all joints along the chain, fixed ones included (for messages).
    pub fn chain_joint_names(&self) -> Vec<&str> {
        self.steps.iter().map(|s| s.name.as_str()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ur3_loads_six_joints_and_tip() {
        let r = Robot::ur3();
        assert_eq!(r.dof(), 6);
        assert_eq!(r.tip(), "tool0");
        assert_eq!(r.joint_names()[0], "shoulder_pan_joint");
        assert_eq!(r.limits()[2].upper, std::f64::consts::PI);
        assert_eq!(r.limits()[0].velocity, 2.16);
        assert_eq!(r.capsules(&[0.0; 6]).last().unwrap().link, "tool0");
    }

    #[test]
    fn dynamics_are_read_and_checked() {
        let r = Robot::ur3();
        let d = r
            .dynamics()
            .expect("the embedded robot.toml has [dynamics]");
        assert_eq!(d.max_acceleration, vec![5.0; 6]);
        assert_eq!(d.max_jerk, None);
        let base = UR3_COLLISION_TOML.split("[dynamics]").next().unwrap();
        let bad = |tail: &str| {
            CollisionConfig::from_toml_str(&format!("{base}[dynamics]\n{tail}"), "t")
                .and_then(|c| Robot::from_urdf_str(UR3_URDF, "tool0", c))
                .unwrap_err()
                .to_string()
        };
        let e = bad("max_acceleration = [5.0, 5.0]\n");
        assert!(
            e.contains("max_acceleration has 2 entries") && e.contains("6 joints"),
            "{e}"
        );
        let e = bad("max_acceleration = [5.0, 5.0, 5.0, 5.0, 5.0, -1.0]\n");
        assert!(e.contains("max_acceleration[5]"), "{e}");
        let e = bad("max_acceleration = [5.0, 5.0, 5.0, 5.0, 5.0, 5.0]\nmax_jerk = [1.0]\n");
        assert!(e.contains("max_jerk has 1 entries"), "{e}");
        let e = bad("max_accel = [5.0]\n");
        assert!(e.contains("max_accel"), "{e}");
        let none = CollisionConfig::from_toml_str(base, "t").unwrap();
        let r = Robot::from_urdf_str(UR3_URDF, "tool0", none).unwrap();
        assert!(r.dynamics().is_none());
    }

    #[test]
    fn limits_name_the_joint() {
        let r = Robot::ur3();
        let e = r.check_limits(&[0.0, 0.0, 4.0, 0.0, 0.0, 0.0]).unwrap_err();
        assert!(e.to_string().contains("elbow_joint"), "{e}");
        assert!(matches!(
            r.check_limits(&[0.0; 5]),
            Err(LimitError::WrongDof { got: 5, dof: 6 })
        ));
    }

    #[test]
    fn side_frames_and_missing_frame() {
        let r = Robot::ur3();
        let q = [0.1, -1.0, 1.0, 0.2, 0.3, 0.4];
        let ee = r.frame_pose(&q, "ee_link").unwrap();
        let t0 = r.tool_pose(&q);
        assert!((ee.translation.vector - t0.translation.vector).norm() < 1e-12);
        assert!(matches!(
            r.frame_pose(&q, "nope"),
            Err(RobotError::MissingFrame { .. })
        ));
    }

    #[test]
    fn urdf_errors_name_the_joint() {
        let bad_type = UR3_URDF.replace(
            "name=\"elbow_joint\" type=\"revolute\"",
            "name=\"elbow_joint\" type=\"prismatic\"",
        );
        let e = Robot::from_urdf_str(&bad_type, "tool0", CollisionConfig::ur3()).unwrap_err();
        assert!(
            matches!(&e, RobotError::UnsupportedJoint { joint, .. } if joint == "elbow_joint"),
            "{e}"
        );
        let missing = UR3_URDF.replace("<link name=\"forearm_link\"/>", "");
        let e = Robot::from_urdf_str(&missing, "tool0", CollisionConfig::ur3()).unwrap_err();
        assert!(matches!(&e, RobotError::MissingFrame { frame, .. } if frame == "forearm_link"));
        // A movable joint branching off the chain.
        let branch = UR3_URDF.replace(
            "name=\"ee_fixed_joint\" type=\"fixed\"",
            "name=\"ee_fixed_joint\" type=\"revolute\"",
        );
        let e = Robot::from_urdf_str(&branch, "tool0", CollisionConfig::ur3()).unwrap_err();
        assert!(matches!(&e, RobotError::NonSerial { joint, .. } if joint == "ee_fixed_joint"));
        let e = Robot::from_urdf_str(UR3_URDF, "flange", CollisionConfig::ur3()).unwrap_err();
        assert!(matches!(e, RobotError::MissingFrame { .. }));
    }

    #[test]
    fn capsule_segments_fill_matches_capsules() {
        let r = Robot::ur3();
        let q = [0.3, -1.2, 0.9, -0.4, 1.1, 0.2];
        let mut segs = vec![([0.0; 3], [0.0; 3], 0.0); r.n_capsules()];
        r.capsule_segments_fill(&q, &mut segs);
        for (c, s) in r.capsules(&q).iter().zip(&segs) {
            assert_eq!((c.a, c.b, c.radius), *s);
        }
    }

    #[test]
    fn displacement_bound_holds_on_random_segments() {
        use rand::{Rng, SeedableRng};
        let r = Robot::ur3();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..200 {
            let qa: Vec<f64> = (0..6).map(|_| rng.random_range(-3.0..3.0)).collect();
            let qb: Vec<f64> = qa.iter().map(|v| v + rng.random_range(-0.3..0.3)).collect();
            let bound = r.max_point_displacement(&qa, &qb);
            // Path length of the capsule end points, finely sampled, must stay below it.
            let n = 64;
            let mut prev = r.capsules(&qa);
            let mut len = vec![0.0f64; prev.len() * 2];
            for i in 1..=n {
                let s = i as f64 / n as f64;
                let q: Vec<f64> = qa.iter().zip(&qb).map(|(a, b)| a + s * (b - a)).collect();
                let cur = r.capsules(&q);
                for (k, (p, c)) in prev.iter().zip(&cur).enumerate() {
                    let d = |x: [f64; 3], y: [f64; 3]| {
                        ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2))
                            .sqrt()
                    };
                    len[2 * k] += d(p.a, c.a);
                    len[2 * k + 1] += d(p.b, c.b);
                }
                prev = cur;
            }
            let worst = len.iter().cloned().fold(0.0, f64::max);
            assert!(worst <= bound + 1e-9, "moved {worst} > bound {bound}");
            // The per-capsule bounds hold for each capsule and never exceed the global one.
            let mut per = vec![0.0; r.n_capsules()];
            r.capsule_displacements(&qa, &qb, &mut per);
            for (c, d) in per.iter().enumerate() {
                let moved = len[2 * c].max(len[2 * c + 1]);
                assert!(moved <= d + 1e-9, "capsule {c} moved {moved} > {d}");
                assert!(*d <= bound + 1e-12);
            }
            assert!(per[0] == 0.0, "the base capsule never moves");
        }
    }
}
