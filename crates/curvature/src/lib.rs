//! The control-sphere curvature measure of curvlod.
//!
//! Implements the control-sphere measure of *"Analysis of surface curvature for polygonal
//! models"* (its sections 3 to 5), with the choices the paper leaves open settled as
//! docs/curvature.md in the repository says:
//!
//! 1. the model is normalized so that its longest bounding-box side is 1 (radii are relative
//!    to that unless [`ControlSphereOptions::absolute`]);
//! 2. a sparse octree marks the cells the triangles overlap (exact separating-axis test), root
//!    cell `[−h/2, 1 + h/2]³` so that the grid is mirror-symmetric, depth per scale with
//!    h ≤ R/10; each marked cell gives one point on the surface (or its centre);
//! 3. for every vertex and radius R, the points within R of the vertex are fitted by a plane
//!    (total least squares through their centroid);
//! 4. GF = w1 · ratio + w2 · statFitPlane and curvature = 1 − GF, with
//!    statFitPlane = 1 − Σ|d| / (N·R), ratio = min(N/OptPlane, OptPlane/N) and
//!    OptPlane = πR²‖n‖₁/h², the number of cells a plane through the ball's centre marks.
//!
//! # What the measure is
//! Unsigned (convex and concave score the same) and Euclidean: a nearby sheet inside the ball
//! enters the fit. For small R it tracks R · g(k1, k2), where g is the mean over the unit disc
//! of |k1 x² + k2 y² − (k1 + k2)/4| / 2: a sphere of radius r gives R/(8r), a cylinder
//! 0.1034 R/r, a saddle z = k(x² − y²)/2 gives R k/(2π). It is *not* mean curvature: on a torus
//! its ranking correlates with R·g and negatively with |H|. With the default weights
//! (w1 = 0, w2 = 1) a 90° edge (0.160 at R = 0.1 on a unit cube) scores slightly above a cube
//! corner (0.150); with w1 > 0 the count term ranks a corner above an edge (a plane marks
//! OptPlane cells, an edge 0.707 of them, a corner 0.433).
//!
//! Vertices whose ball holds fewer than 3 points, or points on a line, are *undefined*
//! (flagged, NaN), never reported as a perfect fit.
//!
//! # Modes
//! * voxels (default): the paper's algorithm, per-vertex cost independent of R;
//! * exact ([`ControlSphereOptions::exact`]): the h → 0 limit of the same measure, integrating
//!   over the triangles clipped to each ball. The reference, and the way to small R.
//!
//! # Memory: the voxel budget
//! The lattice's memory and time grow with the surface pieces (triangle-cell overlaps) at the
//! finest depth, that is with the area over h², not with the mesh: a soup of 100 large
//! triangles at R = 0.02 makes 5.7 million. Before voxelizing, the pieces are estimated from
//! the triangles (projected area, outline and count; within 1 % on scans and soups), and when
//! the estimate exceeds [`ControlSphereOptions::max_voxels`] (default
//! [`default_max_voxels`]: 2^20 plus 1024 per triangle, at most 2^22) the finest depth is
//! lowered until it fits. [`CurvatureField::coarsened`] and [`CurvatureField::warning`] say
//! so, and [`ScaleField::coarsened`] marks the scales whose h then exceeds R / 10. Within the
//! budget nothing changes, bit for bit.
//!
//! Several radii in one call share one octree. [`CurvatureField::importance`] combines the
//! scales into one weight per vertex for the decimator. Output is the same bit for bit at any
//! thread count (vertices are independent and every sum is exact, see `grid`).
//!
//! What this crate is not for: reading or writing files, colouring, or choosing which edges to
//! collapse (the decimator takes the plain `&[f32]` weights).
#![warn(missing_docs)]

mod exact;
mod fit;
mod grid;
mod guide;
mod measure;
mod voxel;

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use curvlod_mesh::{Mesh, Normalization, Progress, Vec3};
use glam::DVec3;
use rayon::prelude::*;
use thiserror::Error;

