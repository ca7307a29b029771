//! Deterministic area-weighted surface sampling (Monte Carlo, as in Metro and MeshLab's
//! Hausdorff filter), plus the mesh's own vertices.
//!
//! Cignoni, Rocchini, Scopigno, "Metro: measuring error on simplified surfaces", Computer
//! Graphics Forum 17(2), 1998: sample one surface, measure each sample's distance to the other.

use curvlod_mesh::Mesh;
use glam::DVec3;

use crate::MetricsOptions;

/// What a [`Sample`] is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SampleKind {
    /// One of the mesh's vertices.
    Vertex,
    /// A point spread evenly along an edge.
    Edge,
    /// A random area-weighted point inside a triangle.
    Face,
}

/// A point on a mesh's surface, with where it lies: a triangle and barycentric coordinates
/// (`point = b0·a + b1·b + b2·c` over the triangle's corners), so that per-vertex values can be
/// interpolated at it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// The point, in model space.
    pub point: DVec3,
    /// The index of the triangle it lies on (for a vertex or an edge, one of those there).
    pub triangle: u32,
    /// Barycentric coordinates in that triangle (non-negative, summing to 1).
    pub barycentric: [f64; 3],
    /// What kind of sample it is.
    pub kind: SampleKind,
}

/// SplitMix64 (Steele, Lea, Flood, "Fast splittable pseudorandom number generators", OOPSLA
/// 2014): one 64-bit state, passes BigCrush, and is all a fixed-seed sampler needs. Kept here
/// rather than pulling a `rand` stack so that the sample sequence can never change under us
/// with a dependency upgrade.
#[derive(Clone, Debug)]
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1): the top 53 bits fill an f64 mantissa exactly.
    fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// Samples `mesh` as `options` say, in this order: every vertex that a triangle references
/// (by index, when `include_vertices`); `edge_samples` points spread over the edges by length,
/// each edge getting its share evenly spaced (no randomness); then `samples` random points, each
/// on a triangle chosen with probability proportional to its area and uniform inside it. The
/// same mesh and options give the same samples on every machine. A mesh without area gets no
/// random points.
pub fn sample_surface(mesh: &Mesh, options: &MetricsOptions) -> Vec<Sample> {
    let mut samples =
        Vec::with_capacity(options.samples + options.edge_samples + mesh.vertex_count());
    if options.include_vertices {
        let mut first = vec![None; mesh.vertex_count()];
        for (t, tri) in mesh.triangles().iter().enumerate() {
            for (corner, &v) in tri.iter().enumerate() {
                first[v as usize].get_or_insert((t as u32, corner));
            }
        }
        for (v, at) in first.into_iter().enumerate() {
            if let Some((triangle, corner)) = at {
                let mut barycentric = [0.0; 3];
                barycentric[corner] = 1.0;
                samples.push(Sample {
                    point: mesh.positions()[v].as_dvec3(),
                    triangle,
                    barycentric,
                    kind: SampleKind::Vertex,
                });
            }
        }
    }
    if options.edge_samples > 0 {
        sample_edges(mesh, options.edge_samples, &mut samples);
    }
    sample_faces(mesh, options.samples, options.seed, &mut samples);
    samples
}

fn sample_edges(mesh: &Mesh, count: usize, samples: &mut Vec<Sample>) {
    let edges = mesh.topology().edges;
    let length = |v: [u32; 2]| {
        (mesh.positions()[v[0] as usize] - mesh.positions()[v[1] as usize]).length() as f64
    };
    let total: f64 = edges.iter().map(|e| length(e.v)).sum();
    if total <= 0.0 || !total.is_finite() {
        return;
    }
    for edge in &edges {
        let n = (length(edge.v) / total * count as f64).round() as usize;
        let t = edge.faces[0];
        let tri = mesh.triangles()[t as usize];
        let corner = |v: u32| {
            tri.iter()
                .position(|&c| c == v)
                .expect("an edge's face holds its ends")
        };
        let (i, j) = (corner(edge.v[0]), corner(edge.v[1]));
        let (a, b) = (
            mesh.positions()[edge.v[0] as usize].as_dvec3(),
            mesh.positions()[edge.v[1] as usize].as_dvec3(),
        );
        for k in 0..n {
            // Midpoints of n equal parts: evenly spaced, and never a vertex (those come first).
            let s = (k as f64 + 0.5) / n as f64;
            let mut barycentric = [0.0; 3];
            barycentric[i] = 1.0 - s;
            barycentric[j] = s;
            samples.push(Sample {
                point: a.lerp(b, s),
                triangle: t,
                barycentric,
                kind: SampleKind::Edge,
            });
        }
    }
}

