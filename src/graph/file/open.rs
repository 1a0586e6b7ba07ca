//! Opening a `.sonn` file: check it before reading it (no blocking, regular
//! file, trusted owner and mode, header first), copy it into private memory,
//! validate it once, then read it in place.
//!
//! Every check that the accessors rely on happens in [`GraphFile::open`]; after
//! it, slices are handed out without further checks beyond Rust's own bounds
//! checks, which by construction never fire.

use std::ops::Range;
use std::path::{Path, PathBuf};

use super::error::OpenError;
use super::format::{
    model_kind_str, Aabb, ArmInfo, EdgeSweep, Header, LabelInfo, ToolBall, FLAG_REDUCED, HEADER_LEN,
};
use super::header::check_header;
use super::labels::{Labels, Landmarks};

/// What to check beyond the file itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ReadOptions {
    /// Refuse the file unless its dof equals this (the robot's joint count).
    pub expect_dof: Option<usize>,
}

/// How a file is opened ([`GraphFile::open_guarded`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct OpenPolicy {
    /// Refuse files longer than this (checked with `fstat`, before reading).
    pub max_len: Option<u64>,
    /// Refuse a path whose last component is a symbolic link (`O_NOFOLLOW`).
    pub no_follow: bool,
    /// Map the file (read-only, exactly the declared length) instead of
    /// copying it: no private copy, but a truncation of the file while it is
    /// mapped kills the process with SIGBUS. For short-lived tools reading a
    /// file of their own (`publish`), never for the service.
    pub map_in_place: bool,
}

/// Byte ranges of the known sections in the image, as validated.
#[derive(Debug, Clone, Default)]
pub(super) struct Sections {
    pub(super) weights: Range<usize>,
    pub(super) offsets: Range<usize>,
    pub(super) neighbors: Range<usize>,
    pub(super) csr_edge: Range<usize>,
    pub(super) edges: Range<usize>,
    pub(super) edge_length: Range<usize>,
    pub(super) edge_sweep: Range<usize>,
    pub(super) tool_ball: Range<usize>,
    pub(super) kd_perm: Range<usize>,
    pub(super) kd_split: Range<usize>,
    pub(super) kd_points: Range<usize>,
    pub(super) meta_json: Option<Range<usize>>,
    pub(super) arm_info: Option<Range<usize>>,
    pub(super) edge_arm_box: Option<Range<usize>>,
    pub(super) edge_arm_free: Option<Range<usize>>,
    pub(super) label_info: Option<Range<usize>>,
    pub(super) hub_order: Option<Range<usize>>,
    pub(super) label_offsets: Option<Range<usize>>,
    pub(super) label_entries: Option<Range<usize>>,
    pub(super) landmarks: Option<Range<usize>>,
    pub(super) label_walk: Option<Range<usize>>,
    pub(super) map_info: Option<Range<usize>>,
    pub(super) map_offsets: Option<Range<usize>>,
    pub(super) map_edges: Option<Range<usize>>,
}

/// A validated, memory-mapped `.sonn` graph. Cheap to query; `Send + Sync`.
pub struct GraphFile {
    /// A private anonymous copy of the file (copy-on-load, so truncating the
    /// file cannot reach it): page-aligned.
    pub(super) map: memmap2::Mmap,
    pub(super) header: Header,
    pub(super) sec: Sections,
    pub(super) unknown_sections: usize,
    pub(super) path: Option<PathBuf>,
    pub(super) dof: usize,
    pub(super) n: usize,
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
    /// Reads and validates `path` (see [`GraphFile::open_guarded`]).
    pub fn open(path: impl AsRef<Path>) -> Result<GraphFile, OpenError> {
        GraphFile::open_with(path, ReadOptions::default())
    }

    /// Reads and validates `path`, with extra expectations (the robot's dof).
    pub fn open_with(path: impl AsRef<Path>, opts: ReadOptions) -> Result<GraphFile, OpenError> {
        GraphFile::open_guarded(path, opts, OpenPolicy::default())
    }

