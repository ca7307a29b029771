//! Curvature as the decimator's per-vertex importance: the options every decimating command
//! shares, and the one place that turns them into weights.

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
}

impl CurvatureArgs {
    /// The importance per position of `mesh`, or nothing when λ = 0 (plain QEM needs none).
    pub fn importance(&self, mesh: &Mesh) -> anyhow::Result<Vec<f32>> {
        curvlod_batch::importance(mesh, self.curvature_weight, &self.radius, self.absolute)
    }
}
