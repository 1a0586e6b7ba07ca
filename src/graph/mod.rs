//! The learned graph: neurons (joint configurations) and undirected edges.
//!
//! [`Graph`] is the in-memory form that every model produces and that
//! metrics, connection reduction and planning consume. The memory-mapped
//! `.sonn` file (the service's form) lives beside it in this module, and
//! [`graph_image`] turns a [`Graph`] into that form in memory.

pub mod file;
mod image;
mod memory;

pub use file::{GraphFile, OpenError};
pub use image::{graph_image, ImageError};
pub use memory::{Csr, Graph, GraphError};
