//! LOD chains for files: one model file in, an `MSFT_lod` GLB and its report out
//! ([`lod_file`], what `curvlod lod` runs), and whole asset libraries in parallel, resumably,
//! with a summary ([`plan`], [`run`], [`Summary`], what `curvlod batch` and the Python
//! package's `curvlod.batch` run).
//!
//! This is the one crate beside the CLI that touches files on purpose: it is the pipeline the
//! CLI and the Python package share, so that the same options give the same bytes from either.
//! The options are plain data ([`LodJob`]): the CLI's flags and Python's keyword arguments
//! become one, and a batch records it beside each output to know when an output is current.
//!
//! What this crate is not for: the algorithms (they live in the curvature, decimate, metrics
//! and lod crates), argument parsing or progress bars (the CLI's).
#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod batch;
mod file;
mod job;

pub use batch::{plan, run, run_one, Row, Status, Summary, Task, MESH_EXTENSIONS, VERSION};
pub use file::{check_output, level_path, lod_file, lod_model, lod_model_then, LodReport};
pub use job::{engine_name, guidance, seams_name, LodJob, MeasureKind};
