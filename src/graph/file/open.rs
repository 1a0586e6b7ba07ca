//! Opening a `.sonn` file: map it, validate it once, then read it in place.
//!
//! Every check that the accessors rely on happens in [`GraphFile::open`]; after
//! it, slices are handed out without further checks beyond Rust's own bounds
//! checks, which by construction never fire.

use std::ops::Range;
use std::path::{Path, PathBuf};

use super::format::{
    header_crc, model_kind_str, Aabb, ArmInfo, EdgeSweep, Header, LabelInfo, SectionEntry,
    SectionKind, ToolBall, FLAGS_REQUIRED_KNOWN, FLAGS_REQUIRED_MASK, FLAG_REDUCED, HEADER_LEN,
    MAGIC, MAX_DOF, MAX_READ_VERSION, MIN_READ_VERSION, SECTION_ALIGN, SECTION_ENTRY_LEN,
};
use super::kdtree::{self, KdError};

/// Why a `.sonn` file was refused. One variant per defect class, so that the
/// service and tests can tell them apart; every message says what to do.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    /// The hub-label sections are inconsistent.
    #[error("hub labels are invalid: {reason}; re-export the file")]
    Labels {
        /// What is wrong.
        reason: &'static str,
    },
    /// The whole-arm sections are inconsistent.
    #[error("whole-arm sections are invalid: {reason}; re-export the file")]
    ArmSections {
        /// What is wrong.
        reason: &'static str,
    },
    /// The file could not be opened, read or mapped.
    #[error("cannot {op} {path}: {source}")]
    Io {
        /// What was being done.
        op: &'static str,
        /// The file.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// The file is shorter than its header says (or than a header).
    #[error("the file is truncated: {actual} bytes, but {expected} are needed; it was cut short, re-export it")]
    Truncated {
        /// Bytes needed.
        expected: u64,
        /// Bytes present.
        actual: u64,
    },
    /// The file is longer than its header says.
    #[error("the file has {actual} bytes but its header says {expected}; it was appended to or is not one file, re-export it")]
    TrailingBytes {
        /// Bytes the header declares.
        expected: u64,
        /// Bytes present.
        actual: u64,
    },
    /// Not a `.sonn` file.
    #[error("not a .sonn graph file (magic {found:02x?}, expected \"SONNGRPH\"); pass a file written by `sonnplan export`")]
    BadMagic {
        /// The first 8 bytes.
        found: [u8; 8],
    },
    /// A format version this build cannot read.
    #[error(
        "format version {found} is not supported: this build reads versions {min}..={max}; {hint}"
    )]
    UnsupportedVersion {
        /// The file's version.
        found: u32,
        /// Oldest readable.
        min: u32,
        /// Newest readable.
        max: u32,
        /// What to do.
        hint: &'static str,
    },
    /// The header's own checksum does not match.
    #[error("header checksum mismatch (stored {stored:#010x}, computed {computed:#010x}): the header is corrupted, re-export the file")]
    HeaderChecksum {
        /// Stored CRC.
        stored: u32,
        /// Computed CRC.
        computed: u32,
    },
    /// The payload checksum does not match.
    #[error("payload checksum mismatch (stored {stored:#010x}, computed {computed:#010x}): the file is corrupted, re-export it")]
    PayloadChecksum {
        /// Stored CRC.
        stored: u32,
        /// Computed CRC.
        computed: u32,
    },
    /// A header field is out of its allowed range.
    #[error("header field `{field}` = {value} is invalid: {expected}")]
    BadHeader {
        /// The field.
        field: &'static str,
        /// Its value.
        value: u64,
        /// What is allowed.
        expected: &'static str,
    },
    /// The file needs a feature this build does not have.
    #[error("the file needs features this build lacks (flags {flags:#x}); upgrade sonnplan")]
    UnknownRequiredFlags {
        /// The unknown required flags.
        flags: u64,
    },
    /// A section reaches past the end of the file or overlaps the header/table.
    #[error("section {kind} (offset {offset}, {len} bytes) lies outside the payload of a {file_len}-byte file")]
    SectionOutOfBounds {
        /// Section kind code or name.
        kind: String,
        /// Its offset.
        offset: u64,
        /// Its length.
        len: u64,
        /// File length.
        file_len: u64,
    },
    /// A section does not start on a 64-byte boundary.
    #[error("section {kind} starts at offset {offset}, not a multiple of {SECTION_ALIGN}")]
    SectionMisaligned {
        /// Section kind.
        kind: String,
        /// Its offset.
        offset: u64,
    },
    /// Two sections share bytes.
    #[error("sections {a} and {b} overlap")]
    SectionOverlap {
        /// One section.
        a: String,
        /// The other.
        b: String,
    },
    /// A required section is absent.
    #[error("required section {0} is missing")]
    SectionMissing(SectionKind),
    /// A section kind appears twice.
    #[error("section {0} appears more than once")]
    SectionDuplicate(SectionKind),
    /// A section has the wrong element size, count or byte length.
    #[error("section {kind} has {count} elements of {elem_size} bytes in {len} bytes, expected {expected} elements of {expected_elem_size} bytes")]
    SectionSize {
        /// Section kind.
        kind: SectionKind,
        /// Declared element count.
        count: u64,
        /// Declared element size.
        elem_size: u32,
        /// Declared byte length.
        len: u64,
        /// Expected element count.
        expected: u64,
        /// Expected element size.
        expected_elem_size: u32,
    },
    /// CSR offsets do not start at 0, decrease, or do not end at `2m`.
    #[error("CSR offsets are inconsistent at neuron {neuron}: {reason}")]
    BadOffsets {
        /// Where.
        neuron: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// A neighbour or edge index names a neuron that does not exist.
    #[error("{what} at entry {entry} names neuron {index}, but there are only {n}")]
    IndexOutOfRange {
        /// Which array.
        what: &'static str,
        /// Entry.
        entry: usize,
        /// The index.
        index: u64,
        /// Neuron count.
        n: usize,
    },
    /// A neighbour list is not strictly ascending (unsorted or duplicate).
    #[error("neighbour list of neuron {neuron} is not strictly ascending")]
    NotAscending {
        /// The neuron.
        neuron: usize,
    },
    /// A neuron is its own neighbour.
    #[error("neuron {neuron} is its own neighbour")]
    SelfLoop {
        /// The neuron.
        neuron: usize,
    },
    /// The edge list, the CSR and the CSR→edge index disagree.
    #[error("edge data is inconsistent at {what} {entry}: {reason}")]
    EdgeMismatch {
        /// Which array.
        what: &'static str,
        /// Entry.
        entry: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// A value is NaN or infinite.
    #[error("section {section} has a non-finite value at element {index}")]
    NonFinite {
        /// Section.
        section: SectionKind,
        /// Element index.
        index: usize,
    },
    /// A length or radius is negative.
    #[error("section {section} has a negative value at element {index}")]
    Negative {
        /// Section.
        section: SectionKind,
        /// Element index.
        index: usize,
    },
    /// The nearest-neighbour index is not valid.
    #[error("nearest-neighbour index invalid: {0}")]
    KdTree(#[from] KdError),
    /// The meta section is not UTF-8.
    #[error("the meta-json section is not valid UTF-8")]
    MetaNotUtf8,
    /// The graph's joint count differs from the robot's.
    #[error("the graph has {file} joints per neuron but the robot has {expected}: it was trained for another robot")]
    DofMismatch {
        /// The file's dof.
        file: usize,
        /// The robot's.
        expected: usize,
    },
}

/// What to check beyond the file itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ReadOptions {
    /// Refuse the file unless its dof equals this (the robot's joint count).
    pub expect_dof: Option<usize>,
}

#[derive(Debug, Clone, Default)]
struct Sections {
    weights: Range<usize>,
    offsets: Range<usize>,
    neighbors: Range<usize>,
    csr_edge: Range<usize>,
    edges: Range<usize>,
    edge_length: Range<usize>,
    edge_sweep: Range<usize>,
    tool_ball: Range<usize>,
    kd_perm: Range<usize>,
    kd_split: Range<usize>,
    kd_points: Range<usize>,
    meta_json: Option<Range<usize>>,
    arm_info: Option<Range<usize>>,
    edge_arm_box: Option<Range<usize>>,
    edge_arm_free: Option<Range<usize>>,
    label_info: Option<Range<usize>>,
    hub_order: Option<Range<usize>>,
    label_offsets: Option<Range<usize>>,
    label_entries: Option<Range<usize>>,
    landmarks: Option<Range<usize>>,
}

/// A validated, memory-mapped `.sonn` graph. Cheap to query; `Send + Sync`.
pub struct GraphFile {
    /// The file (or, for [`GraphFile::from_bytes`], an anonymous copy): page-aligned.
    map: memmap2::Mmap,
    /// Hot-path section starts in 4-byte words of the whole mapping.
    off32: usize,
    nb32: usize,
    ce32: usize,
    w32: usize,
    header: Header,
    sec: Sections,
    unknown_sections: usize,
    path: Option<PathBuf>,
    dof: usize,
    n: usize,
}

impl std::fmt::Debug for GraphFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GraphFile")
            .field("path", &self.path)
            .field("dof", &self.dof)
            .field("n_neurons", &self.n)
            .field("n_edges", &self.header.n_edges)
            .field("graph_version", &self.header.graph_version)
            .finish()
    }
}