fn sample_faces(mesh: &Mesh, count: usize, seed: u64, samples: &mut Vec<Sample>) {
    let mut cumulative = Vec::with_capacity(mesh.triangle_count());
    let mut total = 0.0;
    for t in 0..mesh.triangle_count() {
        total += mesh.face_area(t);
        cumulative.push(total);
    }
    if total <= 0.0 || !total.is_finite() {
        return;
    }
    let mut rng = SplitMix64(seed);
    for _ in 0..count {
        let r = rng.next_f64() * total;
        // The first triangle whose cumulative area exceeds r; zero-area triangles never are.
        let t = cumulative
            .partition_point(|&c| c <= r)
            .min(cumulative.len() - 1);
        // Uniform in a triangle: with s = √u1, (1 − s, s(1 − u2), s·u2) (Osada et al., "Shape
        // distributions", ACM TOG 21(4), 2002, eq. 1).
        let s = rng.next_f64().sqrt();
        let u2 = rng.next_f64();
        let barycentric = [1.0 - s, s * (1.0 - u2), s * u2];
        let [a, b, c] = mesh.triangle_positions(t).map(|p| p.as_dvec3());
        samples.push(Sample {
            point: a * barycentric[0] + b * barycentric[1] + c * barycentric[2],
            triangle: t as u32,
            barycentric,
            kind: SampleKind::Face,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use curvlod_mesh::shapes;

    fn faces_only(samples: usize, seed: u64) -> MetricsOptions {
        MetricsOptions {
            samples,
            edge_samples: 0,
            include_vertices: false,
            seed,
            ..MetricsOptions::default()
        }
    }

    #[test]
    fn the_same_seed_gives_the_same_samples_and_another_seed_others() {
        let m = shapes::icosphere(1.0, 2);
        let a = sample_surface(&m, &faces_only(500, 7));
        assert_eq!(a, sample_surface(&m, &faces_only(500, 7)));
        assert_ne!(a, sample_surface(&m, &faces_only(500, 8)));
    }

    #[test]
    fn vertices_come_first_and_only_referenced_ones() {
        let m = Mesh::from_triangles(
            vec![
                DVec3::ZERO.as_vec3(),
                glam::Vec3::X,
                glam::Vec3::Y,
                glam::Vec3::Z,
            ],
            vec![[0, 1, 2]],
        )
        .unwrap();
        let options = MetricsOptions {
            include_vertices: true,
            ..faces_only(3, 1)
        };
        let s = sample_surface(&m, &options);
        assert_eq!(s.len(), 6);
        assert!(
            s[..3].iter().all(|s| s.kind == SampleKind::Vertex) && s[3].kind == SampleKind::Face
        );
        assert_eq!(s[1].point, DVec3::X);
        assert_eq!(s[1].barycentric, [0.0, 1.0, 0.0]);
    }

    #[test]
    fn edge_samples_spread_evenly_by_length() {
        // A right triangle with legs 3 and 4: edges of 3, 4 and 5 get 3, 4 and 5 of 12 points.
        let m = Mesh::from_triangles(
            vec![glam::Vec3::ZERO, glam::Vec3::X * 3.0, glam::Vec3::Y * 4.0],
            vec![[0, 1, 2]],
        )
        .unwrap();
        let options = MetricsOptions {
            edge_samples: 12,
            ..faces_only(0, 1)
        };
        let s = sample_surface(&m, &options);
        let along_x: Vec<f64> = s
            .iter()
            .filter(|s| s.point.y == 0.0)
            .map(|s| s.point.x)
            .collect();
        assert_eq!(along_x.len(), 3);
        for (x, expected) in along_x.iter().zip([0.5, 1.5, 2.5]) {
            assert!((x - expected).abs() < 1e-12, "{along_x:?}");
        }
        assert_eq!(s.len(), 12);
        assert!(s.iter().all(|s| s.kind == SampleKind::Edge));
        let [a, b, c] = m.triangle_positions(0).map(|p| p.as_dvec3());
        for x in &s {
            let rebuilt = a * x.barycentric[0] + b * x.barycentric[1] + c * x.barycentric[2];
            assert!((rebuilt - x.point).length() < 1e-12);
        }
    }

    #[test]
    fn samples_spread_by_area() {
        // Two triangles of areas 0.5 and 3.
        let m = Mesh::from_triangles(
            vec![
                glam::Vec3::ZERO,
                glam::Vec3::X,
                glam::Vec3::Y,
                glam::Vec3::new(2.0, 0.0, 0.0),
                glam::Vec3::new(5.0, 0.0, 0.0),
                glam::Vec3::new(2.0, 2.0, 0.0),
            ],
            vec![[0, 1, 2], [3, 4, 5]],
        )
        .unwrap();
        let s = sample_surface(&m, &faces_only(40_000, 3));
        let on_second = s.iter().filter(|s| s.triangle == 1).count() as f64 / s.len() as f64;
        // Area share 3 / 3.5 ≈ 0.857; the binomial standard deviation is ≈ 0.0017.
        assert!((on_second - 3.0 / 3.5).abs() < 0.006, "{on_second}");
        assert!(s.iter().all(|s| s.barycentric.iter().all(|&b| b >= 0.0)
            && (s.barycentric.iter().sum::<f64>() - 1.0).abs() < 1e-12));
    }
}
