//! Nearest-point-on-mesh queries: a bounding-volume hierarchy over a mesh's triangles, built
//! once per mesh (the input of a chain is indexed once for every level), and an exact
//! point-to-triangle projection in f64.
//!
//! The tree is built top-down: each node's triangles are split at the median of their
//! centroids along the longest axis of the centroids' box, down to leaves of at most
//! [`LEAF`] triangles. That costs `O(n log n)` comparisons and no allocation per node, a few
//! times less than a surface-area-heuristic build (parry's, which this replaces: building its
//! tree for every level was a sixth of `lod`'s instructions), and answers nearest-point
//! queries about as fast: a query descends to the nearer child first and skips every box
//! farther than the best point found so far, so its answer is the exact nearest point (the
//! same as trying every triangle: `tests::the_tree_finds_what_every_triangle_finds`).

use curvlod_mesh::Mesh;
use glam::DVec3;

use crate::MetricsError;

/// The point of a surface nearest to a query point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nearest {
    /// The nearest point.
    pub point: DVec3,
    /// The triangle of the indexed mesh that holds it (on an edge or a vertex shared by
    /// several triangles at the same distance: the first of them that the tree reaches, the
    /// same one every time).
    pub triangle: u32,
    /// Its barycentric coordinates in that triangle.
    pub barycentric: [f64; 3],
    /// The distance from the query point.
    pub distance: f64,
}

/// Most triangles in a leaf of the tree.
const LEAF: usize = 4;

/// A node of the tree: its box and, for a leaf, its triangles (`start..start + count` of
/// the tree's triangle order); for an inner node (`count == 0`), its two children are nodes
/// `start` and `start + 1`.
#[derive(Clone, Copy, Debug)]
struct Node {
    lo: [f32; 3],
    hi: [f32; 3],
    start: u32,
    count: u32,
}

/// A mesh's surface, indexed for nearest-point queries (a bounding-volume hierarchy over its
/// triangles). Triangles of zero area are left out: they add no surface, only a line or a
/// point their neighbours already hold, and their normal is undefined.
pub struct SurfaceIndex {
    nodes: Vec<Node>,
    /// The corners of each triangle, in the tree's order.
    corners: Vec<[DVec3; 3]>,
    /// For each triangle in the tree's order, its index in the mesh.
    triangles: Vec<u32>,
}