impl GraphFile {
    /// Maps and validates `path`.
    pub fn open(path: impl AsRef<Path>) -> Result<GraphFile, OpenError> {
        GraphFile::open_with(path, ReadOptions::default())
    }

    /// Maps and validates `path`, with extra expectations (the robot's dof).
    pub fn open_with(path: impl AsRef<Path>, opts: ReadOptions) -> Result<GraphFile, OpenError> {
        let path = path.as_ref();
        let io = |op: &'static str| {
            move |source| OpenError::Io {
                op,
                path: path.to_path_buf(),
                source,
            }
        };
        let file = std::fs::File::open(path).map_err(io("open"))?;
        let len = file.metadata().map_err(io("stat"))?.len();
        if len < HEADER_LEN as u64 {
            return Err(OpenError::Truncated {
                expected: HEADER_LEN as u64,
                actual: len,
            });
        }
        // SAFETY: the mapping is read-only and we only ever read it through
        // `&[u8]`. The one hazard of a file mapping is another process changing
        // or truncating the file while it is mapped (a truncation turns reads
        // into SIGBUS). sonnplan never does that: the trainer writes every graph
        // to a fresh temporary file and renames it into place (`write.rs`), so a
        // published inode is never modified; a rename or unlink of the name keeps
        // our inode alive. Files are 0600, so only the owning user could break
        // this rule, by hand.
        let map =
            unsafe { memmap2::MmapOptions::new().populate().map(&file) }.map_err(io("map"))?;
        GraphFile::validate(map, Some(path.to_path_buf()), opts)
    }

    /// Validates an image held in memory (copied into an aligned buffer). For
    /// tests, fuzzing, and images received other than as files.
    pub fn from_bytes(bytes: &[u8], opts: ReadOptions) -> Result<GraphFile, OpenError> {
        if bytes.len() < HEADER_LEN {
            return Err(OpenError::Truncated {
                expected: HEADER_LEN as u64,
                actual: bytes.len() as u64,
            });
        }
        // An anonymous mapping: page-aligned like a file mapping, so one code path reads both.
        let io = |op: &'static str| {
            move |source| OpenError::Io {
                op,
                path: PathBuf::from("<memory>"),
                source,
            }
        };
        let mut m = memmap2::MmapMut::map_anon(bytes.len()).map_err(io("map anonymous memory"))?;
        m.copy_from_slice(bytes);
        let map = m.make_read_only().map_err(io("protect anonymous memory"))?;
        GraphFile::validate(map, None, opts)
    }

    fn validate(
        map: memmap2::Mmap,
        path: Option<PathBuf>,
        opts: ReadOptions,
    ) -> Result<GraphFile, OpenError> {
        let bytes: &[u8] = &map;
        let file_len = bytes.len() as u64;
        if bytes.len() < HEADER_LEN {
            return Err(OpenError::Truncated {
                expected: HEADER_LEN as u64,
                actual: file_len,
            });
        }
        let h: Header = bytemuck::pod_read_unaligned(&bytes[..HEADER_LEN]);
        if h.magic != MAGIC {
            return Err(OpenError::BadMagic { found: h.magic });
        }
        if !(MIN_READ_VERSION..=MAX_READ_VERSION).contains(&h.version) {
            return Err(OpenError::UnsupportedVersion {
                found: h.version,
                min: MIN_READ_VERSION,
                max: MAX_READ_VERSION,
                hint: if h.version > MAX_READ_VERSION {
                    "the file is newer than this build: upgrade sonnplan"
                } else {
                    "the file is too old: re-export it with this build"
                },
            });
        }
        let computed = header_crc(&h);
        if computed != h.header_crc32 {
            return Err(OpenError::HeaderChecksum {
                stored: h.header_crc32,
                computed,
            });
        }
        if h.file_len > file_len {
            return Err(OpenError::Truncated {
                expected: h.file_len,
                actual: file_len,
            });
        }
        if h.file_len < file_len {
            return Err(OpenError::TrailingBytes {
                expected: h.file_len,
                actual: file_len,
            });
        }
        if !h.file_len.is_multiple_of(SECTION_ALIGN as u64) {
            return Err(OpenError::BadHeader {
                field: "file_len",
                value: h.file_len,
                expected: "a multiple of 64 (the last section is padded)",
            });
        }
        if h.header_len as usize != HEADER_LEN {
            return Err(OpenError::BadHeader {
                field: "header_len",
                value: h.header_len as u64,
                expected: "192 in version 1",
            });
        }
        let unknown_required = h.flags & FLAGS_REQUIRED_MASK & !FLAGS_REQUIRED_KNOWN;
        if unknown_required != 0 {
            return Err(OpenError::UnknownRequiredFlags {
                flags: unknown_required,
            });
        }
        if h.dof == 0 || h.dof > MAX_DOF {
            return Err(OpenError::BadHeader {
                field: "dof",
                value: h.dof as u64,
                expected: "1..=64",
            });
        }
        if h.n_neurons == 0 || h.n_neurons >= u32::MAX as u64 {
            return Err(OpenError::BadHeader {
                field: "n_neurons",
                value: h.n_neurons,
                expected: "1..2^32-1",
            });
        }
        if h.n_edges >= (u32::MAX / 2) as u64 {
            return Err(OpenError::BadHeader {
                field: "n_edges",
                value: h.n_edges,
                expected: "< 2^31",
            });
        }
        if h.section_table_offset != HEADER_LEN as u64 {
            return Err(OpenError::BadHeader {
                field: "section_table_offset",
                value: h.section_table_offset,
                expected: "192 (right after the header)",
            });
        }
        if h.section_count > 1024 {
            return Err(OpenError::BadHeader {
                field: "section_count",
                value: h.section_count as u64,
                expected: "at most 1024",
            });
        }
        let table_end = HEADER_LEN + h.section_count as usize * SECTION_ENTRY_LEN;
        if table_end > bytes.len() {
            return Err(OpenError::Truncated {
                expected: table_end as u64,
                actual: file_len,
            });
        }
        let computed = crc32fast::hash(&bytes[HEADER_LEN..]);
        if computed != h.payload_crc32 {
            return Err(OpenError::PayloadChecksum {
                stored: h.payload_crc32,
                computed,
            });
        }

        // Section table: bounds, alignment, no overlap, each known kind once.
        let table: Vec<SectionEntry> = bytes[HEADER_LEN..table_end]
            .chunks_exact(SECTION_ENTRY_LEN)
            .map(bytemuck::pod_read_unaligned)
            .collect();
        let name = |e: &SectionEntry| match SectionKind::from_code(e.kind) {
            Some(k) => k.name().to_string(),
            None => format!("#{}", e.kind),
        };
        let mut spans: Vec<(u64, u64, String)> = Vec::with_capacity(table.len());
        for e in &table {
            if e.offset % SECTION_ALIGN as u64 != 0 {
                return Err(OpenError::SectionMisaligned {
                    kind: name(e),
                    offset: e.offset,
                });
            }
            let end = e.offset.checked_add(e.len);
            if e.offset < table_end as u64 || end.is_none_or(|end| end > file_len) {
                return Err(OpenError::SectionOutOfBounds {
                    kind: name(e),
                    offset: e.offset,
                    len: e.len,
                    file_len,
                });
            }
            if e.len > 0 {
                spans.push((e.offset, e.offset + e.len, name(e)));
            }
        }
        spans.sort();
        for w in spans.windows(2) {
            if w[1].0 < w[0].1 {
                return Err(OpenError::SectionOverlap {
                    a: w[0].2.clone(),
                    b: w[1].2.clone(),
                });
            }
        }

        let (n, m, dof) = (h.n_neurons, h.n_edges, h.dof as u64);
        let mut found: [Option<Range<usize>>; SectionKind::ALL.len()] = Default::default();
        let mut unknown_sections = 0;
        for e in &table {
            let Some(kind) = SectionKind::from_code(e.kind) else {
                unknown_sections += 1; // a later version's optional data: skip it
                continue;
            };
            let slot = SectionKind::ALL
                .iter()
                .position(|&k| k == kind)
                .unwrap_or(0);
            if found[slot].is_some() {
                return Err(OpenError::SectionDuplicate(kind));
            }
            let expected = match kind {
                SectionKind::Weights | SectionKind::KdPoints => n * dof,
                SectionKind::CsrOffsets => n + 1,
                SectionKind::CsrNeighbors | SectionKind::CsrEdge => 2 * m,
                SectionKind::Edges | SectionKind::EdgeLength | SectionKind::EdgeSweep => m,
                SectionKind::ToolBall | SectionKind::KdPerm | SectionKind::KdSplit => n,
                SectionKind::MetaJson
                | SectionKind::EdgeArmBox
                | SectionKind::LabelHopEntries
                | SectionKind::Landmarks => e.count,
                SectionKind::ArmInfo | SectionKind::LabelInfo => 1,
                SectionKind::HubOrder => n,
                SectionKind::LabelHopOffsets => n + 1,
                SectionKind::EdgeArmFree => m,
            };
            let es = kind.elem_size();
            if e.elem_size != es || e.count != expected || e.len != expected * es as u64 {
                return Err(OpenError::SectionSize {
                    kind,
                    count: e.count,
                    elem_size: e.elem_size,
                    len: e.len,
                    expected,
                    expected_elem_size: es,
                });
            }
            found[slot] = Some(e.offset as usize..(e.offset + e.len) as usize);
        }
        let mut get = |k: SectionKind| -> Result<Range<usize>, OpenError> {
            let slot = SectionKind::ALL.iter().position(|&x| x == k).unwrap_or(0);
            found[slot].take().ok_or(OpenError::SectionMissing(k))
        };
        let sec = Sections {
            weights: get(SectionKind::Weights)?,
            offsets: get(SectionKind::CsrOffsets)?,
            neighbors: get(SectionKind::CsrNeighbors)?,
            csr_edge: get(SectionKind::CsrEdge)?,
            edges: get(SectionKind::Edges)?,
            edge_length: get(SectionKind::EdgeLength)?,
            edge_sweep: get(SectionKind::EdgeSweep)?,
            tool_ball: get(SectionKind::ToolBall)?,
            kd_perm: get(SectionKind::KdPerm)?,
            kd_split: get(SectionKind::KdSplit)?,
            kd_points: get(SectionKind::KdPoints)?,
            meta_json: get(SectionKind::MetaJson).ok(),
            arm_info: get(SectionKind::ArmInfo).ok(),
            edge_arm_box: get(SectionKind::EdgeArmBox).ok(),
            edge_arm_free: get(SectionKind::EdgeArmFree).ok(),
            label_info: get(SectionKind::LabelInfo).ok(),
            hub_order: get(SectionKind::HubOrder).ok(),
            label_offsets: get(SectionKind::LabelHopOffsets).ok(),
            label_entries: get(SectionKind::LabelHopEntries).ok(),
            landmarks: get(SectionKind::Landmarks).ok(),
        };

        let gf = GraphFile {
            off32: sec.offsets.start / 4,
            nb32: sec.neighbors.start / 4,
            ce32: sec.csr_edge.start / 4,
            w32: sec.weights.start / 4,
            header: h,
            sec,
            unknown_sections,
            path,
            dof: h.dof as usize,
            n: h.n_neurons as usize,
            map,
        };
        gf.check_contents()?;
        if let Some(d) = opts.expect_dof {
            if d != gf.dof {
                return Err(OpenError::DofMismatch {
                    file: gf.dof,
                    expected: d,
                });
            }
        }
        Ok(gf)
    }

    /// Content checks; sections are known to be in bounds, aligned and sized.
    fn check_contents(&self) -> Result<(), OpenError> {
        let n = self.n;
        let w = self.weights();
        if let Some(i) = w.iter().position(|v| !v.is_finite()) {
            return Err(OpenError::NonFinite {
                section: SectionKind::Weights,
                index: i / self.dof,
            });
        }
        let off = self.offsets();
        let nb = self.all_neighbors();
        if off[0] != 0 {
            return Err(OpenError::BadOffsets {
                neuron: 0,
                reason: "the first offset is not 0",
            });
        }
        if off[n] as usize != nb.len() {
            return Err(OpenError::BadOffsets {
                neuron: n,
                reason: "the last offset is not the neighbour count 2m",
            });
        }
        for i in 0..n {
            if off[i + 1] < off[i] {
                return Err(OpenError::BadOffsets {
                    neuron: i,
                    reason: "offsets decrease",
                });
            }
        }
        for i in 0..n {
            let list = &nb[off[i] as usize..off[i + 1] as usize];
            for (k, &j) in list.iter().enumerate() {
                if j as usize >= n {
                    return Err(OpenError::IndexOutOfRange {
                        what: "neighbour",
                        entry: off[i] as usize + k,
                        index: j as u64,
                        n,
                    });
                }
                if j as usize == i {
                    return Err(OpenError::SelfLoop { neuron: i });
                }
                if k > 0 && list[k - 1] >= j {
                    return Err(OpenError::NotAscending { neuron: i });
                }
            }
        }
        let edges = self.edges();
        for (e, &[a, b]) in edges.iter().enumerate() {
            if a as usize >= n || b as usize >= n {
                return Err(OpenError::IndexOutOfRange {
                    what: "edge",
                    entry: e,
                    index: a.max(b) as u64,
                    n,
                });
            }
            if a >= b {
                return Err(OpenError::EdgeMismatch {
                    what: "edge",
                    entry: e,
                    reason: "not stored as [min, max] with min < max",
                });
            }
            let key = |[a, b]: [u32; 2]| ((a as u64) << 32) | b as u64;
            if e > 0 && key(edges[e - 1]) >= key([a, b]) {
                return Err(OpenError::EdgeMismatch {
                    what: "edge",
                    entry: e,
                    reason: "edges not strictly ascending",
                });
            }
        }
        let ce = self.all_edge_ids();
        for i in 0..n {
            for k in off[i] as usize..off[i + 1] as usize {
                let (j, e) = (nb[k], ce[k] as usize);
                let key = ((i as u32).min(j) as u64) << 32 | (i as u32).max(j) as u64;
                if e >= edges.len() || (((edges[e][0] as u64) << 32) | edges[e][1] as u64) != key {
                    return Err(OpenError::EdgeMismatch {
                        what: "csr-edge entry",
                        entry: k,
                        reason: "does not name the edge between its two neurons",
                    });
                }
            }
        }
        // Each undirected edge is named by exactly two CSR entries: the CSR has 2m
        // entries, all valid and distinct per list, so each edge appears at both ends.
        // Finite / non-negative checks run over the flat f32 views (vectorisable).
        let lens = self.edge_lengths();
        if let Some(i) = lens.iter().position(|l| !l.is_finite()) {
            return Err(OpenError::NonFinite {
                section: SectionKind::EdgeLength,
                index: i,
            });
        }
        if let Some(i) = lens.iter().position(|&l| l < 0.0) {
            return Err(OpenError::Negative {
                section: SectionKind::EdgeLength,
                index: i,
            });
        }
        let sweeps: &[f32] = bytemuck::cast_slice(self.edge_sweeps());
        if let Some(i) = sweeps.iter().position(|v| !v.is_finite()) {
            return Err(OpenError::NonFinite {
                section: SectionKind::EdgeSweep,
                index: i / 8,
            });
        }
        if let Some(i) = self
            .edge_sweeps()
            .iter()
            .position(|s| s.radius < 0.0 || s.deviation < 0.0)
        {
            return Err(OpenError::Negative {
                section: SectionKind::EdgeSweep,
                index: i,
            });
        }
        let balls: &[f32] = bytemuck::cast_slice(self.tool_balls());
        if let Some(i) = balls.iter().position(|v| !v.is_finite()) {
            return Err(OpenError::NonFinite {
                section: SectionKind::ToolBall,
                index: i / 4,
            });
        }
        if let Some(i) = self.tool_balls().iter().position(|t| t.radius < 0.0) {
            return Err(OpenError::Negative {
                section: SectionKind::ToolBall,
                index: i,
            });
        }
        kdtree::validate(
            self.kd_perm(),
            self.kd_split(),
            self.kd_points(),
            w,
            self.dof,
        )?;
        if let Some(r) = &self.sec.meta_json {
            std::str::from_utf8(&self.map[r.clone()]).map_err(|_| OpenError::MetaNotUtf8)?;
        }
        self.check_arm_sections()?;
        self.check_labels()
    }

    /// Hub labels and landmarks: an info record, a permutation as hub order;
    /// label offsets rising to the entry count, entries with hubs strictly
    /// ascending per neuron, hub in range, parent slot within the degree;
    /// landmark rows `n × L`, each value ≥ 0 or +inf.
    fn check_labels(&self) -> Result<(), OpenError> {
        let s = &self.sec;
        let bad = |reason: &'static str| OpenError::Labels { reason };
        let any = s.label_info.is_some()
            || s.hub_order.is_some()
            || s.label_offsets.is_some()
            || s.label_entries.is_some()
            || s.landmarks.is_some();
        if !any {
            return Ok(());
        }
        let Some(info) = self.label_info() else {
            return Err(bad("label sections without label-info"));
        };
        let n = self.n;
        let hops = info.metrics & 1 == 1;
        match (hops, &s.hub_order, &s.label_offsets, &s.label_entries) {
            (false, None, None, None) => {}
            (true, Some(order), Some(o), Some(e)) => {
                let order: &[u32] = self.slice(order);
                let mut seen = vec![false; n];
                for &v in order {
                    if v as usize >= n || std::mem::replace(&mut seen[v as usize], true) {
                        return Err(bad("hub-order is not a permutation of the neurons"));
                    }
                }
                let off: &[u32] = self.slice(o);
                let ent: &[crate::plan::labels::LabelEntry] = self.slice(e);
                if off[0] != 0 || off[n] as usize != ent.len() {
                    return Err(bad("label offsets do not span the entries"));
                }
                let nb = self.offsets();
                let self_slot = crate::plan::labels::SELF_SLOT;
                for v in 0..n {
                    let (a, b) = (off[v] as usize, off[v + 1] as usize);
                    if b < a || b > ent.len() {
                        return Err(bad("label offsets decrease"));
                    }
                    let deg = nb[v + 1] - nb[v];
                    let l = &ent[a..b];
                    let mut prev = None;
                    for x in l {
                        if x.hub as usize >= n
                            || (x.slot != self_slot && x.slot as u32 >= deg)
                            || prev.is_some_and(|p| p >= x.hub)
                        {
                            return Err(bad("a label entry is out of range or out of order"));
                        }
                        prev = Some(x.hub);
                    }
                }
            }
            _ => return Err(bad("label-info and the hop-label sections disagree")),
        }
        let lm = info.metrics & 2 == 2;
        match (lm, &s.landmarks) {
            (false, None) => {}
            (true, Some(r)) => {
                let d: &[f32] = self.slice(r);
                if info.landmarks == 0 || d.len() != n * info.landmarks as usize {
                    return Err(bad("landmarks does not hold one row per neuron"));
                }
                if d.iter().any(|x| x.is_nan() || *x < 0.0) {
                    return Err(bad("a landmark distance is negative or NaN"));
                }
            }
            _ => return Err(bad("label-info and the landmarks section disagree")),
        }
        Ok(())
    }

    /// What the hub labels were built on (`None`: the file has none).
    pub fn label_info(&self) -> Option<&LabelInfo> {
        Some(&self.slice::<LabelInfo>(self.sec.label_info.as_ref()?)[0])
    }

    /// The hop labels (`None`: the file has none).
    #[inline]
    pub fn labels(&self) -> Option<crate::plan::labels::Labels<'_>> {
        Some(crate::plan::labels::Labels {
            offsets: self.slice(self.sec.label_offsets.as_ref()?),
            entries: self.slice(self.sec.label_entries.as_ref()?),
            order: self.slice(self.sec.hub_order.as_ref()?),
        })
    }

    /// The landmark rows of the length metric (`None`: the file has none).
    #[inline]
    pub fn landmarks(&self) -> Option<crate::plan::labels::Landmarks<'_>> {
        let info = self.label_info()?;
        Some(crate::plan::labels::Landmarks {
            count: info.landmarks as usize,
            dist: self.slice(self.sec.landmarks.as_ref()?),
        })
    }

    /// The whole-arm sections come together: info, one box per edge and
    /// capsule (finite, min ≤ max), a 0/1 flag per edge.
    fn check_arm_sections(&self) -> Result<(), OpenError> {
        let s = &self.sec;
        let bad = |reason: &'static str| OpenError::ArmSections { reason };
        let (Some(_), Some(b), Some(f)) = (&s.arm_info, &s.edge_arm_box, &s.edge_arm_free) else {
            if s.arm_info.is_some() || s.edge_arm_box.is_some() || s.edge_arm_free.is_some() {
                return Err(bad(
                    "only some of arm-info, edge-arm-box, edge-arm-free are present",
                ));
            }
            return Ok(());
        };
        let info = self.arm_info().expect("present");
        let m = self.n_edges();
        let c = info.n_capsules as usize;
        if c == 0 || c > 64 || (b.len() / 24) != m * c {
            return Err(bad(
                "edge-arm-box does not hold one box per edge and capsule",
            ));
        }
        let flat: &[f32] = self.slice(b);
        if flat.iter().any(|v| !v.is_finite()) {
            return Err(bad("edge-arm-box has a NaN or infinite value"));
        }
        if flat
            .chunks_exact(6)
            .any(|x| x[0] > x[3] || x[1] > x[4] || x[2] > x[5])
        {
            return Err(bad("edge-arm-box has a box with min > max"));
        }
        let flags: &[u8] = &self.map[f.clone()];
        if flags.iter().any(|&x| x > 1) {
            return Err(bad("edge-arm-free has a value other than 0 or 1"));
        }
        if flags.iter().filter(|&&x| x == 0).count() != info.n_blocked as usize {
            return Err(bad("arm-info n_blocked does not count the zero flags"));
        }
        if !(info.margin_m.is_finite() && info.margin_m >= 0.0) {
            return Err(bad("arm-info margin is negative or not finite"));
        }
        Ok(())
    }

    /// What the whole-arm sections were computed for (`None`: the file has none).
    pub fn arm_info(&self) -> Option<&ArmInfo> {
        let r = self.sec.arm_info.as_ref()?;
        Some(&self.slice::<ArmInfo>(r)[0])
    }

    /// Whole-arm swept boxes, `n_edges × ArmInfo::n_capsules` (`None`: the file has none).
    #[inline]
    pub fn edge_arm_boxes(&self) -> Option<&[Aabb]> {
        Some(self.slice(self.sec.edge_arm_box.as_ref()?))
    }

    /// Per edge: 1 = whole arm free of the scene of `ArmInfo::digest`, 0 = not.
    #[inline]
    pub fn edge_arm_free(&self) -> Option<&[u8]> {
        Some(&self.map[self.sec.edge_arm_free.as_ref()?.clone()])
    }

    #[inline]
    fn slice<T: bytemuck::Pod>(&self, r: &Range<usize>) -> &[T] {
        // Alignment and length were checked at open; this cannot fail.
        bytemuck::cast_slice(&self.map[r.clone()])
    }

    /// The header.
    pub fn header(&self) -> &Header {
        &self.header
    }
    /// Where the file was opened from (`None` for [`GraphFile::from_bytes`]).
    pub fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }
    /// Joints per neuron.
    pub fn dof(&self) -> usize {
        self.dof
    }
    /// Number of neurons.
    pub fn n_neurons(&self) -> usize {
        self.n
    }
    /// Number of undirected edges.
    pub fn n_edges(&self) -> usize {
        self.header.n_edges as usize
    }
    /// File length in bytes.
    pub fn file_len(&self) -> usize {
        self.map[..].len()
    }
    /// The trainer's graph version number.
    pub fn graph_version(&self) -> u64 {
        self.header.graph_version
    }
    /// Model kind name from the header.
    pub fn model_kind(&self) -> String {
        model_kind_str(&self.header.model_kind)
    }
    /// Whether connection reduction was applied.
    pub fn reduced(&self) -> bool {
        self.header.flags & FLAG_REDUCED != 0
    }
    /// Sections of kinds this build does not know (skipped).
    pub fn unknown_sections(&self) -> usize {
        self.unknown_sections
    }
    /// All weights, `n × dof`, row-major, f32.
    #[inline]
    pub fn weights(&self) -> &[f32] {
        self.slice(&self.sec.weights)
    }
    /// Weight vector of neuron `i`.
    #[inline]
    pub fn weight_f32(&self, i: usize) -> &[f32] {
        &self.weights()[i * self.dof..(i + 1) * self.dof]
    }
    /// CSR offsets (`n + 1`).
    #[inline]
    pub fn offsets(&self) -> &[u32] {
        self.slice(&self.sec.offsets)
    }
    /// The concatenated neighbour lists (`2m`).
    #[inline]
    pub fn all_neighbors(&self) -> &[u32] {
        self.slice(&self.sec.neighbors)
    }
    /// Edge id of every CSR entry (`2m`, parallel to [`GraphFile::all_neighbors`]).
    #[inline]
    pub fn all_edge_ids(&self) -> &[u32] {
        self.slice(&self.sec.csr_edge)
    }
    /// The whole mapping as words (file length is a multiple of 64, base page-aligned).
    #[inline]
    fn words(&self) -> &[u32] {
        bytemuck::cast_slice(&self.map[..])
    }
    /// Neighbours of `i`, strictly ascending. Panics if `i >= n`.
    #[inline]
    pub fn neighbors_of(&self, i: usize) -> &[u32] {
        // One view of the whole mapping and three bounds checks: this is the BFS inner loop.
        assert!(i < self.n, "neuron {i} out of range (n = {})", self.n);
        let w = self.words();
        let (a, b) = (w[self.off32 + i] as usize, w[self.off32 + i + 1] as usize);
        &w[self.nb32 + a..self.nb32 + b]
    }
    /// Edge ids of `i`'s neighbour list, parallel to [`GraphFile::neighbors_of`]. Panics if `i >= n`.
    #[inline]
    pub fn edge_ids_of(&self, i: usize) -> &[u32] {
        assert!(i < self.n, "neuron {i} out of range (n = {})", self.n);
        let w = self.words();
        let (a, b) = (w[self.off32 + i] as usize, w[self.off32 + i + 1] as usize);
        &w[self.ce32 + a..self.ce32 + b]
    }
    /// Edge id of the edge between `a` and `b`, if there is one (binary search in `a`'s list).
    #[inline]
    pub fn edge_id(&self, a: u32, b: u32) -> Option<u32> {
        if a as usize >= self.n {
            return None;
        }
        let k = self.neighbors_of(a as usize).binary_search(&b).ok()?;
        Some(self.edge_ids_of(a as usize)[k])
    }
    /// Joint `k` of neuron `i` as stored (f32). Panics if out of range.
    #[inline]
    pub fn weight_at(&self, i: usize, k: usize) -> f32 {
        assert!(i < self.n && k < self.dof, "weight ({i}, {k}) out of range");
        let f: &[f32] = bytemuck::cast_slice(&self.map[..]);
        f[self.w32 + i * self.dof + k]
    }
    /// Undirected edges `[min, max]`, ascending; the index is the edge id.
    #[inline]
    pub fn edges(&self) -> &[[u32; 2]] {
        self.slice(&self.sec.edges)
    }
    /// Chebyshev length per edge id (radians).
    #[inline]
    pub fn edge_lengths(&self) -> &[f32] {
        self.slice(&self.sec.edge_length)
    }
    /// Tool swept-volume bound per edge id.
    #[inline]
    pub fn edge_sweeps(&self) -> &[EdgeSweep] {
        self.slice(&self.sec.edge_sweep)
    }
    /// Tool swept-volume bound of edge `e`.
    #[inline]
    pub fn edge_sweep(&self, e: usize) -> &EdgeSweep {
        &self.edge_sweeps()[e]
    }
    /// Tool position and bounding radius per neuron.
    #[inline]
    pub fn tool_balls(&self) -> &[ToolBall] {
        self.slice(&self.sec.tool_ball)
    }
    /// Tool position and bounding radius at neuron `i`.
    #[inline]
    pub fn tool_ball(&self, i: usize) -> &ToolBall {
        &self.tool_balls()[i]
    }
    /// kd-tree position → neuron.
    pub fn kd_perm(&self) -> &[u32] {
        self.slice(&self.sec.kd_perm)
    }
    /// kd-tree split dimensions.
    pub fn kd_split(&self) -> &[u8] {
        self.slice(&self.sec.kd_split)
    }
    /// Weights in kd-tree order.
    pub fn kd_points(&self) -> &[f32] {
        self.slice(&self.sec.kd_points)
    }
    /// The optional JSON metadata.
    pub fn meta_json(&self) -> Option<&str> {
        // Checked to be UTF-8 at open.
        let r = self.sec.meta_json.as_ref()?;
        std::str::from_utf8(&self.map[r.clone()]).ok()
    }

    /// Nearest neuron to `q` (`dof` values) through the kd-tree: `(neuron,
    /// Euclidean distance)`, ties to the lowest index. Panics if `q.len() != dof`.
    #[inline]
    pub fn nearest_neuron(&self, q: &[f64]) -> (usize, f64) {
        assert_eq!(q.len(), self.dof, "query has the wrong number of joints");
        let (i, d2) = kdtree::nearest(
            self.kd_perm(),
            self.kd_split(),
            self.kd_points(),
            self.dof,
            q,
        );
        (i, d2.sqrt())
    }

    /// The same answer as [`GraphFile::nearest_neuron`] by brute force (for tests and benchmarks).
    pub fn nearest_brute(&self, q: &[f64]) -> (usize, f64) {
        assert_eq!(q.len(), self.dof, "query has the wrong number of joints");
        let (i, d2) = kdtree::nearest_brute(self.weights(), self.dof, q);
        (i, d2.sqrt())
    }

    /// Typed slices for fast repeated access (see [`FileView`]).
    pub fn view(&self) -> FileView<'_> {
        FileView {
            dof: self.dof,
            n: self.n,
            weights: self.weights(),
            offsets: self.offsets(),
            neighbors: self.all_neighbors(),
            edge_ids: self.all_edge_ids(),
            edges: self.edges(),
            edge_lengths: self.edge_lengths(),
            edge_sweeps: self.edge_sweeps(),
            tool_balls: self.tool_balls(),
            kd_perm: self.kd_perm(),
            kd_split: self.kd_split(),
            kd_points: self.kd_points(),
        }
    }

    /// Nearest neuron within Euclidean distance `max_dist` (kd-tree), `None` if
    /// there is none: what the service needs for its snap limit, and cheap for far queries.
    pub fn nearest_within(&self, q: &[f64], max_dist: f64) -> Option<(usize, f64)> {
        self.view().nearest_within(q, max_dist)
    }

    /// Summary figures for `inspect`.
    pub fn stats(&self) -> FileStats {
        let off = self.offsets();
        let degs = off.windows(2).map(|w| (w[1] - w[0]) as usize);
        let (mut min_deg, mut max_deg, mut isolated) = (usize::MAX, 0, 0);
        for d in degs {
            min_deg = min_deg.min(d);
            max_deg = max_deg.max(d);
            isolated += (d == 0) as usize;
        }
        let lens = self.edge_lengths();
        let sw = self.edge_sweeps();
        FileStats {
            mean_degree: 2.0 * self.n_edges() as f64 / self.n as f64,
            min_degree: min_deg,
            max_degree: max_deg,
            isolated,
            max_edge_length: lens.iter().fold(0.0f32, |a, &b| a.max(b)) as f64,
            mean_edge_length: if lens.is_empty() {
                0.0
            } else {
                lens.iter().map(|&l| l as f64).sum::<f64>() / lens.len() as f64
            },
            max_sweep_radius: sw.iter().fold(0.0f32, |a, s| a.max(s.radius)) as f64,
            max_sweep_deviation: sw.iter().fold(0.0f32, |a, s| a.max(s.deviation)) as f64,
        }
    }
}

