//! On-disk layout of a `.sonn` file: header, section table, section kinds and
//! the per-edge records. `docs/graph-format.md` is the prose form of this file.
//!
//! Everything is little-endian and read in place with `bytemuck`, so the build
//! refuses big-endian targets rather than misreading files.

#[cfg(not(target_endian = "little"))]
compile_error!("the .sonn format is read in place and needs a little-endian target");

use bytemuck::{Pod, Zeroable};

/// First 8 bytes of every `.sonn` file.
pub const MAGIC: [u8; 8] = *b"SONNGRPH";
/// The format version this build writes.
pub const FORMAT_VERSION: u32 = 2;
/// The oldest format version this build reads.
pub const MIN_READ_VERSION: u32 = 1;
/// The newest format version this build reads.
pub const MAX_READ_VERSION: u32 = 2;
/// Every section starts at a multiple of this (a cache line; also satisfies every element type).
pub const SECTION_ALIGN: usize = 64;
/// Largest joint count a file may declare (keeps size arithmetic far from overflow).
pub const MAX_DOF: u32 = 64;

/// Header flag: connection reduction (SPEC §11) was applied before export.
pub const FLAG_REDUCED: u64 = 1 << 0;
/// Flags in the low 32 bits are informative: a reader ignores ones it does not know.
/// Flags in the high 32 bits change how the file must be read: a reader refuses unknown ones.
pub const FLAGS_REQUIRED_MASK: u64 = 0xFFFF_FFFF_0000_0000;
/// Required-feature flags this build understands (none yet).
pub const FLAGS_REQUIRED_KNOWN: u64 = 0;

/// The fixed file header at offset 0 (192 bytes, three cache lines).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct Header {
    /// [`MAGIC`].
    pub magic: [u8; 8],
    /// Format version ([`FORMAT_VERSION`] when written by this build).
    pub version: u32,
    /// `size_of::<Header>()` = 192; lets a later version grow the header.
    pub header_len: u32,
    /// [`FLAG_REDUCED`] and friends.
    pub flags: u64,
    /// Joints per neuron.
    pub dof: u32,
    /// Entries in the section table.
    pub section_count: u32,
    /// Byte offset of the section table (= `header_len`).
    pub section_table_offset: u64,
    /// Neurons `n`.
    pub n_neurons: u64,
    /// Undirected edges `m`.
    pub n_edges: u64,
    /// Total file length in bytes (catches truncation before anything else).
    pub file_len: u64,
    /// Model kind name (`gng`, `gamma-som`, ...), UTF-8, zero-padded.
    pub model_kind: [u8; 16],
    /// Fingerprint of the model's parameters (see [`fingerprint`]).
    pub params_digest: [u8; 32],
    /// Fingerprint of the training data.
    pub data_digest: [u8; 32],
    /// Creation time, milliseconds since the Unix epoch.
    pub created_unix_ms: u64,
    /// Graph version number chosen by the trainer (monotone per deployment).
    pub graph_version: u64,
    /// CRC-32 (IEEE) of every byte from `header_len` to the end of the file.
    pub payload_crc32: u32,
    /// CRC-32 of the header with this field set to zero.
    pub header_crc32: u32,
    /// Zero.
    pub reserved: [u8; 24],
}

/// Size of [`Header`] in bytes.
pub const HEADER_LEN: usize = std::mem::size_of::<Header>();
const _: () = assert!(HEADER_LEN == 192);

/// One entry of the section table (32 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct SectionEntry {
    /// A [`SectionKind`] code; unknown codes are skipped by readers.
    pub kind: u32,
    /// Bytes per element.
    pub elem_size: u32,
    /// Byte offset from the start of the file, a multiple of [`SECTION_ALIGN`].
    pub offset: u64,
    /// Length in bytes (= `count · elem_size`).
    pub len: u64,
    /// Number of elements.
    pub count: u64,
}

/// Size of [`SectionEntry`] in bytes.
pub const SECTION_ENTRY_LEN: usize = std::mem::size_of::<SectionEntry>();
const _: () = assert!(SECTION_ENTRY_LEN == 32);