pub use fit::PlaneFit;
pub use guide::{importance, vertex_colors, ImportanceOptions, GUIDED_WEIGHT};
pub use voxel::PointPlacement;

use exact::ExactSurface;
use grid::{BallGrid, Sample, Scratch};

/// The deepest octree: 2^16 cells per axis (h = 1.5e−5). Deeper grids would need more than
/// 32 bits per lattice coordinate, and the memory of a surface voxelized that finely exceeds
/// any machine this runs on; exact mode serves such radii.
pub const MAX_DEPTH: u32 = 16;

/// The default voxel budget's floor: a mesh of a few triangles still gets the paper's lattice
/// at the usual radii (a unit cube's six faces at R = 0.03, a sphere's at R = 0.02).
pub const MIN_DEFAULT_MAX_VOXELS: u64 = 1 << 20;

/// The default voxel budget grows by this much per triangle, up to [`MAX_DEFAULT_MAX_VOXELS`].
pub const DEFAULT_VOXELS_PER_TRIANGLE: u64 = 1024;

/// The default voxel budget's cap: about 4.2 million surface pieces, a few hundred MB at the
/// peak (about 90 bytes per piece), so that any mesh under a million triangles stays under
/// 1 GB. The turbine blade (199k triangles) needs 1.5 million at the radii 0.02, 0.05, 0.1
/// and 3.7 million at 0.01.
pub const MAX_DEFAULT_MAX_VOXELS: u64 = 1 << 22;

/// The voxel budget when [`ControlSphereOptions::max_voxels`] is `None`: 2^20 plus 1024 per
/// triangle, at most 2^22. Bounded by the mesh: a soup of a hundred large triangles gets
/// about a million pieces, not the hundreds of millions its area over h² would take.
pub fn default_max_voxels(triangles: usize) -> u64 {
    MIN_DEFAULT_MAX_VOXELS
        .saturating_add(DEFAULT_VOXELS_PER_TRIANGLE.saturating_mul(triangles as u64))
        .min(MAX_DEFAULT_MAX_VOXELS)
}

/// Vertices per parallel task: large enough that scheduling costs nothing, small enough that
/// the progress callback moves.
const CHUNK: usize = 2048;

/// How the measure is computed. Every field has the documented default.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct ControlSphereOptions {
    /// Weight of the count term N/OptPlane. Default 0 (the paper's results section).
    pub w1: f64,
    /// Weight of statFitPlane. Default 1.
    pub w2: f64,
    /// The point each marked cell contributes. Default [`PointPlacement::Surface`].
    pub points: PointPlacement,
    /// One octree depth for every scale instead of the depth each scale needs. Default `None`.
    pub depth: Option<u32>,
    /// Cells per radius: each scale's depth is the shallowest with h ≤ R / this. Default 10
    /// (docs/curvature.md): a ball then holds about 300 to 1300 points.
    pub cells_per_radius: f64,
    /// The plane through the points of a ball. Default [`PlaneFit::Centroid`].
    pub fit: PlaneFit,
    /// The h → 0 limit instead of voxels. Default `false`.
    pub exact: bool,
    /// Radii in model units instead of fractions of the longest bounding-box side. Default
    /// `false`.
    pub absolute: bool,
    /// The voxel budget: the most surface pieces (triangle-cell overlaps, estimated before
    /// voxelizing; memory and time grow with them) the lattice may have. When the depths the
    /// radii ask for would exceed it, the finest depth is lowered until the estimate fits and
    /// [`CurvatureField::coarsened`] says so: the affected scales then have h > R /
    /// `cells_per_radius`, a coarser measure than the paper's. Default `None`:
    /// [`default_max_voxels`] of the mesh's triangle count.
    pub max_voxels: Option<u64>,
}

impl ControlSphereOptions {
    /// This value with [`ControlSphereOptions::w1`] set to `w1`.
    pub fn with_w1(mut self, w1: f64) -> Self {
        self.w1 = w1;
        self
    }

