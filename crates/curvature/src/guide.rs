//! What the rest of curvlod takes from the measure: the decimator's per-position importance, and
//! the colouring of a model by its curvature of "Analysis of surface curvature for polygonal
//! models" (section 4: one hue per scale).

use curvlod_mesh::{Mesh, Vec4};

use crate::{control_sphere, Combine, ControlSphereOptions, CurvatureError, CurvatureField};

/// How the curvature becomes an importance. Every field has the documented default.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct ImportanceOptions {
    /// The control-sphere radii, fractions of the longest bounding-box side unless
    /// `absolute`. Default 0.02, 0.05, 0.1.
    pub radii: Vec<f64>,
    /// Radii in model units. Default `false`.
    pub absolute: bool,
    /// The voxel budget (see [`ControlSphereOptions::max_voxels`]). Default `None`.
    pub max_voxels: Option<u64>,
    /// How the scales combine. Default [`Combine::Max`].
    pub combine: Combine,
    /// Cells per radius of the lattice (see [`ControlSphereOptions::cells_per_radius`]);
    /// fewer make the field cheaper and coarser. Default `None`: the paper's 10.
    pub cells_per_radius: Option<f64>,
}

impl ImportanceOptions {
    /// This value with [`ImportanceOptions::radii`] set to `radii`.
    pub fn with_radii(mut self, radii: Vec<f64>) -> Self {
        self.radii = radii;
        self
    }

    /// This value with [`ImportanceOptions::absolute`] set to `absolute`.
    pub fn with_absolute(mut self, absolute: bool) -> Self {
        self.absolute = absolute;
        self
    }

    /// This value with [`ImportanceOptions::max_voxels`] set to `max_voxels`.
    pub fn with_max_voxels(mut self, max_voxels: Option<u64>) -> Self {
        self.max_voxels = max_voxels;
        self
    }

    /// This value with [`ImportanceOptions::combine`] set to `combine`.
    pub fn with_combine(mut self, combine: Combine) -> Self {
        self.combine = combine;
        self
    }

    /// This value with [`ImportanceOptions::cells_per_radius`] set to `cells_per_radius`.
    pub fn with_cells_per_radius(mut self, cells_per_radius: Option<f64>) -> Self {
        self.cells_per_radius = cells_per_radius;
        self
    }

    /// The importance of the guided preset (`--guided`): one radius, 0.05 of the longest
    /// side, on a lattice of 5 cells per radius, about a third of the default three-radius
    /// field's time. With [`GUIDED_WEIGHT`] on the cost it was the best guidance the study of
    /// BENCHMARKS.md "Curvature-guided vs plain" found, and it still misses that study's goal
    /// (it beats plain on screen in 62 % of the scan cases, not 70 %).
    pub fn guided() -> Self {
        ImportanceOptions::default()
            .with_radii(vec![0.05])
            .with_cells_per_radius(Some(5.0))
    }
}

/// λ of the guided preset (with [`ImportanceOptions::guided`]; the cost form).
pub const GUIDED_WEIGHT: f32 = 4.0;

impl Default for ImportanceOptions {
    fn default() -> Self {
        ImportanceOptions {
            radii: vec![0.02, 0.05, 0.1],
            absolute: false,
            max_voxels: None,
            combine: Combine::Max,
            cells_per_radius: None,
        }
    }
}

/// The decimator's importance, one value in [0, 1] per position of `mesh` (see
/// [`CurvatureField::importance`]), with the voxel budget's warning when it coarsened the
/// lattice (see [`CurvatureField::warning`]).
pub fn importance(
    mesh: &Mesh,
    options: &ImportanceOptions,
) -> Result<(Vec<f32>, Option<String>), CurvatureError> {
    let mut o = ControlSphereOptions::default()
        .with_absolute(options.absolute)
        .with_max_voxels(options.max_voxels);
    if let Some(c) = options.cells_per_radius {
        o = o.with_cells_per_radius(c);
    }
    let field = control_sphere(mesh, &options.radii, &o)?;
    Ok((field.importance(options.combine), field.warning()))
}

/// The paper's section 4 colouring, one RGBA colour per vertex: one hue per scale, intensity
/// by curvature (each scale divided by its largest value), the scales added and clamped.
/// Undefined vertices add nothing.
pub fn vertex_colors(field: &CurvatureField) -> Vec<Vec4> {
    const HUES: [[f32; 3]; 6] = [
        [1.0, 0.2, 0.1],
        [0.1, 0.9, 0.2],
        [0.2, 0.3, 1.0],
        [1.0, 0.8, 0.0],
        [0.9, 0.1, 0.9],
        [0.0, 0.9, 0.9],
    ];
    let n = field.scales.first().map_or(0, |s| s.curvature.len());
    let mut out = vec![Vec4::new(0.0, 0.0, 0.0, 1.0); n];
    for (i, s) in field.scales.iter().enumerate() {
        let hue = HUES[i % HUES.len()];
        let max = s
            .curvature
            .iter()
            .filter(|c| !c.is_nan())
            .fold(0.0f32, |m, &c| m.max(c));
        for (o, &c) in out.iter_mut().zip(&s.curvature) {
            let t = if c.is_nan() || max <= 0.0 {
                0.0
            } else {
                c / max
            };
            for k in 0..3 {
                o[k] = (o[k] + hue[k] * t).min(1.0);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use curvlod_mesh::shapes;

    #[test]
    fn a_sphere_is_equally_important_everywhere_and_one_colour() {
        // Constant curvature: every vertex of a fine sphere is about as important as the
        // most important one, and takes about the full hue of each scale.
        let mesh = shapes::icosphere(1.0, 4);
        let o = ImportanceOptions::default().with_radii(vec![0.1]);
        let (w, warning) = importance(&mesh, &o).unwrap();
        assert_eq!(w.len(), mesh.vertex_count());
        assert!(warning.is_none());
        let min = w.iter().copied().fold(f32::INFINITY, f32::min);
        assert!(min > 0.9, "least important vertex {min}");
        let field = control_sphere(&mesh, &[0.1], &ControlSphereOptions::default()).unwrap();
        for c in vertex_colors(&field) {
            assert!(c.x > 0.9 && (c.y - 0.2).abs() < 0.03 && c.w == 1.0, "{c}");
        }
    }

    #[test]
    fn a_flat_grid_has_no_importance_and_stays_black() {
        let mesh = shapes::grid(20, 20);
        let o = ImportanceOptions::default().with_radii(vec![0.1]);
        let (w, _) = importance(&mesh, &o).unwrap();
        // A plane fits every ball exactly: curvature 0 everywhere, so no importance at all.
        assert!(w.iter().all(|&v| v == 0.0), "{w:?}");
        let field = control_sphere(&mesh, &[0.1], &ControlSphereOptions::default()).unwrap();
        assert!(vertex_colors(&field)
            .iter()
            .all(|c| *c == Vec4::new(0.0, 0.0, 0.0, 1.0)));
    }
}
