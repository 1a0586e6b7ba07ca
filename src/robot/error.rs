//! Why a robot could not be loaded, and why a configuration is outside its limits.

use thiserror::Error;

/// Why a robot could not be loaded.
#[derive(Debug, Error)]
pub enum RobotError {
    /// The URDF file could not be read or parsed as URDF XML.
    #[error("cannot read URDF {path}: {message}; check the path and that it is valid URDF XML")]
    Urdf {
        /// File (or `<embedded>`).
        path: String,
        /// What urdf-rs reported.
        message: String,
    },
    /// A joint names a link that is not defined, or a requested frame does not exist.
    #[error("frame `{frame}` not found (needed by {context}); define the link in the URDF or ask for an existing frame")]
    MissingFrame {
        /// The missing link/frame name.
        frame: String,
        /// Who needed it (a joint name, "tip", "collision config", "frame_pose").
        context: String,
    },
    /// The links do not form a single serial chain to the tip.
    #[error("joint `{joint}` makes the model non-serial: {why}; sonnplan needs one serial chain from the root to the tip")]
    NonSerial {
        /// The joint at fault.
        joint: String,
        /// What is wrong with it.
        why: String,
    },
    /// A joint type other than revolute, continuous or fixed.
    #[error("joint `{joint}` has unsupported type {kind}; only revolute, continuous and fixed joints are supported")]
    UnsupportedJoint {
        /// The joint at fault.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A revolute joint with a zero axis or an inverted/NaN limit.
    #[error("joint `{joint}` is invalid: {why}; fix the URDF")]
    BadJoint {
        /// The joint at fault.
        joint: String,
        /// What is wrong.
        why: String,
    },
    /// The collision config is not valid TOML or has unknown keys / bad values.
    #[error("collision config {path}: {message}; see configs/robot.toml for the format")]
    CollisionConfig {
        /// File (or `<embedded>`).
        path: String,
        /// What was wrong.
        message: String,
    },
}

/// A joint configuration outside the joint limits, or of the wrong length.
#[derive(Debug, Error, PartialEq)]
pub enum LimitError {
    /// Wrong number of joint values.
    #[error("{got} joint values given, the robot has {dof} joints")]
    WrongDof {
        /// Values given.
        got: usize,
        /// Joints of the robot.
        dof: usize,
    },
    /// A value is NaN or infinite.
    #[error("joint `{joint}` value {value} is not finite")]
    NotFinite {
        /// Joint name.
        joint: String,
        /// The value.
        value: f64,
    },
    /// A value outside `[lower, upper]`.
    #[error("joint `{joint}` = {value} rad is outside its limits [{lower}, {upper}] rad")]
    OutOfRange {
        /// Joint name.
        joint: String,
        /// The value (rad).
        value: f64,
        /// Lower limit (rad).
        lower: f64,
        /// Upper limit (rad).
        upper: f64,
    },
}