    /// Reads and validates `path` under `policy`. In this order, so that no
    /// file can stall, exhaust or fool the reader:
    /// 1. open without blocking (`O_NONBLOCK`: a FIFO does not wait for a
    ///    writer) and, with [`OpenPolicy::no_follow`], without following a
    ///    symbolic link;
    /// 2. `fstat`: refuse anything but a regular file, a file owned by another
    ///    user than ours or root, a file group or others may write, a file
    ///    above [`OpenPolicy::max_len`];
    /// 3. read the header alone and check it (magic, versions, header CRC,
    ///    declared length = actual length, counts);
    /// 4. copy exactly the declared length into private anonymous memory
    ///    (copy-on-load: a file truncated or rewritten later cannot reach the
    ///    graph in use, so no SIGBUS) and validate that copy in full.
    pub fn open_guarded(
        path: impl AsRef<Path>,
        opts: ReadOptions,
        policy: OpenPolicy,
    ) -> Result<GraphFile, OpenError> {
        use std::os::unix::fs::{
            FileExt as _, FileTypeExt as _, MetadataExt as _, OpenOptionsExt as _,
        };
        let path = path.as_ref();
        let io = |op: &'static str| {
            move |source| OpenError::Io {
                op,
                path: path.to_path_buf(),
                source,
            }
        };
        let mut flags = libc::O_NONBLOCK | libc::O_CLOEXEC;
        if policy.no_follow {
            flags |= libc::O_NOFOLLOW;
        }
        let file = match std::fs::OpenOptions::new()
            .read(true)
            .custom_flags(flags)
            .open(path)
        {
            Ok(f) => f,
            Err(e) if policy.no_follow && e.raw_os_error() == Some(libc::ELOOP) => {
                return Err(OpenError::NotRegular {
                    kind: "symbolic link",
                })
            }
            Err(e) => return Err(io("open")(e)),
        };
        let md = file.metadata().map_err(io("stat"))?;
        let ft = md.file_type();
        if !ft.is_file() {
            let kind = if ft.is_fifo() {
                "FIFO"
            } else if ft.is_dir() {
                "directory"
            } else if ft.is_socket() {
                "socket"
            } else if ft.is_block_device() || ft.is_char_device() {
                "device"
            } else {
                "special file"
            };
            return Err(OpenError::NotRegular { kind });
        }
        // SAFETY: geteuid has no preconditions and cannot fail.
        let me = unsafe { libc::geteuid() };
        if md.uid() != me && md.uid() != 0 {
            return Err(OpenError::Untrusted {
                why: format!(
                    "is owned by uid {}, not by this process's user (uid {me}) or root",
                    md.uid()
                ),
                fix: "have the service's user write it (or copy it and publish the copy)",
            });
        }
        if md.mode() & 0o022 != 0 {
            return Err(OpenError::Untrusted {
                why: format!(
                    "is writable by {} (mode {:04o})",
                    if md.mode() & 0o002 != 0 {
                        "others"
                    } else {
                        "its group"
                    },
                    md.mode() & 0o7777
                ),
                fix: "`chmod go-w` it",
            });
        }
        let len = md.len();
        if let Some(max) = policy.max_len {
            if len > max {
                return Err(OpenError::TooLarge { len, max });
            }
        }
        if len < HEADER_LEN as u64 {
            return Err(OpenError::Truncated {
                expected: HEADER_LEN as u64,
                actual: len,
            });
        }
        let mut hb = [0u8; HEADER_LEN];
        file.read_exact_at(&mut hb, 0)
            .map_err(io("read the header of"))?;
        let h: Header = bytemuck::pod_read_unaligned(&hb);
        check_header(&h, len)?;
        if policy.map_in_place {
            // SAFETY: read-only mapping read through `&[u8]` only; see
            // `OpenPolicy::map_in_place` for the truncation hazard its users accept.
            let map = unsafe {
                memmap2::MmapOptions::new()
                    .len(h.file_len as usize)
                    .map(&file)
            }
            .map_err(io("map"))?;
            return GraphFile::validate(map, Some(path.to_path_buf()), opts);
        }
        // Copy-on-load: exactly the declared length (= the length checked above).
        let mut m =
            memmap2::MmapMut::map_anon(h.file_len as usize).map_err(io("allocate memory for"))?;
        // Huge pages where the kernel allows them: faulting in 4 KiB pages
        // dominated the copy of large graphs (best effort).
        let _ = m.advise(memmap2::Advice::HugePage);
        let mut done = 0usize;
        while done < m.len() {
            let end = (done + (8 << 20)).min(m.len());
            match file.read_at(&mut m[done..end], done as u64) {
                Ok(0) => {
                    // Cut short while we read it.
                    return Err(OpenError::Truncated {
                        expected: h.file_len,
                        actual: done as u64,
                    });
                }
                Ok(k) => done += k,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(io("read")(e)),
            }
        }
        let map = m.make_read_only().map_err(io("protect the copy of"))?;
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

    /// What the hub labels were built on (`None`: the file has none).
    pub fn label_info(&self) -> Option<&LabelInfo> {
        Some(&self.slice::<LabelInfo>(self.sec.label_info.as_ref()?)[0])
    }

    /// The hop labels (`None`: the file has none).
    #[inline]
    pub fn labels(&self) -> Option<Labels<'_>> {
        Some(Labels {
            offsets: self.slice(self.sec.label_offsets.as_ref()?),
            entries: self.slice(self.sec.label_entries.as_ref()?),
            order: self.slice(self.sec.hub_order.as_ref()?),
            walk: self.sec.label_walk.as_ref().map_or(&[], |r| self.slice(r)),
        })
    }

    /// The landmark rows of the length metric (`None`: the file has none).
    #[inline]
    pub fn landmarks(&self) -> Option<Landmarks<'_>> {
        let info = self.label_info()?;
        Some(Landmarks {
            count: info.landmarks as usize,
            dist: self.slice(self.sec.landmarks.as_ref()?),
        })
    }

    /// The workspace-to-roadmap map (`None`: the file has none).
    #[inline]
    pub fn workspace_map(&self) -> Option<super::map::WorkspaceMap<'_>> {
        let info: &super::format::MapInfo = &self.slice(self.sec.map_info.as_ref()?)[0];
        Some(super::map::WorkspaceMap {
            grid: super::map::Grid::of(info),
            offsets: self.slice(self.sec.map_offsets.as_ref()?),
            edges: self.slice(self.sec.map_edges.as_ref()?),
        })
    }

    /// The map's grid record (`None`: the file has no map).
    pub fn map_info(&self) -> Option<&super::format::MapInfo> {
        Some(&self.slice(self.sec.map_info.as_ref()?)[0])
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
    pub(super) fn slice<T: bytemuck::Pod>(&self, r: &Range<usize>) -> &[T] {
        // Alignment and length were checked at open; this cannot fail.
        bytemuck::cast_slice(&self.map[r.clone()])
    }

    /// The whole validated image (header included), as read.
    pub fn image(&self) -> &[u8] {
        &self.map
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
