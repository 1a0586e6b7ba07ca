//! Why a `.sonn` file was refused: one [`OpenError`] variant per defect class.

use std::path::PathBuf;

use super::format::{SectionKind, SECTION_ALIGN};
use super::kdtree::KdError;

/// What to do about a structural defect: the writer never produces one, so the
/// bytes were changed after writing or came from another writer.
const DAMAGED: &str = "the file is damaged or was not written by `sonnplan export`: re-export it";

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
    /// The workspace-to-roadmap map sections are inconsistent.
    #[error("workspace map sections are invalid: {reason}; re-export the file")]
    Map {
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
    #[error("cannot {op} {path}: {source}; check that the path names a readable graph file")]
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
    /// Not a `.sonn` file. The message never quotes the file's bytes: the
    /// file may be something the reader must not disclose.
    #[error("not a .sonn graph file (it does not start with \"SONNGRPH\"); pass a file written by `sonnplan export`")]
    BadMagic,
    /// Not a regular file (a FIFO, device, socket, directory or symbolic link).
    #[error("the file is a {kind}, not a regular file; graphs are regular files written by `sonnplan export` or `sonnplan publish`")]
    NotRegular {
        /// What it is.
        kind: &'static str,
    },
    /// The file is owned by another user, or others may write it: whoever
    /// controls it could change the graph under the service.
    #[error("the file {why}; refusing a graph another user controls: {fix}")]
    Untrusted {
        /// What is wrong (owner or mode).
        why: String,
        /// What to do.
        fix: &'static str,
    },
    /// The file is larger than the reader accepts.
    #[error("the file has {len} bytes, more than the {max} accepted; raise the limit (`[swap] max_graph_bytes`) if the graph is really that large")]
    TooLarge {
        /// Its length.
        len: u64,
        /// The limit.
        max: u64,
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
    #[error("header field `{field}` = {value} is invalid: {expected}; {DAMAGED}")]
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
    #[error("section {kind} (offset {offset}, {len} bytes) lies outside the payload of a {file_len}-byte file; {DAMAGED}")]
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
    #[error(
        "section {kind} starts at offset {offset}, not a multiple of {SECTION_ALIGN}; {DAMAGED}"
    )]
    SectionMisaligned {
        /// Section kind.
        kind: String,
        /// Its offset.
        offset: u64,
    },
    /// Two sections share bytes.
    #[error("sections {a} and {b} overlap; {DAMAGED}")]
    SectionOverlap {
        /// One section.
        a: String,
        /// The other.
        b: String,
    },
    /// A required section is absent.
    #[error("required section {0} is missing; {DAMAGED}")]
    SectionMissing(SectionKind),
    /// A section kind appears twice.
    #[error("section {0} appears more than once; {DAMAGED}")]
    SectionDuplicate(SectionKind),
    /// A section has the wrong element size, count or byte length.
    #[error("section {kind} has {count} elements of {elem_size} bytes in {len} bytes, expected {expected} elements of {expected_elem_size} bytes; {DAMAGED}")]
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
    #[error("CSR offsets are inconsistent at neuron {neuron}: {reason}; {DAMAGED}")]
    BadOffsets {
        /// Where.
        neuron: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// A neighbour or edge index names a neuron that does not exist.
    #[error("{what} at entry {entry} names neuron {index}, but there are only {n}; {DAMAGED}")]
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
    #[error("neighbour list of neuron {neuron} is not strictly ascending; {DAMAGED}")]
    NotAscending {
        /// The neuron.
        neuron: usize,
    },
    /// A neuron is its own neighbour.
    #[error("neuron {neuron} is its own neighbour; {DAMAGED}")]
    SelfLoop {
        /// The neuron.
        neuron: usize,
    },
    /// The edge list, the CSR and the CSR→edge index disagree.
    #[error("edge data is inconsistent at {what} {entry}: {reason}; {DAMAGED}")]
    EdgeMismatch {
        /// Which array.
        what: &'static str,
        /// Entry.
        entry: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// A value is NaN or infinite.
    #[error("section {section} has a non-finite value at element {index}; {DAMAGED}")]
    NonFinite {
        /// Section.
        section: SectionKind,
        /// Element index.
        index: usize,
    },
    /// A length or radius is negative.
    #[error("section {section} has a negative value at element {index}; {DAMAGED}")]
    Negative {
        /// Section.
        section: SectionKind,
        /// Element index.
        index: usize,
    },
    /// The nearest-neighbour index is not valid.
    #[error("nearest-neighbour index invalid: {0}; {DAMAGED}")]
    KdTree(#[from] KdError),
    /// The meta section is not UTF-8.
    #[error("the meta-json section is not valid UTF-8; {DAMAGED}")]
    MetaNotUtf8,
    /// The graph's joint count differs from the robot's.
    #[error("the graph has {file} joints per neuron but the robot has {expected}: it was trained for another robot; use a graph exported for this robot")]
    DofMismatch {
        /// The file's dof.
        file: usize,
        /// The robot's.
        expected: usize,
    },
}
