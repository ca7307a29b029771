//! Fidelity metrics for curvlod: how far a simplified mesh strays from its original.
//!
//! Both surfaces are sampled (every vertex, points spread evenly along the edges, and
//! area-weighted random points from a fixed seed, as in Metro and MeshLab's Hausdorff filter:
//! Cignoni, Rocchini, Scopigno, "Metro: measuring error on simplified surfaces", CGF 17(2),
//! 1998), and each sample is projected onto the other surface through a bounding-volume
//! hierarchy ([`SurfaceIndex`]). Means and RMS are over the vertex and face samples, as
//! MeshLab computes them; the edge samples only sharpen the max. From those projections:
//!
//! * [`Distances`]: one-sided max (Hausdorff), mean and RMS distance both ways, and the
//!   symmetric values, relative to the original's bounding-box diagonal on request;
//! * [`NormalDeviation`]: the angle between the original's face normal at a sample and the
//!   simplified mesh's at its nearest point (area-weighted mean, a percentile, the max);
//! * [`CurvaturePreservation`]: two per-vertex fields (a curvature or any scalar) compared at
//!   matching points, each interpolated in its own mesh;
//! * [`TriangleQuality`]: smallest angles and the share of slivers (no second mesh needed);
//! * [`screen`]: image-space fidelity, original and level rendered from 14 fixed views and
//!   compared by silhouette, depth and FLIP.
//!
//! Start with [`Comparison::new`], or [`compare`] for everything at once.
//!
//! Results are deterministic: the same meshes and [`MetricsOptions`] give the same numbers, bit
//! for bit, at any thread count (queries run in parallel with rayon, sums run in order).
//!
//! What this crate is not for: computing curvature (the fields come in as plain numbers, so
//! this crate does not depend on `curvlod-curvature`), or reading meshes from files.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod curvature;
mod distance;
mod nearest;
mod normals;
mod quality;
mod sampling;
pub mod screen;
mod texture;

use curvlod_mesh::Mesh;
use serde::Serialize;

pub use curvature::CurvaturePreservation;
pub use distance::{DistanceStats, Distances};
pub use nearest::{Nearest, SurfaceIndex};
pub use normals::NormalDeviation;
pub use quality::{min_angle_degrees, triangle_quality, TriangleQuality, SLIVER_DEGREES};
pub use sampling::{sample_surface, Sample, SampleKind};
pub use texture::{texture_deviation, TextureDeviation};

/// What can go wrong when measuring.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MetricsError {
    /// A mesh has no triangle with area, so it has no surface to sample or to project onto.
    #[error("{mesh} has no triangle with area")]
    NoSurface {
        /// Which mesh: "the original", "the simplified mesh" or "the indexed mesh".
        mesh: &'static str,
    },
    /// A per-vertex field does not have one value per vertex.
    #[error("{field} has {len} values for {expected} vertices")]
    FieldLength {
        /// Which field: "the original's field" or "the simplified mesh's field".
        field: &'static str,
        /// How many values it has.
        len: usize,
        /// How many vertices the mesh has.
        expected: usize,
    },
    /// An image-space view size outside 1..=8192 pixels.
    #[error("view resolution {0} is outside 1..=8192 pixels")]
    BadResolution(u32),
    /// FLIP's pixels per degree is not a positive finite number.
    #[error("pixels per degree must be positive and finite, got {0}")]
    BadPixelsPerDegree(f32),
}

/// How to sample and summarize.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[non_exhaustive]
pub struct MetricsOptions {
    /// Area-weighted random samples per surface, on top of the vertices. Default 100 000:
    /// enough that mean and RMS vary by well under 1 % between seeds on a scanned model, while
    /// both directions on a 70k-triangle mesh take about a second on one core.
    pub samples: usize,
    /// Points spread evenly along the edges (this many in all, shared by length), for the max
    /// only: they do not enter means, RMS or normal deviation, which stay area-weighted.
    /// Default 100 000. The distance between a decimated surface and its original peaks along
    /// the decimated mesh's creases, and a line of points finds that peak where random face
    /// points miss it: on the bunny at ratio 0.1, 100 000 face samples alone come 3 to 14 %
    /// under the max that edge samples find (Metro samples edges for the same reason).
    pub edge_samples: usize,
    /// Whether every vertex that a triangle references is a sample too. Default `true`: a
    /// decimated mesh's largest errors sit at vertices, which random points almost never hit
    /// (Metro and MeshLab sample vertices for the same reason).
    pub include_vertices: bool,
    /// The seed of the random samples. Default [`MetricsOptions::DEFAULT_SEED`].
    pub seed: u64,
    /// The percentile of the normal deviation to report, 0 to 100. Default 95: the max alone is
    /// one worst sample, often a single flipped sliver.
    pub normal_percentile: f64,
}

