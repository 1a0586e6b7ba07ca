//! The `.sonn` reduced-graph file: versioned, validated once at open, then read
//! in place from a memory map (zero copy). Written atomically.
//!
//! - [`format`]: header, section table, record types (the layout; prose in `docs/graph-format.md`)
//! - [`assemble`]: lay out an image from its sections, [`publish_bytes`]: publish
//!   it (temp file, fsync, rename, fsync dir); the sections are computed by
//!   `crate::plan::export`
//! - [`GraphFile`]: open and read (`open.rs`), header checked first (`header.rs`), validated once (`validate.rs`),
//!   refused with one [`OpenError`] variant per defect class (`error.rs`)
//! - [`FileView`]: typed slices for planning and nearest-neighbour lookups (`view.rs`)
//! - [`Labels`], [`Landmarks`]: the hub-label and landmark sections as read (`labels.rs`)
//! - [`kdtree`]: the flat nearest-neighbour index stored in the file
//! - [`map`]: the workspace-to-roadmap map (grid cells → edges) stored in the file

mod error;
pub mod format;
mod header;
pub mod kdtree;
mod labels;
pub mod map;
mod open;
mod validate;
mod view;
mod write;

pub use error::OpenError;
pub use format::{
    fingerprint, Aabb, ArmInfo, EdgeSweep, Header, LabelEntry, LabelInfo, MapInfo, SectionKind,
    ToolBall, FORMAT_VERSION, MAX_READ_VERSION, MIN_READ_VERSION, SELF_SLOT,
};
pub use labels::{Labels, Landmarks};
pub use open::{FileStats, GraphFile, OpenPolicy, ReadOptions};
pub use view::FileView;
pub use write::{
    assemble, check_graph, provenance_name, publish_bytes, publish_with, ArmSections, GraphMeta,
    ImageSections, LabelSections, MapSections, PublishOptions, WriteError,
};
