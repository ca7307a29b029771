//! Curvature as the decimator's guidance: the options every decimating command shares, turned
//! into `curvlod_curvature::importance`'s options.

use anyhow::Context as _;
use curvlod_curvature::ImportanceOptions;
use curvlod_decimate::Guidance;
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
    /// The decimator's guidance for `mesh`, or nothing when λ = 0 (plain QEM needs none).
    /// When the voxel budget coarsened the lattice, says so on stderr.
    pub fn guidance(&self, mesh: &Mesh) -> anyhow::Result<Option<Guidance>> {
        let (guidance, warning) = self.guidance_with_warning(mesh)?;
        if let Some(w) = warning {
            eprintln!("warning: curvature: {w}");
        }
        Ok(guidance)
    }

    /// [`CurvatureArgs::guidance`], returning the voxel budget's warning instead of printing
    /// it.
    pub fn guidance_with_warning(
        &self,
        mesh: &Mesh,
    ) -> anyhow::Result<(Option<Guidance>, Option<String>)> {
        if self.curvature_weight <= 0.0 {
            return Ok((None, None));
        }
        let (importance, warning) = curvlod_curvature::importance(mesh, &self.options())
            .context("cannot compute the curvature")?;
        Ok((
            Some(Guidance::new(self.curvature_weight, importance)),
            warning,
        ))
    }

    /// The library's importance options these arguments ask for.
    pub fn options(&self) -> ImportanceOptions {
        let mut o = ImportanceOptions::default();
        o.radii = self.radius.clone();
        o.absolute = self.absolute;
        o.max_voxels = self.max_voxels;
        o
    }
}