impl MetricsOptions {
    /// This value with [`MetricsOptions::samples`] set to `samples`.
    pub fn with_samples(mut self, samples: usize) -> Self {
        self.samples = samples;
        self
    }

    /// This value with [`MetricsOptions::edge_samples`] set to `edge_samples`.
    pub fn with_edge_samples(mut self, edge_samples: usize) -> Self {
        self.edge_samples = edge_samples;
        self
    }

    /// This value with [`MetricsOptions::include_vertices`] set to `include_vertices`.
    pub fn with_include_vertices(mut self, include_vertices: bool) -> Self {
        self.include_vertices = include_vertices;
        self
    }

    /// This value with [`MetricsOptions::seed`] set to `seed`.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// This value with [`MetricsOptions::normal_percentile`] set to `normal_percentile`.
    pub fn with_normal_percentile(mut self, normal_percentile: f64) -> Self {
        self.normal_percentile = normal_percentile;
        self
    }
}

impl MetricsOptions {
    /// The default seed. Any fixed number would do; this one spells "curvlod" loosely.
    pub const DEFAULT_SEED: u64 = 0xC0B7_10D0;
}

impl Default for MetricsOptions {
    fn default() -> MetricsOptions {
        MetricsOptions {
            samples: 100_000,
            edge_samples: 100_000,
            include_vertices: true,
            seed: MetricsOptions::DEFAULT_SEED,
            normal_percentile: 95.0,
        }
    }
}

/// Everything measured between an original and a simplified mesh.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Fidelity {
    /// Distances, in model units (see [`Distances::symmetric_relative`]).
    pub distances: Distances,
    /// The normal deviation from the original to the simplified mesh.
    pub normal_deviation: NormalDeviation,
    /// The simplified mesh's triangle quality.
    pub quality: TriangleQuality,
}

/// What [`Reference::project`] returns.
type Projections = (Vec<Nearest>, Vec<(SampleKind, f64)>);

/// An original mesh sampled and indexed once, to compare several simplified meshes against
/// (the levels of a chain): [`Comparison::against`] then samples and indexes only the
/// simplified side.
pub struct Reference<'a> {
    mesh: &'a Mesh,
    options: MetricsOptions,
    index: SurfaceIndex,
    samples: Vec<Sample>,
    /// Made on the first [`Comparison::within`], shared by the rest.
    layout: std::sync::OnceLock<sampling::Layout>,
}

