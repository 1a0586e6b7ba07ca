//! Helpers of the integration tests, one file per concern; each helper is
//! defined once here and used by every test module.

pub mod client;
pub mod graph_file;
pub mod graphs;
pub mod models;
pub mod numeric;
pub mod prefix;
pub mod process;
pub mod python;
pub mod recheck;
pub mod service;
pub mod trajectory;

pub use client::*;
pub use graphs::*;
pub use models::*;
pub use prefix::*;
pub use process::*;
pub use service::*;