    /// This value with [`ControlSphereOptions::w2`] set to `w2`.
    pub fn with_w2(mut self, w2: f64) -> Self {
        self.w2 = w2;
        self
    }

    /// This value with [`ControlSphereOptions::points`] set to `points`.
    pub fn with_points(mut self, points: PointPlacement) -> Self {
        self.points = points;
        self
    }

    /// This value with [`ControlSphereOptions::depth`] set to `depth`.
    pub fn with_depth(mut self, depth: Option<u32>) -> Self {
        self.depth = depth;
        self
    }

    /// This value with [`ControlSphereOptions::cells_per_radius`] set to `cells_per_radius`.
    pub fn with_cells_per_radius(mut self, cells_per_radius: f64) -> Self {
        self.cells_per_radius = cells_per_radius;
        self
    }

    /// This value with [`ControlSphereOptions::fit`] set to `fit`.
    pub fn with_fit(mut self, fit: PlaneFit) -> Self {
        self.fit = fit;
        self
    }

    /// This value with [`ControlSphereOptions::exact`] set to `exact`.
    pub fn with_exact(mut self, exact: bool) -> Self {
        self.exact = exact;
        self
    }

    /// This value with [`ControlSphereOptions::absolute`] set to `absolute`.
    pub fn with_absolute(mut self, absolute: bool) -> Self {
        self.absolute = absolute;
        self
    }

    /// This value with [`ControlSphereOptions::max_voxels`] set to `max_voxels`.
    pub fn with_max_voxels(mut self, max_voxels: Option<u64>) -> Self {
        self.max_voxels = max_voxels;
        self
    }
}

impl Default for ControlSphereOptions {
    fn default() -> Self {
        ControlSphereOptions {
            w1: 0.0,
            w2: 1.0,
            points: PointPlacement::Surface,
            depth: None,
            cells_per_radius: 10.0,
            fit: PlaneFit::Centroid,
            exact: false,
            absolute: false,
            max_voxels: None,
        }
    }
}

/// Why the measure cannot be computed.
#[derive(Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum CurvatureError {
    /// No radius was given.
    #[error("no radius given")]
    NoRadius,
    /// A radius is zero, negative or not finite.
    #[error("radius {0} is not a positive finite number")]
    BadRadius(f64),
    /// A weight is negative or not finite.
    #[error("weights must be finite and non-negative, got w1 = {w1}, w2 = {w2}")]
    BadWeights {
        /// w1 as given.
        w1: f64,
        /// w2 as given.
        w2: f64,
    },
    /// `cells_per_radius` is not a positive finite number.
    #[error("cells per radius must be positive and finite, got {0}")]
    BadCellsPerRadius(f64),
    /// The depth option is outside `1..=MAX_DEPTH`.
    #[error("octree depth {0} is outside 1..={MAX_DEPTH}")]
    BadDepth(u32),
    /// A radius needs a deeper octree than [`MAX_DEPTH`].
    #[error("radius {radius} needs octree depth {depth}, beyond {MAX_DEPTH}; use exact mode")]
    TooDeep {
        /// The radius as given.
        radius: f64,
        /// The depth it needs.
        depth: u32,
    },
    /// The depth option needs more voxels than the budget allows.
    #[error(
        "octree depth {depth} needs about {voxels} voxels, over the budget of {max_voxels}; \
         raise the voxel budget or lower the depth"
    )]
    OverBudget {
        /// The depth asked for.
        depth: u32,
        /// The estimated voxels at that depth.
        voxels: u64,
        /// The budget.
        max_voxels: u64,
    },
    /// Even the coarsest lattice (depth 1) needs more voxels than the budget allows.
    #[error("a voxel budget of {max_voxels} is below the {needed} voxels of the coarsest lattice")]
    BudgetTooSmall {
        /// The budget.
        max_voxels: u64,
        /// The estimated voxels at depth 1.
        needed: u64,
    },
    /// The mesh has no triangles.
    #[error("the mesh has no triangles")]
    NoTriangles,
    /// Every triangle has zero area.
    #[error("all {0} triangles are degenerate (zero area)")]
    AllDegenerate(usize),
}