/// Typed slices of a validated file, made once (a handful of casts) and then
/// used without any per-access conversion: the fast path for the service, which
/// takes one view per request. Same answers as the [`GraphFile`] accessors.
#[derive(Debug, Clone, Copy)]
pub struct FileView<'a> {
    /// Joints per neuron.
    pub dof: usize,
    /// Neurons.
    pub n: usize,
    /// Weights, `n × dof`.
    pub weights: &'a [f32],
    /// CSR offsets, `n + 1`.
    pub offsets: &'a [u32],
    /// Neighbour lists, `2m`.
    pub neighbors: &'a [u32],
    /// Edge id per CSR entry, `2m`.
    pub edge_ids: &'a [u32],
    /// Undirected edges `[min, max]` by edge id.
    pub edges: &'a [[u32; 2]],
    /// Chebyshev length by edge id.
    pub edge_lengths: &'a [f32],
    /// Tool sweep bound by edge id.
    pub edge_sweeps: &'a [EdgeSweep],
    /// Tool position and radius per neuron.
    pub tool_balls: &'a [ToolBall],
    kd_perm: &'a [u32],
    kd_split: &'a [u8],
    kd_points: &'a [f32],
}

impl<'a> FileView<'a> {
    /// Neighbours of `i`, ascending.
    #[inline]
    pub fn neighbors_of(&self, i: usize) -> &'a [u32] {
        &self.neighbors[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }
    /// Edge ids parallel to [`FileView::neighbors_of`].
    #[inline]
    pub fn edge_ids_of(&self, i: usize) -> &'a [u32] {
        &self.edge_ids[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }
    /// Nearest neuron within Euclidean distance `max_dist`: `Some((neuron, distance))`.
    #[inline]
    pub fn nearest_within(&self, q: &[f64], max_dist: f64) -> Option<(usize, f64)> {
        assert_eq!(q.len(), self.dof, "query has the wrong number of joints");
        let (i, d2) = kdtree::nearest_within(
            self.kd_perm,
            self.kd_split,
            self.kd_points,
            self.dof,
            q,
            max_dist * max_dist,
        );
        (i != usize::MAX).then(|| (i, d2.sqrt()))
    }
}

