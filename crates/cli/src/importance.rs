//! Curvature as the decimator's guidance: the options every decimating command shares, turned
//! into `curvlod_curvature::importance`'s options and a `curvlod_decimate::Guidance`.

use anyhow::Context as _;
use curvlod_curvature::{Combine, ImportanceOptions, GUIDED_WEIGHT};
use curvlod_decimate::{most_important, rank_normalized, Guidance, GuidanceForm};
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
    /// The form of guidance.
    #[command(flatten)]
    pub form: GuidanceArgs,
}

impl CurvatureArgs {
    /// λ, after the `--guided` preset.
    pub fn lambda(&self) -> f32 {
        self.form.lambda(self.curvature_weight)
    }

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
        let lambda = self.lambda();
        if lambda <= 0.0 {
            return Ok((None, None));
        }
        let (mut importance, warning) = curvlod_curvature::importance(mesh, &self.options())
            .context("cannot compute the curvature")?;
        if self.form.rank_importance {
            importance = rank_normalized(&importance);
        }
        let guidance = Guidance::new(lambda, importance).with_form(self.form.guidance.into());
        Ok((Some(guidance), warning))
    }

    /// The library's importance options these arguments ask for (the preset's with
    /// `--guided`).
    pub fn options(&self) -> ImportanceOptions {
        self.form
            .options(
                ImportanceOptions::default()
                    .with_radii(self.radius.clone())
                    .with_absolute(self.absolute),
            )
            .with_max_voxels(self.max_voxels)
    }
}

/// Where the importance enters the decimation (`curvlod_decimate::GuidanceForm`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum GuidanceArg {
    /// Each collapse costs cost·(1 + λ·w).
    #[default]
    Cost,
    /// Each vertex's initial quadric is scaled by 1 + λ·w.
    Quadric,
    /// As cost, and a clearly more curved end of an edge stays where it is.
    Placement,
}

impl From<GuidanceArg> for GuidanceForm {
    fn from(g: GuidanceArg) -> Self {
        match g {
            GuidanceArg::Cost => GuidanceForm::Cost,
            GuidanceArg::Quadric => GuidanceForm::Quadric,
            GuidanceArg::Placement => GuidanceForm::Placement,
        }
    }
}

/// How the scales' curvatures combine into one importance (`curvlod_curvature::Combine`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum CombineArg {
    /// The largest scaled curvature over the radii.
    #[default]
    Max,
    /// Their mean.
    Mean,
}

impl From<CombineArg> for Combine {
    fn from(c: CombineArg) -> Self {
        match c {
            CombineArg::Max => Combine::Max,
            CombineArg::Mean => Combine::Mean,
        }
    }
}

/// The form of guidance beyond λ and the radii, each measured by the guidance study
/// (BENCHMARKS.md "Curvature-guided vs plain"), and the `--guided` preset.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct GuidanceArgs {
    /// Where the importance enters: `cost` (cost·(1 + λ·w)), `quadric` (every vertex quadric
    /// scaled by 1 + λ·w) or `placement` (cost, and an edge end more curved than the other by
    /// a quarter of the range stays in place).
    #[arg(long, value_enum, default_value_t = GuidanceArg::Cost)]
    pub guidance: GuidanceArg,
    /// How the radii's scaled curvatures combine into one importance.
    #[arg(long, value_enum, default_value_t = CombineArg::Max)]
    pub combine: CombineArg,
    /// Rank-normalize the importance (each value → the share of positions less curved), so
    /// that it spreads over [0, 1] whatever the curvature's distribution.
    #[arg(long)]
    pub rank_importance: bool,
    /// Lock the most curved PERCENT of the positions (they neither move nor go).
    #[arg(long, value_name = "PERCENT")]
    pub lock_curved: Option<f32>,
    /// Cells per radius of the curvature's lattice (the paper's measure: 10); fewer make
    /// the field cheaper and coarser.
    #[arg(long, value_name = "N")]
    pub cells_per_radius: Option<f64>,
    /// The guided preset: the best guidance the study of BENCHMARKS.md "Curvature-guided vs
    /// plain" found, cost·(1 + 4·w) with the curvature at radius 0.05 on a lattice of 5 cells
    /// per radius. It does not meet that study's goal: it beats plain on screen in 62 % of the
    /// scan cases, not 70 %.
    #[arg(long, conflicts_with_all = ["curvature_weight", "radius", "absolute", "guidance", "combine", "rank_importance", "lock_curved", "cells_per_radius"])]
    pub guided: bool,
}

impl GuidanceArgs {
    /// λ: the preset's with `--guided`, else `lambda`.
    pub fn lambda(&self, lambda: f32) -> f32 {
        if self.guided {
            GUIDED_WEIGHT
        } else {
            lambda
        }
    }

    /// `base` (radii and units as given) with these options: the preset's importance with
    /// `--guided`, else `base` with the combination and lattice asked for.
    pub fn options(&self, base: ImportanceOptions) -> ImportanceOptions {
        if self.guided {
            ImportanceOptions::guided()
        } else {
            base.with_combine(self.combine.into())
                .with_cells_per_radius(self.cells_per_radius)
        }
    }

    /// The positions `--lock-curved` locks under `guidance` (none without it).
    pub fn locked(&self, guidance: Option<&Guidance>) -> Vec<u32> {
        match (self.lock_curved, guidance) {
            (Some(k), Some(g)) => most_important(&g.importance, k / 100.0),
            _ => Vec::new(),
        }
    }

    /// Checks the values clap cannot.
    pub fn check(&self) -> anyhow::Result<()> {
        if let Some(c) = self.cells_per_radius {
            anyhow::ensure!(
                c.is_finite() && (1.0..=64.0).contains(&c),
                "--cells-per-radius {c} is out of range: 1..=64"
            );
        }
        if let Some(k) = self.lock_curved {
            anyhow::ensure!(
                (0.0..=100.0).contains(&k),
                "--lock-curved {k} is out of range: a percentage in 0..=100"
            );
        }
        Ok(())
    }

    /// `lod` and `batch` take λ, the radii and `--guided` only: the other forms are for
    /// `simplify` and `compare`, where the study measured them.
    pub fn check_lod(&self) -> anyhow::Result<()> {
        anyhow::ensure!(
            self.guidance == GuidanceArg::Cost
                && self.combine == CombineArg::Max
                && !self.rank_importance
                && self.lock_curved.is_none()
                && self.cells_per_radius.is_none(),
            "lod and batch take --curvature-weight, --radius or --guided; --guidance, \
             --combine, --rank-importance, --lock-curved and --cells-per-radius are for \
             simplify and compare"
        );
        Ok(())
    }
}
