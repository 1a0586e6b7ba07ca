//! The client side: what talks to a running planning service from outside.
//! Nothing here serves; the service is `crate::service`, and the plain
//! request client (`Client`) is the `sonnplan-ipc` crate.
//!
//! - [`publish`]: hot swap, trainer side: place a graph file in the graph
//!   directory under a new version, announce it, wait for the verdict
//!   (`sonnplan publish`).
//! - [`retrain`]: train on new trajectories, export, publish, wait
//!   (`sonnplan retrain`, `tools/retrain`).
//! - [`bench`]: the latency client (`sonnplan bench`, `tools/latency-client`).
//!
//! The command-line arguments of these commands are in `src/cli`, which
//! turns them into the plain option structs here.

pub mod bench;
pub mod publish;
pub mod retrain;
