//! LOD chains: one model in, a chain of levels out, each with its measured error and a
//! screen-coverage hint, bundled into one glTF scene with the `MSFT_lod` extension.
//!
//! * [`LodChain::build`] runs the decimator **once**, down to the coarsest level, and rebuilds
//!   every other level from its collapse record; each level is then measured against the
//!   input with the metrics crate (symmetric Hausdorff and RMS distance, relative to the
//!   input's bounding-box diagonal), and its screen-coverage threshold follows from that error
//!   (see [`Coverage`]).
//! * [`bundle`] turns a glTF [`Scene`] (or the one-node scene of an OBJ/PLY/STL/OFF model) into
//!   a scene whose mesh nodes carry `extensions.MSFT_lod.ids` and
//!   `extras.MSFT_screencoverage`, with materials, textures and transforms untouched.
//!
//! What this crate is not for: writing files (the CLI hands the scene to `curvlod-io`), or
//! computing curvature (importance comes in as plain per-vertex numbers).
#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod bundle;
mod chain;
mod coverage;

pub use bundle::{bundle, merge_mesh, Bundle, BundleReport, Importance};
pub use chain::{
    BubblesSummary, FloorSummary, LevelSummary, Levels, LodChain, LodLevel, LodOptions, Measure,
    PrunedSummary, RelaxedStage, RunSummary,
};
pub use coverage::Coverage;

use thiserror::Error;

/// What can go wrong while building a chain or a bundle.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum LodError {
    /// The level list is empty.
    #[error("bad LOD levels: no levels given")]
    NoLevels,
    /// A level is out of range.
    #[error("bad LOD levels: {expected}, got {value}")]
    BadLevel {
        /// The level as given.
        value: f32,
        /// What a level must be.
        expected: &'static str,
    },
    /// [`bundle`] was given guidance in its options: guidance is per mesh, through its
    /// importance callback.
    #[error("guidance is per mesh: give it through the bundle's importance callback, not in the options")]
    GuidancePerMesh,
    /// The decimator refused its options.
    #[error(transparent)]
    Decimate(#[from] curvlod_decimate::DecimateError),
    /// A level could not be measured.
    #[error(transparent)]
    Metrics(#[from] curvlod_metrics::MetricsError),
    /// A level could not be assembled into a mesh.
    #[error(transparent)]
    Mesh(#[from] curvlod_mesh::MeshError),
    /// A scene mesh could not be merged for decimation.
    #[error("scene mesh {mesh}: {message}")]
    Scene {
        /// The scene mesh's index.
        mesh: usize,
        /// What went wrong.
        message: String,
    },
    /// A scene node cannot be written.
    #[error("scene node {node}: {message}")]
    Node {
        /// The node's index.
        node: usize,
        /// What is wrong with it.
        message: String,
    },
}

pub use curvlod_scene::Scene;
