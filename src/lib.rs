//! sonnplan: robot-arm motion planning in a configuration space that a
//! self-organizing neural network (SONN) has reduced to a graph.
//!
//! Each capability lives in one module:
//! - [`robot`]: the arm from its URDF (kinematic chain, FK, IK, collision capsules)
//! - [`scene`]: the table-and-barrier scene and collision queries (parry3d)
//! - [`data`]: training trajectories (generation, CSV, interpolation)
//! - [`sonn`]: the nine network models, one file each, and the trainer
//! - [`metrics`]: QE, C-measure, topographic error, path metrics
//! - [`graph`]: the memory-mapped `.sonn` graph file
//! - [`plan`]: connection reduction and wavefront planning
//! - [`service`]: the real-time planning service over iceoryx2 (it only serves)
//! - [`client`]: what talks to a running service: publishing, retraining, the latency client
//! - [`plot`]: pictures of data, networks and paths
//! - [`study`]: the paper's result tables as one reproducible run

pub mod client;
pub mod data;
pub mod graph;
pub mod metrics;
pub mod plan;
pub mod plot;
pub mod progress;
pub mod robot;
pub mod scene;
pub mod service;
pub mod sonn;
pub mod study;
#[doc(hidden)]
pub mod testing;
