//! A [`Graph`] as an in-memory `.sonn` image: the same reader the service
//! maps files with, over bytes built here (no kinematics, so joint-space
//! checks only). JSON graphs are served and tested this way.

use thiserror::Error;

use super::export::{build_image, NoArm, WriteOptions};
use crate::graph::file::{GraphFile, GraphMeta, OpenError, WriteError};
use crate::graph::Graph;

/// Why a graph could not become an in-memory `.sonn` image.
#[derive(Debug, Error)]
pub enum ImageError {
    /// The graph cannot be written as a `.sonn` image (empty, non-finite, too large).
    #[error("{source}")]
    Build {
        /// The writer's reason.
        #[from]
        source: WriteError,
    },
    /// The built image failed validation (a writer defect: please report it).
    #[error("the built image does not validate: {source}")]
    Open {
        /// The reader's reason.
        #[from]
        source: OpenError,
    },
}

/// An in-memory `.sonn` image of `graph` with header version `version`
/// (no kinematics: joint-space checks only).
pub fn graph_image(graph: &Graph, version: u64) -> Result<GraphFile, ImageError> {
    image(graph, version, false)
}

/// [`graph_image`] with the hub labels an export stores, so that a planner
/// searches it as it searches an exported file (labels by default).
pub fn labelled_graph_image(graph: &Graph, version: u64) -> Result<GraphFile, ImageError> {
    image(graph, version, true)
}

fn image(graph: &Graph, version: u64, labels: bool) -> Result<GraphFile, ImageError> {
    let meta = GraphMeta {
        model_kind: "json".into(),
        graph_version: version,
        ..Default::default()
    };
    let opts = WriteOptions {
        scene: None,
        labels,
        ..WriteOptions::default()
    };
    let (img, _) = build_image(graph, &meta, &NoArm(graph.dof()), &opts)?;
    Ok(GraphFile::from_bytes(&img, Default::default())?)
}