impl SurfaceIndex {
    /// Indexes `mesh`. Fails when no triangle has area.
    pub fn new(mesh: &Mesh) -> Result<SurfaceIndex, MetricsError> {
        let mut order: Vec<u32> = (0..mesh.triangle_count())
            .filter(|&t| mesh.face_cross(t) != DVec3::ZERO)
            .map(|t| t as u32)
            .collect();
        if order.is_empty() {
            return Err(MetricsError::NoSurface {
                mesh: "the indexed mesh",
            });
        }
        // Per triangle: its box (f32, exact: the corners are f32) and its centroid.
        let boxes: Vec<([f32; 3], [f32; 3])> = (0..mesh.triangle_count())
            .map(|t| {
                let [a, b, c] = mesh.triangle_positions(t);
                (a.min(b).min(c).to_array(), a.max(b).max(c).to_array())
            })
            .collect();
        let centroid = |t: u32| {
            let (lo, hi) = boxes[t as usize];
            [lo[0] + hi[0], lo[1] + hi[1], lo[2] + hi[2]]
        };
        let mut nodes = Vec::with_capacity(2 * order.len().div_ceil(LEAF));
        // (node, range of `order`); a node's children are made right after it (left first).
        let mut stack = vec![(0usize, 0usize, order.len())];
        nodes.push(Node {
            lo: [0.0; 3],
            hi: [0.0; 3],
            start: 0,
            count: 0,
        });
        while let Some((at, start, end)) = stack.pop() {
            let part = &mut order[start..end];
            let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
            let (mut clo, mut chi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
            for &t in part.iter() {
                let (l, h) = boxes[t as usize];
                let c = centroid(t);
                for k in 0..3 {
                    lo[k] = lo[k].min(l[k]);
                    hi[k] = hi[k].max(h[k]);
                    clo[k] = clo[k].min(c[k]);
                    chi[k] = chi[k].max(c[k]);
                }
            }
            nodes[at].lo = lo;
            nodes[at].hi = hi;
            if part.len() <= LEAF {
                nodes[at].start = start as u32;
                nodes[at].count = part.len() as u32;
                continue;
            }
            let axis = (0..3)
                .max_by(|&a, &b| (chi[a] - clo[a]).total_cmp(&(chi[b] - clo[b])))
                .unwrap_or(0);
            let mid = part.len() / 2;
            // Ties by index, so that the tree is the same whatever the sort's internals.
            part.select_nth_unstable_by(mid, |&a, &b| {
                centroid(a)[axis]
                    .total_cmp(&centroid(b)[axis])
                    .then(a.cmp(&b))
            });
            let left = nodes.len();
            let right = left + 1;
            for _ in 0..2 {
                nodes.push(Node {
                    lo: [0.0; 3],
                    hi: [0.0; 3],
                    start: 0,
                    count: 0,
                });
            }
            nodes[at].start = left as u32;
            // The children sit side by side; `start` names the left one.
            stack.push((right, start + mid, end));
            stack.push((left, start, start + mid));
        }
        let corners = order
            .iter()
            .map(|&t| mesh.triangle_positions(t as usize).map(|p| p.as_dvec3()))
            .collect();
        Ok(SurfaceIndex {
            nodes,
            corners,
            triangles: order,
        })
    }

    /// The point of the surface nearest to `p`, computed in f64 from the mesh's f32
    /// positions; the same point every time for the same `p`.
    pub fn nearest(&self, p: DVec3) -> Nearest {
        let mut best = (f64::INFINITY, 0usize, DVec3::ZERO, [1.0 / 3.0; 3]);
        // (node, squared distance to its box); nearer child on top.
        let mut stack: Vec<(u32, f64)> = Vec::with_capacity(64);
        stack.push((0, 0.0));
        while let Some((at, bound)) = stack.pop() {
            // A box exactly as far as the best point may hold a point as near: look.
            if bound > best.0 {
                continue;
            }
            let node = &self.nodes[at as usize];
            if node.count > 0 {
                let start = node.start as usize;
                for i in start..start + node.count as usize {
                    let (point, barycentric) = closest_on_triangle(p, &self.corners[i]);
                    let d2 = (p - point).length_squared();
                    if d2 < best.0 {
                        best = (d2, i, point, barycentric);
                    }
                }
                continue;
            }
            let (a, b) = (node.start, node.start + 1);
            let (da, db) = (
                box_distance_squared(p, &self.nodes[a as usize]),
                box_distance_squared(p, &self.nodes[b as usize]),
            );
            let (near, far) = if db < da {
                ((b, db), (a, da))
            } else {
                ((a, da), (b, db))
            };
            if far.1 <= best.0 {
                stack.push(far);
            }
            if near.1 <= best.0 {
                stack.push(near);
            }
        }
        let (_, i, point, barycentric) = best;
        Nearest {
            point,
            triangle: self.triangles[i],
            barycentric,
            distance: (p - point).length(),
        }
    }
}

/// The squared distance from `p` to `node`'s box, rounded down a little so that a box is
/// never skipped for rounding when a point in it is as near as the best one.
fn box_distance_squared(p: DVec3, node: &Node) -> f64 {
    let mut d2 = 0.0;
    for k in 0..3 {
        let (lo, hi) = (node.lo[k] as f64, node.hi[k] as f64);
        let x = p[k];
        let d = if x < lo {
            lo - x
        } else if x > hi {
            x - hi
        } else {
            0.0
        };
        d2 += d * d;
    }
    d2 * (1.0 - 1e-12)
}

/// The point of triangle `abc` nearest to `p`, with its barycentric coordinates: the
/// Voronoi-region walk of Ericson, "Real-Time Collision Detection" (2005), §5.1.5 (vertex
/// regions, then edge regions, then the face), in f64.
fn closest_on_triangle(p: DVec3, [a, b, c]: &[DVec3; 3]) -> (DVec3, [f64; 3]) {
    let (a, b, c) = (*a, *b, *c);
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, [1.0, 0.0, 0.0]);
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return (b, [0.0, 1.0, 0.0]);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + ab * v, [1.0 - v, v, 0.0]);
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return (c, [0.0, 0.0, 1.0]);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + ac * w, [1.0 - w, 0.0, w]);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * w, [0.0, 1.0 - w, w]);
    }
    let sum = va + vb + vc;
    if sum.is_nan() || sum <= 0.0 {
        // A sliver whose area rounds away: the nearest of its edges' points.
        return [(a, b, 0, 1), (b, c, 1, 2), (a, c, 0, 2)]
            .into_iter()
            .map(|(s, e, i, j)| {
                let d = e - s;
                let t = if d.length_squared() > 0.0 {
                    ((p - s).dot(d) / d.length_squared()).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let mut barycentric = [0.0; 3];
                barycentric[i] = 1.0 - t;
                barycentric[j] = t;
                (s + d * t, barycentric)
            })
            .min_by(|x, y| (p - x.0).length_squared().total_cmp(&(p - y.0).length_squared()))
            .expect("three edges");
    }
    let (v, w) = (vb / sum, vc / sum);
    (a + ab * v + ac * w, [1.0 - v - w, v, w])
}

#[cfg(test)]
mod tests {
    use super::*;
    use curvlod_mesh::shapes;
    use glam::Vec3;