impl<'a> Reference<'a> {
    /// Samples and indexes `original`. Fails when it has no triangle with area.
    pub fn new(
        original: &'a Mesh,
        options: &MetricsOptions,
    ) -> Result<Reference<'a>, MetricsError> {
        if original.area() <= 0.0 {
            return Err(MetricsError::NoSurface {
                mesh: "the original",
            });
        }
        let (index, samples) = rayon::join(
            || SurfaceIndex::new(original),
            || sample_surface(original, options),
        );
        Ok(Reference {
            mesh: original,
            options: *options,
            index: index?,
            samples,
            layout: std::sync::OnceLock::new(),
        })
    }

    fn diagonal(&self) -> f64 {
        self.mesh
            .bounding_box()
            .map_or(0.0, |b| b.diagonal() as f64)
    }

    /// Samples and indexes `simplified`, then projects each side's samples onto the other:
    /// the nearest point on `simplified` of each of the reference's samples, and the kind
    /// and distance to the reference of each of `simplified`'s, each side's samples thinned
    /// to `budget` of each kind by [`sampling::adaptive`] (all of them for `usize::MAX`).
    /// Returns the reference's samples queried too.
    fn project(
        &self,
        simplified: &Mesh,
        budget: usize,
        seeds: &[u32],
    ) -> Result<(Vec<Sample>, Projections), MetricsError> {
        if simplified.area() <= 0.0 {
            return Err(MetricsError::NoSurface {
                mesh: "the simplified mesh",
            });
        }
        // Only the face points `sampling::adaptive` keeps are drawn: the prefix of the seeded
        // sequence, at the share of the full count that it keeps of the vertices too. Edge
        // points are drawn up to four times the budget: the thinned ones are queried, and the
        // others are there for the refinement near the max (more would be sampled and sorted
        // for nothing: the refinement queries at most the budget of them).
        let vertices = simplified.vertex_count();
        let factor = budget as f64 / vertices.max(self.options.samples).max(1) as f64;
        let options = self
            .options
            .with_samples(if factor >= 1.0 {
                self.options.samples
            } else {
                (self.options.samples as f64 * factor).ceil() as usize
            })
            .with_edge_samples(self.options.edge_samples.min(budget.saturating_mul(4)));
        let (index, samples) = rayon::join(
            || SurfaceIndex::new(simplified),
            || sample_surface(simplified, &options),
        );
        let index = index?;
        let layout = (budget != usize::MAX).then(|| {
            self.layout
                .get_or_init(|| sampling::Layout::new(self.mesh, &self.samples))
        });
        let (forward, on_simplified) = sampling::adaptive(
            self.mesh,
            layout,
            seeds,
            &self.samples,
            self.options.samples,
            budget,
            &|p| index.nearest(p),
            |n| n.distance,
        );
        let (backward, to_original) = sampling::adaptive(
            simplified,
            None,
            &[],
            &samples,
            self.options.samples,
            budget,
            &|p| self.index.nearest(p).distance,
            |&d| d,
        );
        let to_original = backward
            .iter()
            .zip(to_original)
            .map(|(s, d)| (s.kind, d))
            .collect();
        Ok((forward, (on_simplified, to_original)))
    }
}

/// An original and a simplified mesh, sampled and projected onto each other once, so that
/// every metric reuses the same queries.
pub struct Comparison<'a> {
    original: &'a Mesh,
    simplified: &'a Mesh,
    options: MetricsOptions,
    diagonal: f64,
    /// The original's samples.
    original_samples: std::borrow::Cow<'a, [Sample]>,
    /// For each of the original's samples, the nearest point on the simplified mesh.
    on_simplified: Vec<Nearest>,
    /// For each of the simplified mesh's samples, its kind and distance to the original.
    to_original: Vec<(SampleKind, f64)>,
}

