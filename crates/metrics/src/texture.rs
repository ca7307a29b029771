//! Texture deviation: how far the texture slid over the surface.
//!
//! After Cohen, Olano and Manocha ("Appearance-preserving simplification", SIGGRAPH 1998): a
//! texel lands, on the level, at the point whose interpolated texture coordinates are its
//! coordinates; on the original, at the original's point with those coordinates. The texture
//! deviation of a level is the 3D distance between the two, over points of the level. It is
//! zero when the level shows every texel where the original did (a level can be far from the
//! original's surface and still be zero here only if the surface moved with its texture, which
//! the geometric distances catch), and it grows when collapses across seams or inside a chart
//! drag the texture along the surface, which geometric distances cannot see.
//!
//! Each sample of the level (vertices, edge points, face points, as [`sample_surface`] makes
//! them) has the UV its triangle interpolates there (the first UV set). The original's
//! triangles are binned by their UV boxes on a grid; the original's points with that UV are
//! found in the bins, and the nearest of them in 3D counts (a UV atlas may map one texel to
//! several places: mirrored or overlapping charts). A sample whose UV no triangle of the
//! original covers (it fell between charts) has no such point: it is counted as off the atlas
//! and left out of the distances.

use curvlod_mesh::Mesh;
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use serde::Serialize;

use crate::sampling::sample_surface;
use crate::{DistanceStats, MetricsOptions};

/// The texture deviation of a level (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TextureDeviation {
    /// Over the level's samples that land on the original's atlas: the distance to the
    /// original's point with the same UV, relative to the original's bounding-box diagonal.
    pub distances: DistanceStats,
    /// Samples of the level.
    pub samples: usize,
    /// Of those, the ones whose UV no triangle of the original covers.
    pub off_atlas: usize,
}

/// Bins of the original's triangles by UV.
struct UvGrid {
    origin: DVec2,
    cell: DVec2,
    side: usize,
    /// For each cell (row-major), a range into `entries`.
    starts: Vec<u32>,
    entries: Vec<u32>,
}

/// The UV of `mesh`'s triangle `t` at barycentric `b`.
fn uv_at(mesh: &Mesh, uvs: &[glam::Vec2], t: u32, b: [f64; 3]) -> DVec2 {
    let c = mesh.corners()[t as usize];
    c.iter()
        .zip(b)
        .map(|(&w, bk)| uvs[w as usize].as_dvec2() * bk)
        .sum()
}

impl UvGrid {
    fn new(corners: &[[DVec2; 3]]) -> UvGrid {
        let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        for t in corners {
            for p in t {
                lo = lo.min(*p);
                hi = hi.max(*p);
            }
        }
        let side = ((corners.len() as f64).sqrt().ceil() as usize).clamp(1, 2048);
        let extent = (hi - lo).max(DVec2::splat(1e-12));
        let cell = extent / side as f64;
        let cell_of = |p: DVec2| -> (usize, usize) {
            let q = ((p - lo) / cell).floor();
            (
                (q.x.max(0.0) as usize).min(side - 1),
                (q.y.max(0.0) as usize).min(side - 1),
            )
        };
        // Two passes: count per cell, then fill (a CSR layout).
        let mut counts = vec![0u32; side * side + 1];
        let boxes: Vec<((usize, usize), (usize, usize))> = corners
            .iter()
            .map(|t| {
                let (a, b) = (t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2]));
                (cell_of(a), cell_of(b))
            })
            .collect();
        for &((x0, y0), (x1, y1)) in &boxes {
            for y in y0..=y1 {
                for x in x0..=x1 {
                    counts[y * side + x + 1] += 1;
                }
            }
        }
        for i in 1..counts.len() {
            counts[i] += counts[i - 1];
        }
        let mut fill = counts.clone();
        let mut entries = vec![0u32; counts[side * side] as usize];
        for (t, &((x0, y0), (x1, y1))) in boxes.iter().enumerate() {
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let slot = &mut fill[y * side + x];
                    entries[*slot as usize] = t as u32;
                    *slot += 1;
                }
            }
        }
        UvGrid {
            origin: lo,
            cell,
            side,
            starts: counts,
            entries,
        }
    }

    /// The triangles whose UV boxes hold the cell of `p` (none outside the grid).
    fn candidates(&self, p: DVec2) -> &[u32] {
        let q = (p - self.origin) / self.cell;
        if !(q.x >= 0.0 && q.y >= 0.0) {
            return &[];
        }
        let (x, y) = (q.x as usize, q.y as usize);
        // The far edge of the atlas belongs to the last cell.
        let (x, y) = (
            if x == self.side { x - 1 } else { x },
            if y == self.side { y - 1 } else { y },
        );
        if x >= self.side || y >= self.side {
            return &[];
        }
        let i = y * self.side + x;
        &self.entries[self.starts[i] as usize..self.starts[i + 1] as usize]
    }
}

