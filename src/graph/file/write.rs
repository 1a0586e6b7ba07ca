//! Writing a `.sonn` file: build the image in memory, then publish it atomically
//! (temporary file in the same directory, fsync, rename, fsync the directory).
//!
//! A published file is never modified again: a new graph is a new file renamed
//! over the old name. Readers that mapped the old file keep the old inode, so the
//! mapping can never shrink under them (see `open.rs`).

use std::io::Write;
use std::os::unix::fs::{OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use super::format::{
    align_up, header_crc, ArmInfo, EdgeSweep, Header, LabelInfo, SectionEntry, SectionKind,
    ToolBall, FLAG_REDUCED, FORMAT_VERSION, HEADER_LEN, MAGIC, MAX_DOF, SECTION_ENTRY_LEN,
};
use super::{kdtree, ToolFk};
use crate::graph::Graph;

/// Landmarks stored for the length metric's A* bound.
pub const LANDMARKS: usize = 16;

/// Margin added to every sweep radius for rounding the capsule ends to f32 (metres).
pub const F32_MARGIN_M: f64 = 1e-5;

/// What the file says about where the graph came from.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GraphMeta {
    /// Model kind name (`gng`, ...; at most 16 bytes of UTF-8).
    pub model_kind: String,
    /// Fingerprint of the model parameters ([`super::fingerprint`] of their JSON).
    pub params_digest: [u8; 32],
    /// Fingerprint of the training data.
    pub data_digest: [u8; 32],
    /// Graph version number (the service refuses none; it reports it).
    pub graph_version: u64,
    /// Whether connection reduction was applied.
    pub reduced: bool,
    /// Creation time in ms since the Unix epoch; `None` = now.
    pub created_unix_ms: Option<u64>,
    /// Optional JSON (parameters, provenance) stored in a `meta-json` section.
    pub meta_json: Option<String>,
}

/// How the meta JSON names a file the graph was made from: its file name,
/// never its path. The meta travels with the graph to other machines, where
/// the exporting machine's directories mean nothing and should not be disclosed.
pub fn provenance_name(path: &Path) -> String {
    path.file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
}

/// How to write.
#[derive(Debug, Clone)]
pub struct WriteOptions {
    /// The static scene the per-edge whole-arm flags are computed against
    /// (only when the forward kinematics is a robot, [`ToolFk::arm`]); `None`
    /// writes no whole-arm sections.
    pub scene: Option<crate::scene::Scene>,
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
            scene: Some(crate::scene::Scene::table_and_barrier()),
            mode: 0o600,
            sweep_step_m: 0.01,
            max_sweep_samples: 32,
            durable: true,
            labels: true,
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
}