impl<'a> Comparison<'a> {
    /// Samples both meshes and projects each one's samples onto the other. Fails when either
    /// mesh has no triangle with area.
    pub fn new(
        original: &'a Mesh,
        simplified: &'a Mesh,
        options: &MetricsOptions,
    ) -> Result<Comparison<'a>, MetricsError> {
        let reference = Reference::new(original, options)?;
        let (_, (on_simplified, to_original)) = reference.project(simplified, usize::MAX, &[])?;
        Ok(Comparison {
            original,
            simplified,
            options: *options,
            diagonal: reference.diagonal(),
            original_samples: std::borrow::Cow::Owned(reference.samples),
            on_simplified,
            to_original,
        })
    }

    /// [`Comparison::new`] against an original prepared once with [`Reference::new`], with the
    /// reference's options. The numbers are the same, bit for bit.
    pub fn against(
        reference: &'a Reference<'a>,
        simplified: &'a Mesh,
    ) -> Result<Comparison<'a>, MetricsError> {
        let (_, (on_simplified, to_original)) = reference.project(simplified, usize::MAX, &[])?;
        Ok(Comparison {
            original: reference.mesh,
            simplified,
            options: reference.options,
            diagonal: reference.diagonal(),
            original_samples: std::borrow::Cow::Borrowed(&reference.samples),
            on_simplified,
            to_original,
        })
    }

    /// [`Comparison::against`] with about `budget` samples of each kind (vertices, edge
    /// points, face points) on each side, thinned and refined as `sampling::adaptive` says: a
    /// cheaper estimate of the same quantities. The max is searched for where the thinned
    /// samples find it high; mean and RMS stay unbiased estimates of the full ones. With every
    /// kind at most `budget` on both sides, the numbers are those of
    /// [`Comparison::against`], bit for bit.
    ///
    /// `seeds` are vertices of the original to search from too (their regions of high
    /// distance are searched whole): where the decimator removed vertices at its costliest
    /// collapses, say. None are needed; good ones find sharp peaks that thinned samples miss.
    pub fn within(
        reference: &'a Reference<'a>,
        simplified: &'a Mesh,
        budget: usize,
        seeds: &[u32],
    ) -> Result<Comparison<'a>, MetricsError> {
        let (forward, (on_simplified, to_original)) =
            reference.project(simplified, budget, seeds)?;
        Ok(Comparison {
            original: reference.mesh,
            simplified,
            options: reference.options,
            diagonal: reference.diagonal(),
            original_samples: std::borrow::Cow::Owned(forward),
            on_simplified,
            to_original,
        })
    }

    /// The original's samples, in order.
    pub fn original_samples(&self) -> &[Sample] {
        &self.original_samples
    }

    /// For each of the original's samples, its nearest point on the simplified mesh.
    pub fn nearest_on_simplified(&self) -> &[Nearest] {
        &self.on_simplified
    }

    /// The distances both ways.
    pub fn distances(&self) -> Distances {
        let forward: Vec<(SampleKind, f64)> = self
            .original_samples
            .iter()
            .zip(&self.on_simplified)
            .map(|(s, n)| (s.kind, n.distance))
            .collect();
        Distances {
            diagonal: self.diagonal,
            original_to_simplified: DistanceStats::from_samples(&forward),
            simplified_to_original: DistanceStats::from_samples(&self.to_original),
        }
    }

    /// The normal deviation over the original's face samples.
    pub fn normal_deviation(&self) -> NormalDeviation {
        let normal = |mesh: &Mesh, t: u32| mesh.face_cross(t as usize).normalize_or_zero();
        let angles = self
            .original_samples
            .iter()
            .zip(&self.on_simplified)
            .filter(|(s, _)| s.kind == SampleKind::Face)
            .map(|(s, n)| {
                normals::angle_degrees(
                    normal(self.original, s.triangle),
                    normal(self.simplified, n.triangle),
                )
            })
            .collect();
        NormalDeviation::from_angles(angles, self.options.normal_percentile)
    }

    /// Compares per-vertex fields of the two meshes (`original_values` has one value per
    /// original vertex, `simplified_values` one per simplified vertex) at the original's
    /// vertex and face samples, each interpolated barycentrically in its own mesh.
    pub fn curvature_preservation(
        &self,
        original_values: &[f32],
        simplified_values: &[f32],
    ) -> Result<CurvaturePreservation, MetricsError> {
        for (field, values, mesh) in [
            ("the original's field", original_values, self.original),
            (
                "the simplified mesh's field",
                simplified_values,
                self.simplified,
            ),
        ] {
            if values.len() != mesh.vertex_count() {
                return Err(MetricsError::FieldLength {
                    field,
                    len: values.len(),
                    expected: mesh.vertex_count(),
                });
            }
        }
        let pairs: Vec<(f64, f64)> = self
            .original_samples
            .iter()
            .zip(&self.on_simplified)
            .filter(|(s, _)| s.kind != SampleKind::Edge)
            .map(|(s, n)| {
                (
                    curvature::interpolate(
                        original_values,
                        self.original.triangles()[s.triangle as usize],
                        s.barycentric,
                    ),
                    curvature::interpolate(
                        simplified_values,
                        self.simplified.triangles()[n.triangle as usize],
                        n.barycentric,
                    ),
                )
            })
            .collect();
        Ok(CurvaturePreservation::from_pairs(&pairs))
    }

    /// Distances, normal deviation and the simplified mesh's triangle quality.
    pub fn fidelity(&self) -> Fidelity {
        Fidelity {
            distances: self.distances(),
            normal_deviation: self.normal_deviation(),
            quality: triangle_quality(self.simplified),
        }
    }
}

/// Measures `simplified` against `original`: [`Comparison::new`] then [`Comparison::fidelity`].
pub fn compare(
    original: &Mesh,
    simplified: &Mesh,
    options: &MetricsOptions,
) -> Result<Fidelity, MetricsError> {
    Ok(Comparison::new(original, simplified, options)?.fidelity())
}

