//! Training data: ordered joint-space trajectories.
//!
//! [`Dataset`] is the one in-memory form every other module consumes. Samples
//! are stored flat (`n_samples × dof`, radians) so that trainers stream through
//! them without pointer chasing.

mod dataset;

pub use dataset::{Dataset, DatasetError, Sample};
