//! The `.sonn` reduced-graph file: versioned, validated once at open, then read
//! in place from a memory map (zero copy). Written atomically.
//!
//! - [`format`]: header, section table, record types (the layout; prose in `docs/graph-format.md`)
//! - [`write_graph`]: build the image and publish it (temp file, fsync, rename, fsync dir)
//! - [`GraphFile`]: open and read (`open.rs`), validated once (`validate.rs`),
//!   refused with one [`OpenError`] variant per defect class (`error.rs`)
//! - [`FileView`]: typed slices for planning and nearest-neighbour lookups (`view.rs`)
//! - [`Labels`], [`Landmarks`]: the hub-label and landmark sections as read (`labels.rs`)
//! - [`kdtree`]: the flat nearest-neighbour index stored in the file

mod error;
pub mod format;
pub mod kdtree;
mod labels;
mod open;
mod validate;
mod view;
mod write;

pub use error::OpenError;
pub use format::{
    fingerprint, Aabb, ArmInfo, EdgeSweep, Header, LabelEntry, LabelInfo, SectionKind, ToolBall,
    FORMAT_VERSION, MAX_READ_VERSION, MIN_READ_VERSION, SELF_SLOT,
};
pub use labels::{Labels, Landmarks};
pub use open::{FileStats, GraphFile, OpenPolicy, ReadOptions};
pub use view::FileView;
pub use write::{
    build_image, edge_sweep, point_segment_distance, provenance_name, publish_bytes, publish_with,
    write_graph, GraphMeta, SweepStats, WriteError, WriteOptions, WriteReport, F32_MARGIN_M,
};

/// The forward kinematics the writer needs to bound the tool's sweep along each
/// edge. Implemented for the robot model; tests use simple closed-form arms.
pub trait ToolFk {
    /// Joint count.
    fn dof(&self) -> usize;
    /// The tool's reference point at `q` (a point of the tool body, metres, base
    /// frame) and the radius of a ball around it that holds the tool's collision
    /// shape.
    fn tool_ball(&self, q: &[f64]) -> ([f64; 3], f64);
    /// A conservative bound on how far any point of the tool (the reference point
    /// included) moves along the straight joint segment `qa → qb`.
    fn max_point_displacement(&self, qa: &[f64], qb: &[f64]) -> f64;
    /// The whole arm, if this is a robot: the writer then stores per-edge
    /// whole-arm bounds (`edge-arm-box`, `edge-arm-free`).
    fn arm(&self) -> Option<&crate::robot::Robot> {
        None
    }
}

/// No arm: a joint-space graph with no kinematics (a tool at the origin that
/// never moves). For graphs planned with joint-space checks only.
#[derive(Debug, Clone, Copy)]
pub struct NoArm(pub usize);

impl ToolFk for NoArm {
    fn dof(&self) -> usize {
        self.0
    }
    fn tool_ball(&self, _q: &[f64]) -> ([f64; 3], f64) {
        ([0.0; 3], 0.0)
    }
    fn max_point_displacement(&self, _qa: &[f64], _qb: &[f64]) -> f64 {
        0.0
    }
}

/// The robot's tool: the reference point is the midpoint of the tool capsule's
/// axis (a point of the tool body, so [`crate::robot::Robot::max_point_displacement`]
/// bounds its motion), the ball radius the capsule radius plus half its axis.
impl ToolFk for crate::robot::Robot {
    fn dof(&self) -> usize {
        crate::robot::Robot::dof(self)
    }
    fn tool_ball(&self, q: &[f64]) -> ([f64; 3], f64) {
        let caps = self.capsules(q);
        let t = caps
            .last()
            .expect("the robot model always has a tool capsule");
        let c = std::array::from_fn(|k| 0.5 * (t.a[k] + t.b[k]));
        let half = 0.5
            * ((t.a[0] - t.b[0]).powi(2) + (t.a[1] - t.b[1]).powi(2) + (t.a[2] - t.b[2]).powi(2))
                .sqrt();
        (c, t.radius + half)
    }
    fn max_point_displacement(&self, qa: &[f64], qb: &[f64]) -> f64 {
        crate::robot::Robot::max_point_displacement(self, qa, qb)
    }
    fn arm(&self) -> Option<&crate::robot::Robot> {
        Some(self)
    }
}