/// A conservative bound of the volume the tool sweeps along one edge: every
/// point of the tool, at every configuration on the straight joint segment
/// between the edge's two neurons, lies inside the capsule with axis `a`–`b`
/// and radius `radius` (metres, robot base frame).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct EdgeSweep {
    /// Tool reference point at the lower-index neuron.
    pub a: [f32; 3],
    /// Capsule radius: tool ball radius + deviation of the reference point from `a`–`b` + f32 margin.
    pub radius: f32,
    /// Tool reference point at the higher-index neuron.
    pub b: [f32; 3],
    /// The deviation part of `radius` alone (how curved the tool path is), for diagnostics.
    pub deviation: f32,
}
const _: () = assert!(std::mem::size_of::<EdgeSweep>() == 32);

/// The tool at one neuron: reference point and the radius of a ball around it
/// that holds the tool's collision shape.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct ToolBall {
    /// Reference point (metres, base frame).
    pub p: [f32; 3],
    /// Ball radius (metres).
    pub radius: f32,
}
const _: () = assert!(std::mem::size_of::<ToolBall>() == 16);

/// What the whole-arm sections (`arm-info`, `edge-arm-box`, `edge-arm-free`)
/// were computed for (one record, 64 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct ArmInfo {
    /// Fingerprint of the robot's collision model and the scene the
    /// `edge-arm-free` flags were computed against (`plan::check::arm_digest`).
    pub digest: [u8; 32],
    /// Capsules per edge in `edge-arm-box` (the robot's capsule count).
    pub n_capsules: u32,
    /// Margin of the exact check behind `edge-arm-free` (metres): a
    /// configuration closer than this to an obstacle counted as colliding.
    pub margin_m: f32,
    /// Edges whose flag is 0 (collide with the scene).
    pub n_blocked: u32,
    /// Zero.
    pub reserved: [u8; 20],
}
const _: () = assert!(std::mem::size_of::<ArmInfo>() == 64);

/// What the hub labels were built on (one record, 64 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct LabelInfo {
    /// 1 if the labels' graph leaves out the edges whose `edge-arm-free` flag is 0.
    pub without_arm_blocked: u32,
    /// Bit 0: hop labels present; bit 1: landmark rows (length metric) present.
    pub metrics: u32,
    /// Landmarks per row of the `landmarks` section.
    pub landmarks: u32,
    /// Zero.
    pub reserved: [u32; 13],
}
const _: () = assert!(std::mem::size_of::<LabelInfo>() == 64);

/// The workspace grid of the workspace-to-roadmap map (sections
/// `map-info`, `map-cell-offsets`, `map-cell-edges`; one record, 64 bytes).
/// Cell `(i, j, k)` (index `i + dims[0]·(j + dims[1]·k)`) is the box
/// `origin + cell_m·[i, i+1) × [j, j+1) × [k, k+1)`; its list holds every
/// edge whose `edge-arm-box` boxes (any capsule) meet it. A point
/// `x` lies in cell `floor((x − origin) / cell_m)` per axis, clamped to the
/// grid; the grid holds every stored box, so clamping loses nothing.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct MapInfo {
    /// Corner of cell (0, 0, 0) (metres, base frame).
    pub origin: [f32; 3],
    /// Cell edge length (metres).
    pub cell_m: f32,
    /// Cells per axis.
    pub dims: [u32; 3],
    /// Entries of `map-cell-edges` (= the last offset).
    pub n_entries: u32,
    /// Zero.
    pub reserved: [u32; 8],
}
const _: () = assert!(std::mem::size_of::<MapInfo>() == 64);

/// One hop-label entry as stored in the file (8 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct LabelEntry {
    /// Rank of the hub (index into the hub order).
    pub hub: u32,
    /// Hops to the hub.
    pub dist: u16,
    /// Index in the node's neighbour list of the neighbour one hop closer to
    /// the hub; [`SELF_SLOT`] for the hub's own entry.
    pub slot: u8,
    /// Zero.
    pub pad: u8,
}
const _: () = assert!(std::mem::size_of::<LabelEntry>() == 8);

/// [`LabelEntry::slot`] of a hub's entry for itself.
pub const SELF_SLOT: u8 = u8::MAX;

/// Axis-aligned box `[min x, min y, min z, max x, max y, max z]` (metres, base frame).
pub type Aabb = [f32; 6];

