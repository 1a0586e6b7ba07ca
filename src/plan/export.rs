//! Exporting a graph as a `.sonn` file: compute every section the planner
//! reads (edge lengths, the tool's swept capsules, the whole-arm bounds
//! against the static scene, hub labels and landmarks), then hand them to the
//! format's writer ([`crate::graph::file::assemble`]) and publish the image.
//!
//! The sections are computed on what the service plans with: the f32 weights,
//! and for the labels the graph without the edges whose whole arm collides.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use super::check::{arm_digest, arm_sections, ARM_MARGIN_M};
use super::labels::{build, build_landmarks};
use super::{Exclusion, IndexedGraph};
use crate::graph::file::map::{build as build_map, MAP_CELL_M};
use crate::graph::file::{
    assemble, check_graph, publish_bytes, ArmInfo, ArmSections, EdgeSweep, GraphMeta,
    ImageSections, LabelInfo, LabelSections, MapSections, PublishOptions, ToolBall, WriteError,
};
use crate::graph::Graph;
use crate::scene::Scene;

/// Landmarks stored for the length metric's A* bound.
pub const LANDMARKS: usize = 16;

pub use super::check::F32_MARGIN_M;

/// The forward kinematics the exporter needs to bound the tool's sweep along
/// each edge. Implemented for the robot model; tests use simple closed-form arms.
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
    /// The whole arm, if this is a robot: the exporter then stores per-edge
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

/// What to compute and how to publish.
#[derive(Debug, Clone)]
pub struct WriteOptions {
    /// The static scene the per-edge whole-arm flags are computed against
    /// (only when the forward kinematics is a robot, [`ToolFk::arm`]); `None`
    /// writes no whole-arm sections.
    pub scene: Option<Scene>,
    /// Unix permission bits of the published file (default 0o600: owner only).
    pub mode: u32,
    /// Target spacing of FK samples along an edge, as a bound on tool motion (metres).
    pub sweep_step_m: f64,
    /// Most FK samples per edge (bounds export time; the bound stays conservative).
    pub max_sweep_samples: usize,
    /// fsync file and directory (turn off only in throwaway tests).
    pub durable: bool,
    /// Store hub labels (hops and joint-space length) for the exact
    /// goal-directed search (export time grows by about a second per 10k neurons).
    pub labels: bool,
}

impl Default for WriteOptions {
    fn default() -> Self {
        WriteOptions {
            scene: Some(Scene::table_and_barrier()),
            mode: 0o600,
            sweep_step_m: 0.01,
            max_sweep_samples: 32,
            durable: true,
            labels: true,
        }
    }
}

impl WriteOptions {
    /// How the file is published.
    pub fn publish(&self) -> PublishOptions {
        PublishOptions {
            mode: self.mode,
            durable: self.durable,
        }
    }
}

/// What was written.
#[derive(Debug, Clone, PartialEq)]
pub struct WriteReport {
    /// The published path.
    pub path: PathBuf,
    /// File length in bytes.
    pub bytes: u64,
    /// Neurons.
    pub n_neurons: usize,
    /// Undirected edges.
    pub n_edges: usize,
    /// Largest edge-sweep radius (metres).
    pub max_sweep_radius: f64,
    /// Largest deviation part of a sweep radius (metres).
    pub max_sweep_deviation: f64,
    /// Time to build and publish.
    pub elapsed: Duration,
    /// Of that, building the hub labels and landmark rows.
    pub labels_elapsed: Duration,
}

