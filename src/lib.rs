//! curvlod: curvature-guided mesh simplification and LOD chains.
//!
//! This facade re-exports every curvlod library crate, so that a library user needs one
//! dependency and none of the command line's (clap, indicatif and the rest live in
//! `curvlod-cli`). The flow is one way, each crate one idea (ARCHITECTURE.md in the repository
//! has the map):
//!
//! * [`mesh`]: the shared triangle mesh (welded positions, wedges with attributes) and the one
//!   [`Progress`](mesh::Progress) shape;
//! * [`scene`]: the glTF scene (nodes, materials, textures) the reader keeps and the writer
//!   writes;
//! * [`io`]: readers and writers (OBJ, PLY, STL, OFF, glTF, GLB);
//! * [`curvature`]: the control-sphere curvature of "Analysis of surface curvature for
//!   polygonal models", and the importance the decimator takes from it;
//! * [`decimate`]: quadric-error edge collapses, optionally weighted by an importance;
//! * [`metrics`]: what a simplification lost (distances, normals, triangle quality, image
//!   space);
//! * [`lod`]: LOD chains from one decimation run, and the `MSFT_lod` bundle;
//! * [`batch`]: LOD jobs over files and folders (what the CLI's `lod` and `batch` run);
//! * [`compare`]: the plain-vs-guided experiment (and the Python peers) with its report.
//!
//! The whole pipeline, from the built-in model to a GLB with a curvature-guided LOD chain:
//!
//! ```
//! use curvlod::prelude::*;
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let mesh = shapes::bumpy_blob(3);
//! // Curvature at three radii, as one importance in [0, 1] per vertex.
//! let (importance, _warning) = importance(&mesh, &ImportanceOptions::default())?;
//! // Guided simplification to a tenth of the triangles.
//! let mut options = SimplifyOptions::default();
//! options.target = Target::Ratio(0.1);
//! options.guidance = Some(Guidance::new(1.0, importance.clone()));
//! let simplified = simplify(&mesh, &options)?;
//! assert!(simplified.mesh.triangle_count() <= mesh.triangle_count() / 10);
//! // A five-level chain, each level measured, bundled with MSFT_lod and written as GLB.
//! let scene = Scene::from_mesh(&mesh, Vec::new())?;
//! let guide = Guidance::new(1.0, importance);
//! let made = bundle::<LodError>(&scene, &LodOptions::default(), &mut |_, _| Ok(Some(guide.clone())), &|_| {})?;
//! let dir = tempfile::tempdir()?;
//! write_glb(dir.path().join("blob.glb"), &made.scene)?;
//! assert_eq!(made.reports[0].levels.len(), 5);
//! # Ok(())
//! # }
//! ```
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub use curvlod_batch as batch;
pub use curvlod_compare as compare;
pub use curvlod_curvature as curvature;
pub use curvlod_decimate as decimate;
pub use curvlod_io as io;
pub use curvlod_lod as lod;
pub use curvlod_mesh as mesh;
pub use curvlod_metrics as metrics;
pub use curvlod_scene as scene;

/// What most programs use: `use curvlod::prelude::*;`.
pub mod prelude {
    pub use curvlod_curvature::{
        control_sphere, importance, ControlSphereOptions, CurvatureField, ImportanceOptions,
    };
    pub use curvlod_decimate::{simplify, Engine, Guidance, Simplified, SimplifyOptions, Target};
    pub use curvlod_io::{read, write, write_glb, GlbOptions, Model};
    pub use curvlod_lod::{bundle, Levels, LodChain, LodError, LodOptions};
    pub use curvlod_mesh::{shapes, Mesh, Progress, Vec3};
    pub use curvlod_metrics::{Comparison, MetricsOptions};
    pub use curvlod_scene::Scene;
}