/// What a section holds. Codes are stable across versions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SectionKind {
    /// `f32 × n·dof`: neuron weights, row-major (radians).
    Weights,
    /// `u32 × (n+1)`: CSR offsets into the neighbour array.
    CsrOffsets,
    /// `u32 × 2m`: concatenated neighbour lists, each strictly ascending.
    CsrNeighbors,
    /// `u32 × 2m`: undirected edge id of each CSR entry (parallel to `CsrNeighbors`).
    CsrEdge,
    /// `[u32; 2] × m`: undirected edges `[min, max]`, strictly ascending; the edge id is the index.
    Edges,
    /// `f32 × m`: Chebyshev length of each edge (radians).
    EdgeLength,
    /// [`EdgeSweep`] `× m`: tool swept-volume bound of each edge.
    EdgeSweep,
    /// [`ToolBall`] `× n`: tool position and bounding radius at each neuron.
    ToolBall,
    /// `u32 × n`: kd-tree order → neuron index (a permutation).
    KdPerm,
    /// `u8 × n`: split dimension of each kd-tree node.
    KdSplit,
    /// `f32 × n·dof`: the weights in kd-tree order (for cache-friendly search).
    KdPoints,
    /// UTF-8 JSON: model parameters and provenance (optional, informative).
    MetaJson,
    /// [`ArmInfo`] `× 1`: what the whole-arm sections were computed for (optional).
    ArmInfo,
    /// [`Aabb`] `× m·c` (c = `ArmInfo::n_capsules`): for edge `e` and capsule `k`,
    /// entry `e·c + k` holds every point of capsule `k` at every configuration
    /// on the edge's straight joint segment (optional).
    EdgeArmBox,
    /// `u8 × m`: 1 if the whole arm along the edge is free of the scene named by
    /// `ArmInfo::digest` (conservative check), 0 if not (optional).
    EdgeArmFree,
    /// [`LabelInfo`] `× 1`: what the hub labels were built on (optional, version 2).
    LabelInfo,
    /// `u32 × n`: hub rank → neuron (a permutation).
    HubOrder,
    /// `u32 × (n+1)`: offsets of each neuron's hop label.
    LabelHopOffsets,
    /// `LabelEntry × count` (8 bytes: hub rank u32, hops u16, parent slot u8, 0): hop labels.
    LabelHopEntries,
    /// `f32 × n·L` (L = `LabelInfo::landmarks`): joint-space length from each
    /// landmark to each neuron, row per neuron (`+inf`: unreachable).
    Landmarks,
    /// `[u32; 2] × count` (count = the hop entries'): for hop entry `i` of
    /// neuron `v`, `[j, u]`: `u` is the neighbour one hop closer to the hub
    /// (the entry's parent slot) and `j` the index of `u`'s entry for the same
    /// hub; `[i, v]` for a hub's own entry. A path unpacks with one load per
    /// hop (optional; without it the reader finds each parent entry by a scan).
    LabelHopWalk,
    /// [`MapInfo`] `× 1`: the workspace grid of the workspace-to-roadmap map (optional).
    MapInfo,
    /// `u32 × (cells + 1)`: offsets of each cell's edge list in `map-cell-edges`.
    MapCellOffsets,
    /// `u32 × entries`: per cell, strictly ascending, the edges whose swept
    /// boxes meet the cell.
    MapCellEdges,
}

impl SectionKind {
    /// Every kind this build knows.
    pub const ALL: [SectionKind; 24] = [
        SectionKind::Weights,
        SectionKind::CsrOffsets,
        SectionKind::CsrNeighbors,
        SectionKind::CsrEdge,
        SectionKind::Edges,
        SectionKind::EdgeLength,
        SectionKind::EdgeSweep,
        SectionKind::ToolBall,
        SectionKind::KdPerm,
        SectionKind::KdSplit,
        SectionKind::KdPoints,
        SectionKind::MetaJson,
        SectionKind::ArmInfo,
        SectionKind::EdgeArmBox,
        SectionKind::EdgeArmFree,
        SectionKind::LabelInfo,
        SectionKind::HubOrder,
        SectionKind::LabelHopOffsets,
        SectionKind::LabelHopEntries,
        SectionKind::Landmarks,
        SectionKind::LabelHopWalk,
        SectionKind::MapInfo,
        SectionKind::MapCellOffsets,
        SectionKind::MapCellEdges,
    ];