/// A fitted plane in model coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// Unit normal (its sign is arbitrary: the measure is unsigned).
    pub normal: Vec3,
    /// The point of the plane closest to the vertex.
    pub point: Vec3,
}

/// Statistics of GF over the defined vertices of one scale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScaleStats {
    /// Mean GF (1 − mean curvature). NaN when no vertex is defined.
    pub mean: f64,
    /// Standard deviation of GF (population).
    pub std: f64,
    /// Smallest GF.
    pub min: f64,
    /// Largest GF.
    pub max: f64,
    /// Vertices where the measure is undefined.
    pub undefined: usize,
    /// Wall time of this scale (its grid and all its vertices; not the shared octree).
    pub seconds: f64,
}

/// The measure at one radius, per vertex.
#[derive(Clone, Debug, PartialEq)]
pub struct ScaleField {
    /// The radius as given.
    pub radius: f64,
    /// The radius relative to the longest bounding-box side.
    pub relative_radius: f64,
    /// The octree depth used (`None` in exact mode).
    pub depth: Option<u32>,
    /// The cell size h relative to the longest side (`None` in exact mode).
    pub cell_size: Option<f64>,
    /// 1 − GF per vertex; NaN where undefined.
    pub curvature: Vec<f32>,
    /// GF per vertex; NaN where undefined.
    pub gf: Vec<f32>,
    /// Points in the ball per vertex (exact mode: triangles meeting the ball).
    pub count: Vec<u32>,
    /// The fitted plane per vertex; `None` exactly where the measure is undefined.
    pub planes: Vec<Option<Plane>>,
    /// GF statistics.
    pub stats: ScaleStats,
    /// True when the voxel budget gave this scale a coarser depth than h ≤ R /
    /// `cells_per_radius` asks for.
    pub coarsened: bool,
}

impl ScaleField {
    /// True when the measure is undefined at vertex `v` (N < 3 or the points are collinear).
    pub fn is_undefined(&self, v: usize) -> bool {
        self.planes[v].is_none()
    }
}

/// The measure at every vertex and every radius of one call.
#[derive(Clone, Debug, PartialEq)]
pub struct CurvatureField {
    /// One entry per radius, in the order given.
    pub scales: Vec<ScaleField>,
    /// Wall time of the shared octree (0 in exact mode).
    pub octree_seconds: f64,
    /// Surface pieces (triangle-cell overlaps) made at the finest depth (0 in exact mode).
    pub voxels: usize,
    /// Their estimate, the number the budget is checked against (0 in exact mode).
    pub estimated_voxels: u64,
    /// The voxel budget that applied.
    pub max_voxels: u64,
    /// Set when the budget lowered the finest depth.
    pub coarsened: Option<Coarsening>,
}

/// How the voxel budget coarsened the lattice.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Coarsening {
    /// The finest depth the radii ask for (h ≤ R / `cells_per_radius`).
    pub wanted_depth: u32,
    /// The estimated voxels at that depth.
    pub wanted_voxels: u64,
    /// The finest depth used.
    pub depth: u32,
}

/// How [`CurvatureField::importance`] combines the scales.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Combine {
    /// The largest scaled curvature over the scales: a vertex matters when it is curved at
    /// any scale.
    #[default]
    Max,
    /// The mean scaled curvature over the scales.
    Mean,
}

impl CurvatureField {
    /// A sentence for the user when the voxel budget coarsened the lattice: which scales,
    /// to what R/h, and how many voxels the paper's lattice would need.
    pub fn warning(&self) -> Option<String> {
        let c = self.coarsened?;
        let scales: Vec<String> = self
            .scales
            .iter()
            .filter(|s| s.coarsened)
            .map(|s| {
                let h = s.cell_size.unwrap_or(f64::NAN);
                format!("R = {} at h = R/{:.1}", s.radius, s.relative_radius / h)
            })
            .collect();
        Some(format!(
            "the voxel budget of {} coarsened the lattice from depth {} (about {} voxels) to \
             depth {}: {}; the measure there is coarser than the paper's",
            self.max_voxels,
            c.wanted_depth,
            c.wanted_voxels,
            c.depth,
            scales.join(", ")
        ))
    }