/// Compares two per-vertex fields at matching points: [`Comparison::new`] then
/// [`Comparison::curvature_preservation`].
pub fn curvature_preservation(
    original: &Mesh,
    original_values: &[f32],
    simplified: &Mesh,
    simplified_values: &[f32],
    options: &MetricsOptions,
) -> Result<CurvaturePreservation, MetricsError> {
    Comparison::new(original, simplified, options)?
        .curvature_preservation(original_values, simplified_values)
}

#[cfg(test)]
mod tests {
    use super::*;
    use curvlod_mesh::shapes;
    use glam::{Quat, Vec3};

    fn options(samples: usize) -> MetricsOptions {
        MetricsOptions::default()
            .with_samples(samples)
            .with_edge_samples(samples)
    }

    fn moved(mesh: &Mesh, f: impl Fn(Vec3) -> Vec3) -> Mesh {
        Mesh::from_triangles(
            mesh.positions().iter().map(|&p| f(p)).collect(),
            mesh.triangles().to_vec(),
        )
        .unwrap()
    }

    #[test]
    fn a_unit_square_shifted_by_d_is_d_over_the_diagonal_away_both_ways() {
        let square = shapes::grid(4, 4);
        let shifted = moved(&square, |p| p + Vec3::Z * 0.1);
        let d = Comparison::new(&square, &shifted, &options(2_000))
            .unwrap()
            .distances();
        for side in [d.original_to_simplified, d.simplified_to_original] {
            for value in [side.max, side.mean, side.rms] {
                assert!((value - 0.1).abs() < 1e-6, "{d:?}");
            }
        }
        assert!((d.diagonal - 2f64.sqrt()).abs() < 1e-6);
        assert!((d.symmetric_relative().max - 0.1 / 2f64.sqrt()).abs() < 1e-6);
    }

    #[test]
    fn a_sphere_and_its_inscribed_icosahedron_are_one_minus_the_inradius_apart() {
        // The icosahedron's inradius over its circumradius is √((5 + 2√5) / 15); the farthest
        // points are the face centres and the sphere points right above them.
        let expected = 1.0 - ((5.0 + 2.0 * 5f64.sqrt()) / 15.0).sqrt();
        let sphere = shapes::icosphere(1.0, 5);
        let icosahedron = shapes::icosphere(1.0, 0);
        let d = Comparison::new(&sphere, &icosahedron, &options(50_000))
            .unwrap()
            .distances();
        // The fine icosphere's own faces sit up to ~2e-4 inside the true sphere, and the samples
        // come within a few 1e-4 of the exact face centres.
        for max in [d.original_to_simplified.max, d.simplified_to_original.max] {
            assert!((max - expected).abs() < 1e-3, "{max} vs {expected}");
        }
        assert!(
            d.original_to_simplified.mean < expected
                && d.original_to_simplified.mean > 0.3 * expected
        );
    }

    #[test]
    fn identical_meshes_are_zero_apart() {
        let blob = shapes::bumpy_blob(3);
        let c = Comparison::new(&blob, &blob, &options(5_000)).unwrap();
        let f = c.fidelity();
        assert!(f.distances.symmetric_relative().max < 1e-6, "{f:?}");
        assert!(f.normal_deviation.max_degrees < 0.1, "{f:?}");
        let field: Vec<f32> = blob.positions().iter().map(|p| p.x * p.y).collect();
        let k = c.curvature_preservation(&field, &field).unwrap();
        assert!(
            k.rms_difference < 1e-6 && k.correlation.unwrap() > 0.999_999,
            "{k:?}"
        );
    }

    #[test]
    fn the_normal_deviation_of_a_rotated_plane_is_the_rotation_angle() {
        let square = shapes::grid(3, 3);
        let centre = Vec3::new(0.5, 0.5, 0.0);
        let turn = Quat::from_rotation_x(10f32.to_radians());
        let rotated = moved(&square, |p| centre + turn * (p - centre));
        let n = Comparison::new(&square, &rotated, &options(2_000))
            .unwrap()
            .normal_deviation();
        assert_eq!(n.samples, 2_000);
        for angle in [n.mean_degrees, n.percentile_degrees, n.max_degrees] {
            assert!((angle - 10.0).abs() < 1e-4, "{n:?}");
        }
    }