/// Builds the complete file image of `graph` (no I/O). [`write_graph`] publishes it.
pub fn build_image(
    graph: &Graph,
    meta: &GraphMeta,
    fk: &dyn ToolFk,
    options: &WriteOptions,
) -> Result<(Vec<u8>, SweepStats), WriteError> {
    let dof = graph.dof();
    if fk.dof() != dof {
        return Err(WriteError::DofMismatch {
            graph: dof,
            robot: fk.dof(),
        });
    }
    check_graph(graph, meta)?;
    let n = graph.n_neurons();
    let m = graph.n_edges();
    let edges = graph.edges();
    // The weights as the file stores them (f32), for the sections the
    // service's searches and checks read.
    let w32: Vec<f64> = graph.weights().iter().map(|&v| v as f32 as f64).collect();
    let lengths: Vec<f32> = edges
        .iter()
        .map(|&[a, b]| {
            crate::sonn::distance::chebyshev(graph.weight(a as usize), graph.weight(b as usize))
                as f32
        })
        .collect();
    let tool: Vec<ToolBall> = (0..n)
        .map(|i| {
            let (p, r) = fk.tool_ball(graph.weight(i));
            ToolBall {
                p: p.map(|v| v as f32),
                radius: (r + F32_MARGIN_M) as f32,
            }
        })
        .collect();
    if tool
        .iter()
        .any(|t| t.p.iter().any(|v| !v.is_finite()) || !t.radius.is_finite())
    {
        return Err(WriteError::NonFiniteFk { a: 0, b: 0 });
    }
    let mut stats = SweepStats::default();
    let mut sweeps = Vec::with_capacity(m);
    for &[a, b] in edges {
        let s = edge_sweep(
            fk,
            graph.weight(a as usize),
            graph.weight(b as usize),
            options,
        );
        let vals = s.a.iter().chain(&s.b).chain([&s.radius, &s.deviation]);
        if vals.into_iter().any(|v| !v.is_finite()) {
            return Err(WriteError::NonFiniteFk { a, b });
        }
        stats.max_radius = stats.max_radius.max(s.radius as f64);
        stats.max_deviation = stats.max_deviation.max(s.deviation as f64);
        sweeps.push(s);
    }
    // Whole-arm bounds per edge, from the f32 weights the service plans with.
    let arm = match (fk.arm(), &options.scene) {
        (Some(robot), Some(scene)) => {
            let (boxes, flags) = arm_sections(robot, scene, &w32, dof, edges);
            let info = ArmInfo {
                digest: arm_digest(robot, scene),
                n_capsules: robot.n_capsules() as u32,
                margin_m: ARM_MARGIN_M as f32,
                n_blocked: flags.iter().filter(|&&f| f == 0).count() as u32,
                reserved: [0; 20],
            };
            Some((info, boxes, flags))
        }
        _ => None,
    };
    stats.arm_blocked = arm.as_ref().map(|a| a.0.n_blocked as usize);
    // The workspace-to-roadmap map over the same boxes.
    let map = arm
        .as_ref()
        .and_then(|(info, boxes, _)| build_map(boxes, info.n_capsules as usize, MAP_CELL_M));
    stats.map_entries = map.as_ref().map(|m| m.edges.len());
    // Hub labels on the graph the service searches: the f32 weights, without
    // the edges whose whole arm collides.
    let t_labels = Instant::now();
    let labels = options.labels.then(|| {
        let g32 = Graph::new(dof, w32.clone(), edges.to_vec()).expect("the graph's own edges");
        let ig = IndexedGraph::new(g32);
        let mut ex = Exclusion::new(m, 0);
        if let Some((_, _, flags)) = &arm {
            for (e, _) in flags.iter().enumerate().filter(|(_, &f)| f == 0) {
                ex.exclude_always(e as u32);
            }
        }
        let hops = build(&ig, &ex);
        let lm = build_landmarks(&ig, &ex, LANDMARKS);
        let info = LabelInfo {
            without_arm_blocked: arm.is_some() as u32,
            metrics: hops.is_some() as u32 | 2,
            landmarks: (lm.len() / n) as u32,
            reserved: [0; 13],
        };
        (info, hops, lm)
    });
    stats.labels_elapsed = t_labels.elapsed();
    let img = assemble(
        &ImageSections {
            graph,
            edge_lengths: &lengths,
            edge_sweeps: &sweeps,
            tool_balls: &tool,
            arm: arm.as_ref().map(|(info, boxes, flags)| ArmSections {
                info: *info,
                boxes,
                free: flags,
            }),
            map: map.as_ref().map(|m| MapSections {
                info: m.info,
                offsets: &m.offsets,
                edges: &m.edges,
            }),
            labels: labels.as_ref().map(|(info, hops, lm)| LabelSections {
                info: *info,
                hops: hops.as_ref().map(|h| h.view()),
                landmarks: lm,
            }),
        },
        meta,
    )?;
    Ok((img, stats))
}