/// Why a file could not be written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The graph's joint count differs from the robot's.
    #[error("the graph has {graph} joints per neuron but the robot has {robot}: export with the robot the model was trained for")]
    DofMismatch {
        /// Graph dof.
        graph: usize,
        /// Robot dof.
        robot: usize,
    },
    /// The graph is too large for 32-bit indices or declares too many joints.
    #[error("the graph is too large for the format ({what}); reduce the network size")]
    TooLarge {
        /// What overflowed.
        what: String,
    },
    /// A weight is NaN or infinite (a diverged training run).
    #[error("neuron {neuron} has a non-finite weight; retrain the model (it diverged)")]
    NonFiniteWeight {
        /// The neuron.
        neuron: usize,
    },
    /// The forward kinematics returned a non-finite value for an edge.
    #[error("forward kinematics gave a non-finite tool position or bound on edge ({a}, {b})")]
    NonFiniteFk {
        /// One end.
        a: u32,
        /// Other end.
        b: u32,
    },
    /// The graph has no neurons (nothing to plan on).
    #[error("the graph has no neurons; train the model before exporting it")]
    Empty,
    /// The model kind name does not fit the header.
    #[error("model kind name `{0}` is longer than 16 bytes")]
    ModelKindTooLong(String),
    /// A file-system operation failed.
    #[error("{op} {path}: {source}; check the directory exists and is writable")]
    Io {
        /// What was being done.
        op: &'static str,
        /// On which path.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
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
    let n = graph.n_neurons();
    let m = graph.n_edges();
    if dof as u64 > MAX_DOF as u64 || n >= u32::MAX as usize || 2 * m >= u32::MAX as usize {
        return Err(WriteError::TooLarge {
            what: format!("n = {n}, m = {m}, dof = {dof}"),
        });
    }
    if n == 0 {
        return Err(WriteError::Empty);
    }
    if meta.model_kind.len() > 16 {
        return Err(WriteError::ModelKindTooLong(meta.model_kind.clone()));
    }
    for i in 0..n {
        if graph.weight(i).iter().any(|v| !v.is_finite()) {
            return Err(WriteError::NonFiniteWeight { neuron: i });
        }
    }

    let weights: Vec<f32> = graph.weights().iter().map(|&v| v as f32).collect();
    let csr = graph.csr();
    let edges = graph.edges();
    let csr_edge = csr.edge_ids(edges);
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
    let kd = kdtree::build(&weights, dof);
    // Whole-arm bounds per edge, from the f32 weights the service plans with.
    let arm = match (fk.arm(), &options.scene) {
        (Some(robot), Some(scene)) => {
            let w64: Vec<f64> = weights.iter().map(|&v| v as f64).collect();
            let (boxes, flags) = crate::plan::check::arm_sections(robot, scene, &w64, dof, edges);
            let info = ArmInfo {
                digest: crate::plan::check::arm_digest(robot, scene),
                n_capsules: robot.n_capsules() as u32,
                margin_m: crate::plan::check::ARM_MARGIN_M as f32,
                n_blocked: flags.iter().filter(|&&f| f == 0).count() as u32,
                reserved: [0; 20],
            };
            Some((info, boxes, flags))
        }
        _ => None,
    };
    stats.arm_blocked = arm.as_ref().map(|a| a.0.n_blocked as usize);
    // Hub labels on the graph the service searches: the f32 weights, without
    // the edges whose whole arm collides.
    let labels = options.labels.then(|| {
        use crate::plan::labels::{build, build_landmarks};
        let g32 = Graph::new(
            dof,
            weights.iter().map(|&v| v as f64).collect(),
            edges.to_vec(),
        )
        .expect("the graph's own edges");
        let ig = crate::plan::IndexedGraph::new(g32);
        let mut ex = crate::plan::Exclusion::new(m, 0);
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
    let mut sections: Vec<(SectionKind, &[u8], u64)> = vec![
        (
            SectionKind::Weights,
            bytemuck::cast_slice(&weights),
            (n * dof) as u64,
        ),
        (
            SectionKind::CsrOffsets,
            bytemuck::cast_slice(&csr.offsets),
            (n + 1) as u64,
        ),
        (
            SectionKind::CsrNeighbors,
            bytemuck::cast_slice(&csr.neighbors),
            (2 * m) as u64,
        ),
        (
            SectionKind::CsrEdge,
            bytemuck::cast_slice(&csr_edge),
            (2 * m) as u64,
        ),
        (SectionKind::Edges, bytemuck::cast_slice(edges), m as u64),
        (
            SectionKind::EdgeLength,
            bytemuck::cast_slice(&lengths),
            m as u64,
        ),
        (
            SectionKind::EdgeSweep,
            bytemuck::cast_slice(&sweeps),
            m as u64,
        ),
        (SectionKind::ToolBall, bytemuck::cast_slice(&tool), n as u64),
        (
            SectionKind::KdPerm,
            bytemuck::cast_slice(&kd.perm),
            n as u64,
        ),
        (SectionKind::KdSplit, &kd.split, n as u64),
        (
            SectionKind::KdPoints,
            bytemuck::cast_slice(&kd.points),
            (n * dof) as u64,
        ),
    ];
    if let Some((info, boxes, flags)) = &arm {
        sections.push((SectionKind::ArmInfo, bytemuck::bytes_of(info), 1));
        sections.push((
            SectionKind::EdgeArmBox,
            bytemuck::cast_slice(boxes),
            boxes.len() as u64,
        ));
        sections.push((SectionKind::EdgeArmFree, flags, m as u64));
    }
    if let Some((info, hops, lm)) = &labels {
        sections.push((SectionKind::LabelInfo, bytemuck::bytes_of(info), 1));
        if let Some(h) = hops {
            sections.push((
                SectionKind::HubOrder,
                bytemuck::cast_slice(&h.order),
                n as u64,
            ));
            sections.push((
                SectionKind::LabelHopOffsets,
                bytemuck::cast_slice(&h.offsets),
                (n + 1) as u64,
            ));
            sections.push((
                SectionKind::LabelHopEntries,
                bytemuck::cast_slice(&h.entries),
                h.entries.len() as u64,
            ));
        }
        sections.push((
            SectionKind::Landmarks,
            bytemuck::cast_slice(lm),
            lm.len() as u64,
        ));
    }
    if let Some(j) = &meta.meta_json {
        sections.push((SectionKind::MetaJson, j.as_bytes(), j.len() as u64));
    }

    let table_len = sections.len() * SECTION_ENTRY_LEN;
    let mut pos = align_up(HEADER_LEN + table_len);
    let mut table = Vec::with_capacity(sections.len());
    for (kind, bytes, count) in &sections {
        table.push(SectionEntry {
            kind: kind.code(),
            elem_size: kind.elem_size(),
            offset: pos as u64,
            len: bytes.len() as u64,
            count: *count,
        });
        pos = align_up(pos + bytes.len());
    }
    let file_len = pos;
    let mut img = vec![0u8; file_len];
    img[HEADER_LEN..HEADER_LEN + table_len].copy_from_slice(bytemuck::cast_slice(&table));
    for ((_, bytes, _), e) in sections.iter().zip(&table) {
        img[e.offset as usize..e.offset as usize + bytes.len()].copy_from_slice(bytes);
    }

    let mut model_kind = [0u8; 16];
    model_kind[..meta.model_kind.len()].copy_from_slice(meta.model_kind.as_bytes());
    let created = meta.created_unix_ms.unwrap_or_else(|| {
        SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map(|d| d.as_millis() as u64)
            .unwrap_or(0)
    });
    let mut h = Header {
        magic: MAGIC,
        version: FORMAT_VERSION,
        header_len: HEADER_LEN as u32,
        flags: if meta.reduced { FLAG_REDUCED } else { 0 },
        dof: dof as u32,
        section_count: sections.len() as u32,
        section_table_offset: HEADER_LEN as u64,
        n_neurons: n as u64,
        n_edges: m as u64,
        file_len: file_len as u64,
        model_kind,
        params_digest: meta.params_digest,
        data_digest: meta.data_digest,
        created_unix_ms: created,
        graph_version: meta.graph_version,
        payload_crc32: crc32fast::hash(&img[HEADER_LEN..]),
        header_crc32: 0,
        reserved: [0; 24],
    };
    h.header_crc32 = header_crc(&h);
    img[..HEADER_LEN].copy_from_slice(bytemuck::bytes_of(&h));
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
    publish_bytes(path, &img, options)?;
    Ok(WriteReport {
        path: path.to_path_buf(),
        bytes: img.len() as u64,
        n_neurons: graph.n_neurons(),
        n_edges: graph.n_edges(),
        max_sweep_radius: stats.max_radius,
        max_sweep_deviation: stats.max_deviation,
        elapsed: t0.elapsed(),
    })
}

/// Publishes `bytes` at `path` atomically with `options.mode` (also used by tools
/// that copy a validated image).
pub fn publish_bytes(path: &Path, bytes: &[u8], options: &WriteOptions) -> Result<(), WriteError> {
    publish_with(path, options, |f| f.write_all(bytes))
}

/// Like [`publish_bytes`], with the contents written by `fill` into the
/// temporary file (e.g. a header and a borrowed body, or a kernel-side copy
/// of another file), so no whole image has to be assembled in memory.
pub fn publish_with(
    path: &Path,
    options: &WriteOptions,
    fill: impl FnOnce(&mut std::fs::File) -> std::io::Result<()>,
) -> Result<(), WriteError> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let io = |op: &'static str, p: &Path| {
        let p = p.to_path_buf();
        move |source| WriteError::Io {
            op,
            path: p,
            source,
        }
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path.file_name().ok_or_else(|| WriteError::Io {
        op: "name",
        path: path.to_path_buf(),
        source: std::io::Error::new(std::io::ErrorKind::InvalidInput, "path has no file name"),
    })?;
    // Same directory, so rename is atomic; a dot name so globbing readers skip it.
    let tmp = dir.join(format!(
        ".{}.tmp.{}.{}",
        name.to_string_lossy(),
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let result = (|| {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .mode(options.mode)
            .open(&tmp)
            .map_err(io("create", &tmp))?;
        // The umask may have cleared bits of `mode`; set them exactly.
        f.set_permissions(std::fs::Permissions::from_mode(options.mode))
            .map_err(io("chmod", &tmp))?;
        fill(&mut f).map_err(io("write", &tmp))?;
        if options.durable {
            f.sync_all().map_err(io("fsync", &tmp))?;
        }
        drop(f);
        std::fs::rename(&tmp, path).map_err(io("rename onto", path))?;
        if options.durable {
            std::fs::File::open(&dir)
                .and_then(|d| d.sync_all())
                .map_err(io("fsync directory", &dir))?;
        }
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