    /// The stable on-disk code.
    pub fn code(self) -> u32 {
        match self {
            SectionKind::Weights => 1,
            SectionKind::CsrOffsets => 2,
            SectionKind::CsrNeighbors => 3,
            SectionKind::CsrEdge => 4,
            SectionKind::Edges => 5,
            SectionKind::EdgeLength => 6,
            SectionKind::EdgeSweep => 7,
            SectionKind::ToolBall => 8,
            SectionKind::KdPerm => 9,
            SectionKind::KdSplit => 10,
            SectionKind::KdPoints => 11,
            SectionKind::MetaJson => 100,
            SectionKind::ArmInfo => 12,
            SectionKind::EdgeArmBox => 13,
            SectionKind::EdgeArmFree => 14,
            SectionKind::LabelInfo => 15,
            SectionKind::HubOrder => 16,
            SectionKind::LabelHopOffsets => 17,
            SectionKind::LabelHopEntries => 18,
            SectionKind::Landmarks => 19,
            SectionKind::LabelHopWalk => 20,
            SectionKind::MapInfo => 21,
            SectionKind::MapCellOffsets => 22,
            SectionKind::MapCellEdges => 23,
        }
    }

    /// The kind of a code, `None` for codes this build does not know.
    pub fn from_code(code: u32) -> Option<SectionKind> {
        SectionKind::ALL.into_iter().find(|k| k.code() == code)
    }

    /// Bytes per element.
    pub fn elem_size(self) -> u32 {
        match self {
            SectionKind::Weights
            | SectionKind::CsrOffsets
            | SectionKind::CsrNeighbors
            | SectionKind::CsrEdge
            | SectionKind::EdgeLength
            | SectionKind::KdPerm
            | SectionKind::KdPoints => 4,
            SectionKind::Edges => 8,
            SectionKind::EdgeSweep => 32,
            SectionKind::ToolBall => 16,
            SectionKind::KdSplit | SectionKind::MetaJson | SectionKind::EdgeArmFree => 1,
            SectionKind::ArmInfo | SectionKind::LabelInfo | SectionKind::MapInfo => 64,
            SectionKind::MapCellOffsets | SectionKind::MapCellEdges => 4,
            SectionKind::EdgeArmBox => 24,
            SectionKind::HubOrder | SectionKind::LabelHopOffsets | SectionKind::Landmarks => 4,
            SectionKind::LabelHopEntries | SectionKind::LabelHopWalk => 8,
        }
    }

    /// Whether a version-1 reader needs it.
    pub fn required(self) -> bool {
        !matches!(
            self,
            SectionKind::MetaJson
                | SectionKind::ArmInfo
                | SectionKind::EdgeArmBox
                | SectionKind::EdgeArmFree
                | SectionKind::LabelInfo
                | SectionKind::HubOrder
                | SectionKind::LabelHopOffsets
                | SectionKind::LabelHopEntries
                | SectionKind::Landmarks
                | SectionKind::LabelHopWalk
                | SectionKind::MapInfo
                | SectionKind::MapCellOffsets
                | SectionKind::MapCellEdges
        )
    }

    /// Short name for messages and `inspect`.
    pub fn name(self) -> &'static str {
        match self {
            SectionKind::Weights => "weights",
            SectionKind::CsrOffsets => "csr-offsets",
            SectionKind::CsrNeighbors => "csr-neighbors",
            SectionKind::CsrEdge => "csr-edge",
            SectionKind::Edges => "edges",
            SectionKind::EdgeLength => "edge-length",
            SectionKind::EdgeSweep => "edge-sweep",
            SectionKind::ToolBall => "tool-ball",
            SectionKind::KdPerm => "kd-perm",
            SectionKind::KdSplit => "kd-split",
            SectionKind::KdPoints => "kd-points",
            SectionKind::MetaJson => "meta-json",
            SectionKind::ArmInfo => "arm-info",
            SectionKind::EdgeArmBox => "edge-arm-box",
            SectionKind::EdgeArmFree => "edge-arm-free",
            SectionKind::LabelInfo => "label-info",
            SectionKind::HubOrder => "hub-order",
            SectionKind::LabelHopOffsets => "label-hop-offsets",
            SectionKind::LabelHopEntries => "label-hop-entries",
            SectionKind::Landmarks => "landmarks",
            SectionKind::LabelHopWalk => "label-hop-walk",
            SectionKind::MapInfo => "map-info",
            SectionKind::MapCellOffsets => "map-cell-offsets",
            SectionKind::MapCellEdges => "map-cell-edges",
        }
    }
}