    #[test]
    fn a_point_above_a_grid_projects_straight_down() {
        let index = SurfaceIndex::new(&shapes::grid(4, 4)).unwrap();
        let n = index.nearest(DVec3::new(0.3, 0.6, 0.25));
        assert!((n.point - DVec3::new(0.3, 0.6, 0.0)).length() < 1e-6);
        assert!((n.distance - 0.25).abs() < 1e-6);
    }

    #[test]
    fn barycentric_coordinates_rebuild_the_point_in_the_mesh_triangle() {
        let mesh = shapes::icosphere(1.0, 1);
        let index = SurfaceIndex::new(&mesh).unwrap();
        for p in [
            DVec3::new(0.9, -0.4, 1.3),
            DVec3::new(0.0, 0.1, 0.05),
            DVec3::new(-3.0, 2.0, 0.5),
        ] {
            let n = index.nearest(p);
            let [a, b, c] = mesh
                .triangle_positions(n.triangle as usize)
                .map(|p| p.as_dvec3());
            let rebuilt = a * n.barycentric[0] + b * n.barycentric[1] + c * n.barycentric[2];
            assert!((rebuilt - n.point).length() < 1e-12);
            assert!(n.barycentric.iter().all(|&x| (0.0..=1.0).contains(&x)));
        }
    }

    #[test]
    fn zero_area_triangles_are_skipped_and_a_mesh_of_them_is_refused() {
        let flat = Mesh::from_triangles(vec![Vec3::ZERO, Vec3::X, Vec3::X * 2.0], vec![[0, 1, 2]])
            .unwrap();
        assert!(matches!(
            SurfaceIndex::new(&flat),
            Err(MetricsError::NoSurface { .. })
        ));
        let mixed = Mesh::from_triangles(
            vec![Vec3::ZERO, Vec3::X, Vec3::X * 2.0, Vec3::Y],
            vec![[0, 1, 2], [0, 1, 3]],
        )
        .unwrap();
        let n = SurfaceIndex::new(&mixed)
            .unwrap()
            .nearest(DVec3::new(0.2, 0.2, 1.0));
        assert_eq!(n.triangle, 1);
    }

    /// Points around `mesh`'s box, from a fixed sequence (SplitMix64 steps).
    fn points(mesh: &Mesh, count: usize) -> Vec<DVec3> {
        let b = mesh.bounding_box().unwrap();
        let (lo, hi) = (b.min.as_dvec3(), b.max.as_dvec3());
        let mut state = 7u64;
        let mut next = || {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..count)
            .map(|_| {
                let u = DVec3::new(next(), next(), next()) * 1.6 - 0.3;
                lo + (hi - lo) * u
            })
            .collect()
    }

    fn brute_force(mesh: &Mesh, p: DVec3) -> f64 {
        (0..mesh.triangle_count())
            .filter(|&t| mesh.face_cross(t) != DVec3::ZERO)
            .map(|t| {
                let corners = mesh.triangle_positions(t).map(|p| p.as_dvec3());
                (p - closest_on_triangle(p, &corners).0).length()
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn the_tree_finds_what_every_triangle_finds() {
        for mesh in [
            shapes::icosphere(1.0, 3),
            shapes::bumpy_blob(2),
            shapes::grid(9, 5),
        ] {
            let index = SurfaceIndex::new(&mesh).unwrap();
            for p in points(&mesh, 400) {
                assert_eq!(index.nearest(p).distance, brute_force(&mesh, p), "{p}");
            }
        }
    }

    #[test]
    fn distances_to_a_unit_icosphere_are_those_to_its_flat_faces() {
        // Outside, far enough that the nearest feature is on the polyhedron: a point on the
        // ray through a face's centre at radius r is r − inradius from it.
        let sphere = shapes::icosphere(1.0, 0);
        let index = SurfaceIndex::new(&sphere).unwrap();
        let inradius = ((5.0 + 2.0 * 5f64.sqrt()) / 15.0).sqrt();
        for t in 0..sphere.triangle_count() {
            let [a, b, c] = sphere.triangle_positions(t).map(|p| p.as_dvec3());
            let centre = (a + b + c) / 3.0;
            let n = index.nearest(centre.normalize() * 2.0);
            assert!((n.distance - (2.0 - inradius)).abs() < 1e-6, "{t}: {n:?}");
            assert!((n.point - centre).length() < 1e-6);
        }
    }

    #[test]
    fn a_vertex_region_query_lands_on_the_vertex() {
        let tri = [DVec3::ZERO, DVec3::X, DVec3::Y];
        assert_eq!(
            closest_on_triangle(DVec3::new(-1.0, -1.0, 0.5), &tri),
            (DVec3::ZERO, [1.0, 0.0, 0.0])
        );
        let (point, b) = closest_on_triangle(DVec3::new(1.0, 1.0, 0.0), &tri);
        assert!((point - DVec3::new(0.5, 0.5, 0.0)).length() < 1e-15);
        assert!((b[1] - 0.5).abs() < 1e-15 && (b[2] - 0.5).abs() < 1e-15);
    }
}