    #[test]
    fn a_linear_field_is_preserved_exactly_by_a_coarser_grid_and_an_offset_is_measured() {
        let (fine, coarse) = (shapes::grid(8, 8), shapes::grid(2, 2));
        let field = |m: &Mesh, offset: f32| {
            m.positions()
                .iter()
                .map(|p| p.x + 2.0 * p.y + offset)
                .collect::<Vec<f32>>()
        };
        let c = Comparison::new(&fine, &coarse, &options(3_000)).unwrap();
        let same = c
            .curvature_preservation(&field(&fine, 0.0), &field(&coarse, 0.0))
            .unwrap();
        assert!(same.mean_abs_difference < 1e-6, "{same:?}");
        let offset = c
            .curvature_preservation(&field(&fine, 0.0), &field(&coarse, 1.0))
            .unwrap();
        assert!(
            (offset.mean_abs_difference - 1.0).abs() < 1e-6
                && (offset.correlation.unwrap() - 1.0).abs() < 1e-9
        );
        assert_eq!(
            c.curvature_preservation(&field(&coarse, 0.0), &field(&coarse, 0.0)),
            Err(MetricsError::FieldLength {
                field: "the original's field",
                len: coarse.vertex_count(),
                expected: fine.vertex_count()
            })
        );
    }

    #[test]
    fn results_are_the_same_at_any_thread_count() {
        let (blob, coarse) = (shapes::bumpy_blob(3), shapes::bumpy_blob(2));
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| compare(&blob, &coarse, &options(20_000)).unwrap())
        };
        assert_eq!(run(1), run(3));
    }

    #[test]
    fn within_an_ample_budget_is_against_and_a_small_one_stays_close() {
        let (blob, coarse) = (shapes::bumpy_blob(4), shapes::bumpy_blob(2));
        let reference = Reference::new(&blob, &options(20_000)).unwrap();
        let full = Comparison::against(&reference, &coarse)
            .unwrap()
            .distances();
        let same = Comparison::within(&reference, &coarse, usize::MAX, &[])
            .unwrap()
            .distances();
        assert_eq!(full, same);
        let cheap = Comparison::within(&reference, &coarse, 2_000, &[])
            .unwrap()
            .distances();
        assert!(cheap.symmetric().samples < full.symmetric().samples / 4);
        let (a, b) = (full.symmetric(), cheap.symmetric());
        // Sample noise only: the refinement finds the max's region, the mean stays unbiased.
        assert!(b.max <= a.max && b.max > 0.9 * a.max, "{a:?} {b:?}");
        assert!((b.rms / a.rms - 1.0).abs() < 0.1, "{a:?} {b:?}");
    }

    #[test]
    fn a_seed_finds_a_spike_that_thinned_samples_miss() {
        // One vertex of a fine sphere pulled out; the coarse sphere does not follow it.
        let sphere = shapes::icosphere(1.0, 5);
        let spike = sphere.positions().iter().position(|p| p.z > 0.999).unwrap();
        let pulled = Mesh::from_triangles(
            sphere
                .positions()
                .iter()
                .enumerate()
                .map(|(i, &p)| if i == spike { p * 1.3 } else { p })
                .collect(),
            sphere.triangles().to_vec(),
        )
        .unwrap();
        let coarse = shapes::icosphere(1.0, 2);
        let reference = Reference::new(&pulled, &options(20_000)).unwrap();
        let full = Comparison::against(&reference, &coarse)
            .unwrap()
            .distances()
            .original_to_simplified
            .max;
        let seeded = Comparison::within(&reference, &coarse, 500, &[spike as u32])
            .unwrap()
            .distances()
            .original_to_simplified
            .max;
        assert_eq!(seeded, full);
        assert!(full > 0.29, "{full}");
    }

    #[test]
    fn a_mesh_without_area_is_refused_by_name() {
        let flat = Mesh::from_triangles(vec![Vec3::ZERO, Vec3::X, Vec3::X * 2.0], vec![[0, 1, 2]])
            .unwrap();
        let square = shapes::grid(1, 1);
        let err = compare(&square, &flat, &MetricsOptions::default()).unwrap_err();
        assert_eq!(
            err.to_string(),
            "the simplified mesh has no triangle with area"
        );
    }
}
