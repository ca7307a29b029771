//! curvlod: curvature-guided mesh simplification and LOD chains.
//!
//! This facade re-exports the workspace crates so that a library user needs one dependency.

pub use curvlod_io as io;
pub use curvlod_mesh as mesh;