impl std::fmt::Display for SectionKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Round `x` up to a multiple of [`SECTION_ALIGN`].
pub fn align_up(x: usize) -> usize {
    x.div_ceil(SECTION_ALIGN) * SECTION_ALIGN
}

/// CRC-32 of a header with its `header_crc32` field taken as zero.
pub fn header_crc(h: &Header) -> u32 {
    let mut h = *h;
    h.header_crc32 = 0;
    crc32fast::hash(bytemuck::bytes_of(&h))
}

/// Recomputes both checksums of a file image in place (header fields `file_len`
/// and the CRCs), so that a deliberately edited image reaches the structural
/// checks. For tests, fuzzing and repair tools; does nothing to images shorter
/// than a header.
pub fn reseal(bytes: &mut [u8]) {
    if bytes.len() < HEADER_LEN {
        return;
    }
    let mut h: Header = bytemuck::pod_read_unaligned(&bytes[..HEADER_LEN]);
    let start = (h.header_len as usize).clamp(HEADER_LEN, bytes.len());
    h.file_len = bytes.len() as u64;
    h.payload_crc32 = crc32fast::hash(&bytes[start..]);
    h.header_crc32 = header_crc(&h);
    bytes[..HEADER_LEN].copy_from_slice(bytemuck::bytes_of(&h));
}

/// A 256-bit fingerprint of `bytes` (four independent FNV-1a-64 lanes over the
/// bytes, each lane with its own basis, finished with a mix). It identifies
/// parameters and data sets ("is this the same training data?"); it is not a
/// cryptographic hash and must not be used against an adversary.
pub fn fingerprint(bytes: &[u8]) -> [u8; 32] {
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    let mut lanes: [u64; 4] = [
        0xcbf2_9ce4_8422_2325,
        0x84222325_cbf29ce4,
        0x9e37_79b9_7f4a_7c15,
        0xd6e8_feb8_6659_fd93,
    ];
    for (i, &b) in bytes.iter().enumerate() {
        let l = &mut lanes[i & 3];
        *l ^= b as u64;
        *l = l.wrapping_mul(PRIME);
    }
    let mut out = [0u8; 32];
    for (k, l) in lanes.iter().enumerate() {
        // splitmix64 finaliser: spreads the lane over all bits, mixes in the length.
        let mut z = l ^ (bytes.len() as u64).rotate_left(k as u32 * 16);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        out[k * 8..k * 8 + 8].copy_from_slice(&z.to_le_bytes());
    }
    out
}

/// The model kind field as text (up to the first zero byte; lossy for invalid UTF-8).
pub fn model_kind_str(field: &[u8; 16]) -> String {
    let end = field.iter().position(|&b| b == 0).unwrap_or(field.len());
    String::from_utf8_lossy(&field[..end]).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_round_trip_their_codes() {
        for k in SectionKind::ALL {
            assert_eq!(SectionKind::from_code(k.code()), Some(k));
        }
        assert_eq!(SectionKind::from_code(0), None);
        assert_eq!(SectionKind::from_code(9999), None);
    }

    #[test]
    fn fingerprint_differs_for_different_input() {
        assert_ne!(fingerprint(b"abc"), fingerprint(b"abd"));
        assert_ne!(fingerprint(b""), fingerprint(b"\0"));
        assert_eq!(fingerprint(b"abc"), fingerprint(b"abc"));
    }

    #[test]
    fn align_up_rounds_to_cache_lines() {
        assert_eq!(align_up(0), 0);
        assert_eq!(align_up(1), 64);
        assert_eq!(align_up(64), 64);
        assert_eq!(align_up(65), 128);
    }
}
