//! The learned graph: neurons (joint configurations) and undirected edges.
//!
//! [`Graph`] is the in-memory form that every model produces and that
//! metrics, connection reduction and planning consume. The memory-mapped
//! `.sonn` file (the service's form) lives beside it in this module: its
//! layout, writer and reader. What goes into a file (sweeps, whole-arm bounds,
//! hub labels) is computed above this module, by `crate::plan::export`.

pub mod file;
mod memory;

pub use file::{GraphFile, OpenError};
pub use memory::{Csr, Graph, GraphError};
