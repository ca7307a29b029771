//! Curvature as the decimator's per-vertex importance: the options every decimating command
//! shares, and the one place that turns them into weights.

use anyhow::Context as _;
use curvlod_curvature::{control_sphere, Combine, ControlSphereOptions};
use curvlod_mesh::Mesh;

/// How curvature guides decimation.
#[derive(clap::Args, Clone, Debug)]
pub struct CurvatureArgs {
    /// λ in cost·(1 + λ·w), w the control-sphere curvature importance in [0, 1]; 0 is plain
    /// quadric error.
    #[arg(long, default_value_t = 0.0)]
    pub curvature_weight: f32,
    /// Control-sphere radii for the curvature (fractions of the longest bounding-box side
    /// unless --absolute); the importance is the largest scaled curvature over them.
    #[arg(long, value_delimiter = ',', default_values_t = [0.02, 0.05, 0.1])]
    pub radius: Vec<f64>,
    /// Radii in model units.
    #[arg(long)]
    pub absolute: bool,
    /// The curvature's voxel budget (surface pieces of its lattice; memory and time grow
    /// with it). Beyond it the lattice is coarsened, with a warning [default: 2^20 plus 1024
    /// per triangle, at most 2^22].
    #[arg(long, value_name = "N")]
    pub max_voxels: Option<u64>,
}

impl CurvatureArgs {
    /// The importance per position of `mesh`, or nothing when λ = 0 (plain QEM needs none).
    /// When the voxel budget coarsened the lattice, says so on stderr.
    pub fn importance(&self, mesh: &Mesh) -> anyhow::Result<Vec<f32>> {
        let (importance, warning) = self.importance_with_warning(mesh)?;
        if let Some(w) = warning {
            eprintln!("warning: curvature: {w}");
        }
        Ok(importance)
    }

    /// [`CurvatureArgs::importance`], returning the voxel budget's warning instead of
    /// printing it.
    pub fn importance_with_warning(
        &self,
        mesh: &Mesh,
    ) -> anyhow::Result<(Vec<f32>, Option<String>)> {
        if self.curvature_weight <= 0.0 {
            return Ok((Vec::new(), None));
        }
        let options = ControlSphereOptions {
            absolute: self.absolute,
            max_voxels: self.max_voxels,
            ..ControlSphereOptions::default()
        };
        let field =
            control_sphere(mesh, &self.radius, &options).context("cannot compute the curvature")?;
        Ok((field.importance(Combine::Max), field.warning()))
    }
}