impl crate::plan::GraphView for FileView<'_> {
    fn dof(&self) -> usize {
        self.dof
    }
    fn n_neurons(&self) -> usize {
        self.n
    }
    #[inline]
    fn neighbors(&self, i: usize) -> &[u32] {
        self.neighbors_of(i)
    }
    #[inline]
    fn edge_ids(&self, i: usize) -> &[u32] {
        self.edge_ids_of(i)
    }
    fn n_edges(&self) -> usize {
        self.edges.len()
    }
    #[inline]
    fn weight(&self, i: usize, k: usize) -> f64 {
        assert!(k < self.dof);
        self.weights[i * self.dof + k] as f64
    }
    #[inline]
    fn nearest(&self, q: &[f64]) -> (usize, f64) {
        assert_eq!(q.len(), self.dof, "query has the wrong number of joints");
        let (i, d2) = kdtree::nearest(self.kd_perm, self.kd_split, self.kd_points, self.dof, q);
        (i, d2.sqrt())
    }
}

/// Summary figures of a graph file.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FileStats {
    /// `2m / n`.
    pub mean_degree: f64,
    /// Smallest degree.
    pub min_degree: usize,
    /// Largest degree.
    pub max_degree: usize,
    /// Neurons without edges.
    pub isolated: usize,
    /// Longest edge (Chebyshev, radians).
    pub max_edge_length: f64,
    /// Mean edge length (radians).
    pub mean_edge_length: f64,
    /// Largest sweep radius (metres).
    pub max_sweep_radius: f64,
    /// Largest deviation part of a sweep radius (metres).
    pub max_sweep_deviation: f64,
}

impl crate::plan::GraphView for GraphFile {
    fn dof(&self) -> usize {
        self.dof
    }
    fn n_neurons(&self) -> usize {
        self.n
    }
    #[inline]
    fn neighbors(&self, i: usize) -> &[u32] {
        self.neighbors_of(i)
    }
    #[inline]
    fn edge_ids(&self, i: usize) -> &[u32] {
        self.edge_ids_of(i)
    }
    fn n_edges(&self) -> usize {
        self.header.n_edges as usize
    }
    #[inline]
    fn weight(&self, i: usize, k: usize) -> f64 {
        self.weight_at(i, k) as f64
    }
    #[inline]
    fn nearest(&self, q: &[f64]) -> (usize, f64) {
        self.nearest_neuron(q)
    }
}

// The service shares one validated file between threads.
const _: fn() = || {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<GraphFile>();
    send_sync::<FileView<'static>>();
};