/// Largest sweep figures of an image.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SweepStats {
    /// Largest sweep radius (metres).
    pub max_radius: f64,
    /// Largest deviation part (metres).
    pub max_deviation: f64,
    /// Edges whose whole arm collides with the scene (`None`: no whole-arm sections).
    pub arm_blocked: Option<usize>,
    /// Time spent building the hub labels and landmark rows.
    pub labels_elapsed: Duration,
    /// Entries of the workspace map (`None`: no map).
    pub map_entries: Option<usize>,
}

/// The swept-volume bound of the straight joint segment `qa → qb`.
///
/// With reference points `p_i` of `K + 1` evenly spaced samples (`K` chosen so
/// that the tool moves at most about `sweep_step_m` between samples), every tool
/// point at a configuration between samples `i` and `i+1` is within
/// `r_tool + D_i` of `p_i` (`D_i` = [`ToolFk::max_point_displacement`] of that
/// piece), and `p_i` is within `dev = max_i dist(p_i, [p_0, p_K])` of the axis.
/// So the capsule `[p_0, p_K]` with radius `r_tool + dev + max_i D_i` (+ f32
/// margin) holds the whole sweep.
pub fn edge_sweep(fk: &dyn ToolFk, qa: &[f64], qb: &[f64], options: &WriteOptions) -> EdgeSweep {
    let total = fk.max_point_displacement(qa, qb);
    let k = if options.sweep_step_m > 0.0 && total.is_finite() {
        ((total / options.sweep_step_m).ceil() as usize).clamp(1, options.max_sweep_samples.max(1))
    } else {
        1
    };
    let lerp = |s: f64| -> Vec<f64> { qa.iter().zip(qb).map(|(a, b)| a + s * (b - a)).collect() };
    let (pa, ra) = fk.tool_ball(qa);
    let (pb, _) = fk.tool_ball(qb);
    let mut r_tool: f64 = ra;
    let mut dev: f64 = 0.0;
    let mut disp: f64 = 0.0;
    let mut prev = qa.to_vec();
    for i in 1..=k {
        let q = if i == k {
            qb.to_vec()
        } else {
            lerp(i as f64 / k as f64)
        };
        let (p, r) = fk.tool_ball(&q);
        r_tool = r_tool.max(r);
        dev = dev.max(point_segment_distance(p, pa, pb));
        disp = disp.max(fk.max_point_displacement(&prev, &q));
        prev = q;
    }
    let deviation = dev + disp;
    EdgeSweep {
        a: pa.map(|v| v as f32),
        radius: (r_tool + deviation + F32_MARGIN_M) as f32,
        b: pb.map(|v| v as f32),
        deviation: deviation as f32,
    }
}

/// Distance from `p` to the segment `[a, b]`.
pub fn point_segment_distance(p: [f64; 3], a: [f64; 3], b: [f64; 3]) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let ap = [p[0] - a[0], p[1] - a[1], p[2] - a[2]];
    let l2 = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2];
    let t = if l2 > 0.0 {
        ((ap[0] * ab[0] + ap[1] * ab[1] + ap[2] * ab[2]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let d = [ap[0] - t * ab[0], ap[1] - t * ab[1], ap[2] - t * ab[2]];
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// Writes `graph` to `path` atomically: a reader sees either the old file or the
/// complete new one, never a part. The file gets `options.mode` (0o600 by default).
pub fn write_graph(
    path: &Path,
    graph: &Graph,
    meta: &GraphMeta,
    fk: &dyn ToolFk,
    options: &WriteOptions,
) -> Result<WriteReport, WriteError> {
    let t0 = Instant::now();
    let (img, stats) = build_image(graph, meta, fk, options)?;
    publish_bytes(path, &img, &options.publish())?;
    Ok(WriteReport {
        path: path.to_path_buf(),
        bytes: img.len() as u64,
        n_neurons: graph.n_neurons(),
        n_edges: graph.n_edges(),
        max_sweep_radius: stats.max_radius,
        max_sweep_deviation: stats.max_deviation,
        elapsed: t0.elapsed(),
        labels_elapsed: stats.labels_elapsed,
    })
}
