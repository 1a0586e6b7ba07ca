//! Writing a `.sonn` file: assemble the image in memory from its sections,
//! then publish it atomically (temporary file in the same directory, fsync,
//! rename, fsync the directory).
//!
//! The writer lays out what it is given: the sections that need kinematics,
//! a scene or a search (tool sweeps, whole-arm bounds, hub labels) are
//! computed by the exporter, `crate::plan::export`; the ones that follow from
//! the graph alone (f32 weights, CSR adjacency, edge ids, kd-tree) are
//! derived here.
//!
//! A published file is never modified again: a new graph is a new file renamed
//! over the old name. Readers that mapped the old file keep the old inode, so the
//! mapping can never shrink under them (see `open.rs`).

use std::io::Write;
use std::os::unix::fs::{OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{SystemTime, UNIX_EPOCH};

use super::format::{
    align_up, header_crc, Aabb, ArmInfo, EdgeSweep, Header, LabelInfo, SectionEntry, SectionKind,
    ToolBall, FLAG_REDUCED, FORMAT_VERSION, HEADER_LEN, MAGIC, MAX_DOF, SECTION_ENTRY_LEN,
};
use super::kdtree;
use super::labels::Labels;
use crate::graph::Graph;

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

/// How a file is published.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PublishOptions {
    /// Unix permission bits of the published file (default 0o600: owner only).
    pub mode: u32,
    /// fsync file and directory (turn off only in throwaway tests).
    pub durable: bool,
}

impl Default for PublishOptions {
    fn default() -> Self {
        PublishOptions {
            mode: 0o600,
            durable: true,
        }
    }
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

/// The sections of an image beyond those the writer derives from the graph:
/// computed by the exporter from the graph, the kinematics and the scene.
/// Per-edge arrays are indexed like `graph.edges()`, per-neuron ones like the
/// neurons.
#[derive(Debug, Clone, Copy)]
pub struct ImageSections<'a> {
    /// The graph (weights are stored as f32).
    pub graph: &'a Graph,
    /// Chebyshev length of each edge.
    pub edge_lengths: &'a [f32],
    /// Tool sweep bound of each edge.
    pub edge_sweeps: &'a [EdgeSweep],
    /// Tool position and radius at each neuron.
    pub tool_balls: &'a [ToolBall],
    /// The whole-arm sections (`None`: the file has none).
    pub arm: Option<ArmSections<'a>>,
    /// The hub-label and landmark sections (`None`: the file has none).
    pub labels: Option<LabelSections<'a>>,
    /// The workspace-to-roadmap map (`None`: the file has none; needs `arm`).
    pub map: Option<MapSections<'a>>,
}

/// The workspace-to-roadmap map sections ([`super::map::build`]).
#[derive(Debug, Clone, Copy)]
pub struct MapSections<'a> {
    /// The grid.
    pub info: super::format::MapInfo,
    /// `cells + 1` offsets.
    pub offsets: &'a [u32],
    /// Per cell, ascending edge ids.
    pub edges: &'a [u32],
}

/// The whole-arm sections: what they were computed for, per edge and capsule
/// a swept box, per edge a free flag.
#[derive(Debug, Clone, Copy)]
pub struct ArmSections<'a> {
    /// What the sections were computed for.
    pub info: ArmInfo,
    /// `n_edges × info.n_capsules` boxes.
    pub boxes: &'a [Aabb],
    /// Per edge: 1 = whole arm free of the scene, 0 = not.
    pub free: &'a [u8],
}

/// The hub-label sections.
#[derive(Debug, Clone, Copy)]
pub struct LabelSections<'a> {
    /// What the labels were built on.
    pub info: LabelInfo,
    /// The hop labels (`None`: too large to store).
    pub hops: Option<Labels<'a>>,
    /// Landmark rows, `n × info.landmarks`.
    pub landmarks: &'a [f32],
}

/// Whether the format can hold `graph` with `meta` (indices fit 32 bits, at
/// least one neuron, a short model kind, finite weights). The exporter checks
/// it before computing any section; [`assemble`] checks it again (cheap).
pub fn check_graph(graph: &Graph, meta: &GraphMeta) -> Result<(), WriteError> {
    let (n, m, dof) = (graph.n_neurons(), graph.n_edges(), graph.dof());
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
    Ok(())
}