    /// One importance in [0, 1] per vertex, for the decimator.
    ///
    /// Each scale's curvature is divided by its largest value over the mesh, so that every
    /// scale spans [0, 1]: raw values grow like R, and unscaled the largest radius would
    /// drown the others. Undefined vertices count 0 at that scale. The scaled values are then
    /// combined as `combine` says.
    pub fn importance(&self, combine: Combine) -> Vec<f32> {
        let n = self.scales.first().map_or(0, |s| s.curvature.len());
        let mut out = vec![0.0f32; n];
        for s in &self.scales {
            let max = s
                .curvature
                .iter()
                .filter(|c| !c.is_nan())
                .fold(0.0f32, |m, &c| m.max(c));
            let inv = if max > 0.0 { 1.0 / max } else { 0.0 };
            for (o, &c) in out.iter_mut().zip(&s.curvature) {
                let v = if c.is_nan() { 0.0 } else { (c * inv).max(0.0) };
                *o = match combine {
                    Combine::Max => o.max(v),
                    Combine::Mean => *o + v / self.scales.len() as f32,
                };
            }
        }
        out
    }
}

/// The measure at every vertex of `mesh` for every radius in `radii`.
pub fn control_sphere(
    mesh: &Mesh,
    radii: &[f64],
    options: &ControlSphereOptions,
) -> Result<CurvatureField, CurvatureError> {
    control_sphere_with_progress(mesh, radii, options, &|_| {})
}

