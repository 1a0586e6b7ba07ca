//! Training data: ordered joint-space trajectories.
//!
//! [`Dataset`] is the one in-memory form every other module consumes. Samples
//! are stored flat (`n_samples × dof`, radians) so that trainers stream through
//! them without pointer chasing. [`csv`] reads and writes the interchange
//! format, [`mod@interpolate`] densifies, and [`mod@generate`] simulates the paper's
//! training trajectories.

pub mod csv;
mod dataset;
pub mod generate;
pub mod interpolate;

pub use csv::{parse_csv, read_csv, write_csv, CsvError};
pub use dataset::{Dataset, DatasetError, Sample};
pub use generate::{generate, GenerateConfig, GenerateError, GenerateReport, PlannerStyle, Style};
pub use interpolate::interpolate;