/// Barycentric coordinates of `p` in the 2D triangle `t`, when `p` is inside it (with a
/// tolerance of `1e-9` of the triangle's own coordinates) and the triangle has UV area.
fn inside(t: &[DVec2; 3], p: DVec2) -> Option<[f64; 3]> {
    let (e1, e2, d) = (t[1] - t[0], t[2] - t[0], p - t[0]);
    let det = e1.perp_dot(e2);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let b1 = d.perp_dot(e2) / det;
    let b2 = e1.perp_dot(d) / det;
    let b0 = 1.0 - b1 - b2;
    const TOL: f64 = -1e-9;
    (b0 >= TOL && b1 >= TOL && b2 >= TOL).then_some([b0, b1, b2])
}

/// The texture deviation of `level` from `original` (see the module doc), with `options`'
/// sample counts and seed for the level's samples; `None` when either has no texture
/// coordinates or the original has no surface.
pub fn texture_deviation(
    original: &Mesh,
    level: &Mesh,
    options: &MetricsOptions,
) -> Option<TextureDeviation> {
    let (uo, ul) = (
        original.attributes().uvs.first()?,
        level.attributes().uvs.first()?,
    );
    let diagonal = original.bounding_box()?.diagonal() as f64;
    if diagonal <= 0.0 {
        return None;
    }
    let corners: Vec<[DVec2; 3]> = original
        .corners()
        .iter()
        .map(|c| c.map(|w| uo[w as usize].as_dvec2()))
        .collect();
    let grid = UvGrid::new(&corners);
    let positions =
        |t: usize| -> [DVec3; 3] { original.triangle_positions(t).map(|p| p.as_dvec3()) };
    let samples = sample_surface(level, options);
    let found: Vec<Option<f64>> = samples
        .par_iter()
        .map(|s| {
            let uv = uv_at(level, ul, s.triangle, s.barycentric);
            grid.candidates(uv)
                .iter()
                .filter_map(|&t| {
                    let b = inside(&corners[t as usize], uv)?;
                    let p = positions(t as usize);
                    let q = p[0] * b[0] + p[1] * b[1] + p[2] * b[2];
                    Some((q - s.point).length())
                })
                .min_by(f64::total_cmp)
        })
        .collect();
    let distances: Vec<f64> = found.iter().flatten().map(|d| d / diagonal).collect();
    Some(TextureDeviation {
        distances: DistanceStats::from_distances(&distances),
        samples: samples.len(),
        off_atlas: found.iter().filter(|d| d.is_none()).count(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use curvlod_mesh::{shapes, Vec2};

    /// The unit grid in the xy plane with UV = (x, y), then `uv` applied to the UVs.
    fn textured_grid(uv: impl Fn(Vec2) -> Vec2) -> Mesh {
        let mut parts = shapes::grid(8, 8).into_parts();
        let uvs = parts
            .wedge_positions
            .iter()
            .map(|&p| {
                let q = parts.positions[p as usize];
                uv(Vec2::new(q.x, q.y))
            })
            .collect();
        parts.attributes.uvs = vec![uvs];
        Mesh::from_parts(parts).unwrap()
    }

    fn options() -> MetricsOptions {
        MetricsOptions::default()
            .with_samples(2000)
            .with_edge_samples(500)
    }

    #[test]
    fn a_level_that_keeps_its_texture_in_place_deviates_by_nothing() {
        let a = textured_grid(|uv| uv);
        let d = texture_deviation(&a, &a, &options()).unwrap();
        assert_eq!(d.off_atlas, 0);
        assert!(d.distances.max < 1e-12, "{d:?}");
    }

    #[test]
    fn a_texture_slid_by_a_tenth_deviates_by_a_tenth_of_the_side() {
        let a = textured_grid(|uv| uv);
        // The level's UVs are the original's shifted by 0.1 in u: the texel the original shows
        // at x shows at x - 0.1 on the level, 0.1 away (the level's points whose shifted UV
        // leaves the atlas are off it).
        let b = textured_grid(|uv| uv + Vec2::new(0.1, 0.0));
        let d = texture_deviation(&a, &b, &options()).unwrap();
        let side = a.bounding_box().unwrap().diagonal() as f64;
        let expected = 0.1 / side;
        assert!((d.distances.max - expected).abs() < 1e-6, "{d:?}");
        assert!((d.distances.mean - expected).abs() < 1e-6, "{d:?}");
        assert!(d.off_atlas > 0 && d.off_atlas < d.samples / 5, "{d:?}");
    }

    #[test]
    fn without_uvs_there_is_no_texture_deviation() {
        let plain = shapes::grid(4, 4);
        assert!(texture_deviation(&plain, &plain, &options()).is_none());
    }
}