/// [`control_sphere`], calling `progress` (stage `"curvature"`) as vertices finish (total = vertices ×
/// radii). Calls may come from several threads and out of order.
pub fn control_sphere_with_progress(
    mesh: &Mesh,
    radii: &[f64],
    options: &ControlSphereOptions,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<CurvatureField, CurvatureError> {
    validate(mesh, radii, options)?;
    let norm = mesh.normalization();
    let budget = options
        .max_voxels
        .unwrap_or_else(|| default_max_voxels(mesh.triangle_count()));
    let to_unit = |p: Vec3| (p.as_dvec3() - norm.offset.as_dvec3()) * norm.scale as f64;
    let positions: Vec<DVec3> = mesh.positions().iter().map(|&p| to_unit(p)).collect();
    let triangles: Vec<[DVec3; 3]> = mesh
        .triangles()
        .iter()
        .map(|t| t.map(|i| positions[i as usize]))
        .collect();
    if triangles
        .iter()
        .all(|[a, b, c]| (*b - *a).cross(*c - *a).length_squared() == 0.0)
    {
        return Err(CurvatureError::AllDegenerate(triangles.len()));
    }
    let relative: Vec<f64> = radii
        .iter()
        .map(|&r| {
            if options.absolute {
                r * norm.scale as f64
            } else {
                r
            }
        })
        .collect();
    let order = spatial_order(&positions);
    let total = positions.len() * radii.len();
    let done = AtomicUsize::new(0);
    let run = Run {
        positions: &positions,
        order: &order,
        options,
        norm,
        progress,
        done: &done,
        total,
    };
    if options.exact {
        let surface = ExactSurface::new(triangles);
        let scales = radii
            .iter()
            .zip(&relative)
            .map(|(&radius, &r)| {
                let start = Instant::now();
                let samples = run.samples(|vertices, _, out| {
                    out.extend(
                        vertices
                            .iter()
                            .map(|&v| surface.sample(positions[v as usize], r, options.fit)),
                    )
                });
                run.scale(
                    radius,
                    r,
                    None,
                    &samples,
                    |v, p| (positions[v], p.normal, p.offset),
                    start,
                )
            })
            .collect();
        return Ok(CurvatureField {
            scales,
            octree_seconds: 0.0,
            voxels: 0,
            estimated_voxels: 0,
            max_voxels: budget,
            coarsened: None,
        });
    }
    let extent = voxel::Extent::of(&triangles);
    let wanted = scale_depths(radii, &relative, options, None)?;
    let (depths, coarsened) = budget_depths(radii, &relative, options, &wanted, &extent, budget)?;
    let finest = *depths.iter().max().expect("radii are not empty");
    let cells = (1u64 << finest) as f64;
    // h = 1/(2^D − 1) at the finest depth: model [0, 1] ↦ cell units [0.5, 2^D − 0.5].
    let to_cells = |p: DVec3| p * (cells - 1.0) + DVec3::splat(0.5);
    let start = Instant::now();
    let tris_cells: Vec<[DVec3; 3]> = triangles.iter().map(|t| t.map(to_cells)).collect();
    let mut unique = depths.clone();
    unique.sort_unstable();
    unique.dedup();
    let (levels, voxels) = voxel::voxelize(&tris_cells, finest, &unique, options.points);
    let octree_seconds = start.elapsed().as_secs_f64();
    let root = cells / (cells - 1.0);
    let scales = radii
        .iter()
        .zip(&relative)
        .zip(depths.iter().zip(&wanted))
        .map(|((&radius, &r), (&d, &wanted_d))| {
            let start = Instant::now();
            let level = &levels[unique.binary_search(&d).expect("every depth was built")];
            let h = root / (1u64 << d) as f64;
            let grid = BallGrid::new(level, r / h);
            let down = 0.5f64.powi((finest - d) as i32);
            let origin = grid.snap(DVec3::splat(0.5 * down));
            let origin = DVec3::new(origin[0] as f64, origin[1] as f64, origin[2] as f64);
            let snapped = |v: usize| grid.snap(to_cells(positions[v]) * down);
            let samples = run.samples(|vertices, scratch, out| {
                let snaps: Vec<[i32; 3]> = vertices.iter().map(|&v| snapped(v as usize)).collect();
                let models: Vec<DVec3> = snaps
                    .iter()
                    .map(|s| DVec3::new(s[0] as f64, s[1] as f64, s[2] as f64) - origin)
                    .collect();
                grid.sample_block(&snaps, &models, options.fit, scratch, out)
            });
            // Lattice steps back to the normalized model: one step is h·step_cells.
            let unit = h * grid.step_cells();
            let mut field = run.scale(
                radius,
                r,
                Some((d, h)),
                &samples,
                |v, p| {
                    let s = snapped(v);
                    let lattice = DVec3::new(s[0] as f64, s[1] as f64, s[2] as f64) - origin;
                    (lattice * unit, p.normal, p.offset * unit)
                },
                start,
            );
            field.coarsened = d < wanted_d;
            field
        })
        .collect();
    Ok(CurvatureField {
        scales,
        octree_seconds,
        voxels,
        estimated_voxels: extent.pieces(cells - 1.0) as u64,
        max_voxels: budget,
        coarsened,
    })
}

fn validate(mesh: &Mesh, radii: &[f64], o: &ControlSphereOptions) -> Result<(), CurvatureError> {
    if radii.is_empty() {
        return Err(CurvatureError::NoRadius);
    }
    if let Some(&r) = radii.iter().find(|r| !(r.is_finite() && **r > 0.0)) {
        return Err(CurvatureError::BadRadius(r));
    }
    if !(o.w1.is_finite() && o.w2.is_finite() && o.w1 >= 0.0 && o.w2 >= 0.0) {
        return Err(CurvatureError::BadWeights { w1: o.w1, w2: o.w2 });
    }
    if !(o.cells_per_radius.is_finite() && o.cells_per_radius > 0.0) {
        return Err(CurvatureError::BadCellsPerRadius(o.cells_per_radius));
    }
    if let Some(d) = o.depth {
        if !(1..=MAX_DEPTH).contains(&d) {
            return Err(CurvatureError::BadDepth(d));
        }
    }
    if mesh.triangle_count() == 0 {
        return Err(CurvatureError::NoTriangles);
    }
    Ok(())
}

/// The depths of [`scale_depths`] within the voxel budget, and how they were coarsened: the
/// finest depth is the deepest, at most the one the radii want, whose estimated pieces fit.
fn budget_depths(
    radii: &[f64],
    relative: &[f64],
    o: &ControlSphereOptions,
    wanted: &[u32],
    extent: &voxel::Extent,
    budget: u64,
) -> Result<(Vec<u32>, Option<Coarsening>), CurvatureError> {
    let voxels_at = |d: u32| extent.pieces(((1u64 << d) - 1) as f64);
    let wanted_depth = *wanted.iter().max().expect("radii are not empty");
    let fits = |d: u32| voxels_at(d) <= budget as f64;
    if fits(wanted_depth) {
        return Ok((wanted.to_vec(), None));
    }
    if o.depth.is_some() {
        return Err(CurvatureError::OverBudget {
            depth: wanted_depth,
            voxels: voxels_at(wanted_depth) as u64,
            max_voxels: budget,
        });
    }
    let Some(depth) = (1..wanted_depth).rev().find(|&d| fits(d)) else {
        return Err(CurvatureError::BudgetTooSmall {
            max_voxels: budget,
            needed: voxels_at(1).ceil() as u64,
        });
    };
    let depths = scale_depths(radii, relative, o, Some(depth))?;
    Ok((
        depths,
        Some(Coarsening {
            wanted_depth,
            wanted_voxels: voxels_at(wanted_depth) as u64,
            depth,
        }),
    ))
}

/// The octree depth of each scale: the shallowest d with h_d ≤ R / cells_per_radius, where
/// h_d = L / 2^d and the root side L = 1 + h_D depends on the finest depth D; no depth finer
/// than `cap` (the voxel budget's), the scales that would need one get `cap`.
fn scale_depths(
    radii: &[f64],
    relative: &[f64],
    o: &ControlSphereOptions,
    cap: Option<u32>,
) -> Result<Vec<u32>, CurvatureError> {
    if let Some(d) = o.depth {
        return Ok(vec![d; radii.len()]);
    }
    // The finest: 1/(2^D − 1) ≤ h_max  ⇔  2^D ≥ 1/h_max + 1.
    let need = |h_max: f64| (1.0 / h_max + 1.0).log2().ceil().max(1.0) as u32;
    let (i_min, r_min) = relative
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .expect("radii are not empty");
    let finest = need(r_min / o.cells_per_radius);
    if finest > MAX_DEPTH {
        return Err(CurvatureError::TooDeep {
            radius: radii[i_min],
            depth: finest,
        });
    }
    let finest = cap.map_or(finest, |c| finest.min(c));
    let root = (1u64 << finest) as f64 / ((1u64 << finest) - 1) as f64;
    Ok(relative
        .iter()
        .map(|&r| {
            let h_max = r / o.cells_per_radius;
            (1..=finest)
                .find(|&d| root / (1u64 << d) as f64 <= h_max)
                .unwrap_or(finest)
        })
        .collect())
}

/// Vertices sorted by their Morton code on a 2^10 grid: neighbours in the order share their
/// balls' points, which keeps them in cache. The order only affects speed, never a result.
fn spatial_order(positions: &[DVec3]) -> Vec<u32> {
    let key = |p: DVec3| {
        let c = (p.clamp(DVec3::ZERO, DVec3::ONE) * 1023.0).as_uvec3();
        let mut k = 0u64;
        for bit in 0..10 {
            k |= (((c.x >> bit) & 1) as u64) << (3 * bit);
            k |= (((c.y >> bit) & 1) as u64) << (3 * bit + 1);
            k |= (((c.z >> bit) & 1) as u64) << (3 * bit + 2);
        }
        k
    };
    // Keys computed once, in parallel; (key, index) pairs are distinct, so the unstable sort
    // gives the one order.
    let mut keyed: Vec<(u64, u32)> = positions
        .par_iter()
        .enumerate()
        .map(|(i, &p)| (key(p), i as u32))
        .collect();
    keyed.par_sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

/// What every scale of one call shares.
struct Run<'a> {
    positions: &'a [DVec3],
    order: &'a [u32],
    options: &'a ControlSphereOptions,
    norm: Normalization,
    progress: &'a (dyn Fn(Progress) + Sync),
    done: &'a AtomicUsize,
    total: usize,
}

impl Run<'_> {
    /// `sample(vertices, scratch, out)` pushes to `out` one sample per vertex of `vertices`
    /// (a run of the spatial order); called in parallel, the samples come back in vertex
    /// order.
    fn samples(
        &self,
        sample: impl Fn(&[u32], &mut Scratch, &mut Vec<Sample>) + Sync,
    ) -> Vec<Sample> {
        let chunks: Vec<(&[u32], Vec<Sample>)> = self
            .order
            .par_chunks(CHUNK)
            .map(|chunk| {
                let mut scratch = Scratch::default();
                let mut out = Vec::with_capacity(chunk.len());
                sample(chunk, &mut scratch, &mut out);
                assert_eq!(out.len(), chunk.len(), "one sample per vertex");
                let done = self.done.fetch_add(chunk.len(), Ordering::Relaxed) + chunk.len();
                (self.progress)(Progress::new("curvature", done as u64, self.total as u64));
                (chunk, out)
            })
            .collect();
        let mut samples = vec![None; self.positions.len()];
        for (chunk, out) in chunks {
            for (&v, s) in chunk.iter().zip(out) {
                samples[v as usize] = Some(s);
            }
        }
        samples
            .into_iter()
            .map(|s| s.expect("every vertex is in the order"))
            .collect()
    }

    /// One scale's field from its samples. `locate(v, plane)` gives, in normalized model
    /// units, the (snapped) vertex, the plane normal and the plane offset along it.
    fn scale(
        &self,
        radius: f64,
        relative_radius: f64,
        cells: Option<(u32, f64)>,
        samples: &[Sample],
        locate: impl Fn(usize, &fit::FittedPlane) -> (DVec3, DVec3, f64),
        start: Instant,
    ) -> ScaleField {
        let (w1, w2) = (self.options.w1, self.options.w2);
        let n = samples.len();
        let mut curvature = Vec::with_capacity(n);
        let mut gf = Vec::with_capacity(n);
        let mut count = Vec::with_capacity(n);
        let mut planes = Vec::with_capacity(n);
        let (mut sum, mut sum2, mut min, mut max, mut undefined) =
            (0.0f64, 0.0f64, f64::INFINITY, f64::NEG_INFINITY, 0usize);
        for (v, s) in samples.iter().enumerate() {
            count.push(s.count);
            match &s.plane {
                Some(p) => {
                    let g = w1 * s.count_ratio + w2 * (1.0 - s.error);
                    gf.push(g as f32);
                    curvature.push((1.0 - g) as f32);
                    sum += g;
                    sum2 += g * g;
                    min = min.min(g);
                    max = max.max(g);
                    let (vertex, normal, offset) = locate(v, p);
                    let foot = vertex + normal * offset;
                    planes.push(Some(Plane {
                        normal: normal.as_vec3(),
                        point: self.norm.invert(foot.as_vec3()),
                    }));
                }
                None => {
                    gf.push(f32::NAN);
                    curvature.push(f32::NAN);
                    planes.push(None);
                    undefined += 1;
                }
            }
        }
        let defined = (n - undefined) as f64;
        let mean = sum / defined;
        let stats = ScaleStats {
            mean,
            std: (sum2 / defined - mean * mean).max(0.0).sqrt(),
            min: if defined > 0.0 { min } else { f64::NAN },
            max: if defined > 0.0 { max } else { f64::NAN },
            undefined,
            seconds: start.elapsed().as_secs_f64(),
        };
        ScaleField {
            radius,
            relative_radius,
            depth: cells.map(|c| c.0),
            cell_size: cells.map(|c| c.1),
            curvature,
            gf,
            count,
            planes,
            stats,
            coarsened: false,
        }
    }
}