/// Lays out the complete file image (no I/O). Panics if a section's length
/// does not match the graph (an exporter defect).
pub fn assemble(parts: &ImageSections<'_>, meta: &GraphMeta) -> Result<Vec<u8>, WriteError> {
    let graph = parts.graph;
    check_graph(graph, meta)?;
    let (n, m, dof) = (graph.n_neurons(), graph.n_edges(), graph.dof());
    assert_eq!(parts.edge_lengths.len(), m, "edge lengths per edge");
    assert_eq!(parts.edge_sweeps.len(), m, "edge sweeps per edge");
    assert_eq!(parts.tool_balls.len(), n, "tool balls per neuron");
    let weights: Vec<f32> = graph.weights().iter().map(|&v| v as f32).collect();
    let csr = graph.csr();
    let edges = graph.edges();
    let csr_edge = csr.edge_ids(edges);
    let kd = kdtree::build(&weights, dof);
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
            bytemuck::cast_slice(parts.edge_lengths),
            m as u64,
        ),
        (
            SectionKind::EdgeSweep,
            bytemuck::cast_slice(parts.edge_sweeps),
            m as u64,
        ),
        (
            SectionKind::ToolBall,
            bytemuck::cast_slice(parts.tool_balls),
            n as u64,
        ),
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
    if let Some(arm) = &parts.arm {
        assert_eq!(arm.free.len(), m, "arm flags per edge");
        assert_eq!(
            arm.boxes.len(),
            m * arm.info.n_capsules as usize,
            "arm boxes"
        );
        sections.push((SectionKind::ArmInfo, bytemuck::bytes_of(&arm.info), 1));
        sections.push((
            SectionKind::EdgeArmBox,
            bytemuck::cast_slice(arm.boxes),
            arm.boxes.len() as u64,
        ));
        sections.push((SectionKind::EdgeArmFree, arm.free, m as u64));
    }
    if let Some(map) = &parts.map {
        assert!(
            parts.arm.is_some(),
            "the map comes with the whole-arm sections"
        );
        sections.push((SectionKind::MapInfo, bytemuck::bytes_of(&map.info), 1));
        sections.push((
            SectionKind::MapCellOffsets,
            bytemuck::cast_slice(map.offsets),
            map.offsets.len() as u64,
        ));
        sections.push((
            SectionKind::MapCellEdges,
            bytemuck::cast_slice(map.edges),
            map.edges.len() as u64,
        ));
    }
    if let Some(labels) = &parts.labels {
        let lm = labels.landmarks;
        sections.push((SectionKind::LabelInfo, bytemuck::bytes_of(&labels.info), 1));
        if let Some(h) = &labels.hops {
            assert_eq!(h.offsets.len(), n + 1, "label offsets per neuron");
            assert_eq!(h.order.len(), n, "hub order per neuron");
            sections.push((
                SectionKind::HubOrder,
                bytemuck::cast_slice(h.order),
                n as u64,
            ));
            sections.push((
                SectionKind::LabelHopOffsets,
                bytemuck::cast_slice(h.offsets),
                (n + 1) as u64,
            ));
            sections.push((
                SectionKind::LabelHopEntries,
                bytemuck::cast_slice(h.entries),
                h.entries.len() as u64,
            ));
            if !h.walk.is_empty() {
                assert_eq!(h.walk.len(), h.entries.len(), "one walk step per entry");
                sections.push((
                    SectionKind::LabelHopWalk,
                    bytemuck::cast_slice(h.walk),
                    h.walk.len() as u64,
                ));
            }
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
    Ok(img)
}

/// Publishes `bytes` at `path` atomically with `options.mode` (also used by tools
/// that copy a validated image).
pub fn publish_bytes(
    path: &Path,
    bytes: &[u8],
    options: &PublishOptions,
) -> Result<(), WriteError> {
    publish_with(path, options, |f| f.write_all(bytes))
}

/// Like [`publish_bytes`], with the contents written by `fill` into the
/// temporary file (e.g. a header and a borrowed body, or a kernel-side copy
/// of another file), so no whole image has to be assembled in memory.
pub fn publish_with(
    path: &Path,
    options: &PublishOptions,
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
