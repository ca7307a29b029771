//! Nearest-point-on-mesh queries: a bounding-volume hierarchy over a mesh's triangles, built
//! once per mesh (the input of a chain is indexed once for every level), and an exact
//! point-to-triangle projection in f64.
//!
//! The tree is built top-down with the binned surface-area heuristic, down to leaves of at
//! most [`LEAF`] triangles: a scan per level of the tree, several times less work than parry's
//! build, which this replaces (building parry's tree for the input and every level was a sixth
//! of `lod`'s instructions on the turbine blade). A query descends to the nearer child first
//! and skips every box farther than the best point found so far, so its answer is the exact
//! nearest point, the one trying every triangle finds
//! (`tests::the_tree_finds_what_every_triangle_finds`).

use curvlod_mesh::{closest_on_triangle, Mesh};
use glam::{DVec3, Vec3A};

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
    lo: [f64; 3],
    hi: [f64; 3],
    start: u32,
    count: u32,
}

impl Node {
    const EMPTY: Node = Node {
        lo: [0.0; 3],
        hi: [0.0; 3],
        start: 0,
        count: 0,
    };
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
        let order: Vec<u32> = (0..mesh.triangle_count())
            .filter(|&t| mesh.face_cross(t) != DVec3::ZERO)
            .map(|t| t as u32)
            .collect();
        if order.is_empty() {
            return Err(MetricsError::NoSurface {
                mesh: "the indexed mesh",
            });
        }
        let mut order = order;
        let items: Vec<Item> = order
            .iter()
            .map(|&t| {
                let [a, b, c] = mesh.triangle_positions(t as usize).map(Vec3A::from);
                let bounds = Bounds {
                    lo: a.min(b).min(c),
                    hi: a.max(b).max(c),
                };
                Item {
                    bounds,
                    centre: bounds.lo + bounds.hi,
                }
            })
            .collect();
        // `items` is indexed by position in the first `order`; the build sorts a permutation.
        let mut slots: Vec<u32> = (0..order.len() as u32).collect();
        let mut nodes = Vec::with_capacity(2 * order.len().div_ceil(LEAF));
        nodes.push(Node::EMPTY);
        let (all, centres) = bounds_of(&items, &slots);
        build(&mut nodes, 0, &items, &mut slots, 0, 0, all, centres);
        order = slots.iter().map(|&i| order[i as usize]).collect();
        let corners: Vec<[DVec3; 3]> = order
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
        // (node, squared distance to its box); the nearer child on top. The tree is at most
        // `SAH_DEPTH` + 32 deep (see `build`), and each level leaves at most one node behind.
        let mut stack = [(0u32, 0.0f64); 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let (at, bound) = stack[top];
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
                stack[top] = far;
                top += 1;
            }
            if near.1 <= best.0 {
                stack[top] = near;
                top += 1;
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

/// Bins of the surface-area heuristic's split search.
const BINS: usize = 12;

/// Depth of the tree below which its splits are medians.
const SAH_DEPTH: usize = 24;

/// An axis-aligned box, empty as [`Bounds::EMPTY`]. In f32, the positions' own precision:
/// a box of f32 corners is exact.
#[derive(Clone, Copy, Debug)]
struct Bounds {
    lo: Vec3A,
    hi: Vec3A,
}

impl Bounds {
    const EMPTY: Bounds = Bounds {
        lo: Vec3A::INFINITY,
        hi: Vec3A::NEG_INFINITY,
    };

    fn grow(&mut self, other: &Bounds) {
        self.lo = self.lo.min(other.lo);
        self.hi = self.hi.max(other.hi);
    }

    fn add(&mut self, p: Vec3A) {
        self.lo = self.lo.min(p);
        self.hi = self.hi.max(p);
    }

    /// Half the surface area (0 when empty).
    fn area(&self) -> f64 {
        let d = (self.hi - self.lo).max(Vec3A::ZERO).as_dvec3();
        d.x * d.y + d.y * d.z + d.z * d.x
    }

    fn lo(&self) -> [f64; 3] {
        self.lo.as_dvec3().to_array()
    }

    fn hi(&self) -> [f64; 3] {
        self.hi.as_dvec3().to_array()
    }
}

/// A triangle as the tree's build sees it: its box and its box's centre (doubled).
struct Item {
    bounds: Bounds,
    centre: Vec3A,
}

/// One side of a split: the box of its triangles and the box of their centres.
type Side = (Bounds, Bounds);

/// The bounds of `slots`' triangles and of their centres.
fn bounds_of(items: &[Item], slots: &[u32]) -> Side {
    let (mut all, mut centres) = (Bounds::EMPTY, Bounds::EMPTY);
    for &s in slots {
        let item = &items[s as usize];
        all.grow(&item.bounds);
        centres.add(item.centre);
    }
    (all, centres)
}

/// Makes node `at` over the triangles `slots` (indices into `items`; reordered here), whose
/// box is `all` and whose centres' box is `centres`; `offset` is where `slots` starts in the
/// whole order. A leaf when it holds at most [`LEAF`] triangles, else two children side by
/// side, split where the surface-area heuristic says (centres binned along the longest axis
/// of their box: Wald, "On fast construction of SAH-based bounding volume hierarchies",
/// 2007); the bins give the children's boxes, so each level of the tree is one pass over its
/// triangles. Where no split separates the centres, or below [`SAH_DEPTH`], the range is
/// halved instead, so that no tree is deeper than `SAH_DEPTH` + log2(triangles) (a query's
/// stack holds one node per level).
#[allow(clippy::too_many_arguments)]
fn build(
    nodes: &mut Vec<Node>,
    at: usize,
    items: &[Item],
    slots: &mut [u32],
    offset: usize,
    depth: usize,
    all: Bounds,
    centres: Bounds,
) {
    if slots.len() <= LEAF {
        nodes[at] = Node {
            lo: all.lo(),
            hi: all.hi(),
            start: offset as u32,
            count: slots.len() as u32,
        };
        return;
    }
    let extent = centres.hi - centres.lo;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let mut split = None;
    if extent[axis] > 0.0 && depth < SAH_DEPTH {
        let (origin, scale) = (centres.lo[axis], BINS as f32 / extent[axis]);
        let bin =
            |s: u32| (((items[s as usize].centre[axis] - origin) * scale) as usize).min(BINS - 1);
        // Per bin: the triangles' box, their centres' box, their count.
        let mut bins = [(Bounds::EMPTY, Bounds::EMPTY, 0usize); BINS];
        for &s in slots.iter() {
            let b = &mut bins[bin(s)];
            let item = &items[s as usize];
            b.0.grow(&item.bounds);
            b.1.add(item.centre);
            b.2 += 1;
        }
        // Right of each bin boundary i (bins i..): boxes and counts.
        let mut right = [(Bounds::EMPTY, Bounds::EMPTY, 0usize); BINS];
        let mut acc = (Bounds::EMPTY, Bounds::EMPTY, 0usize);
        for i in (1..BINS).rev() {
            acc.0.grow(&bins[i].0);
            acc.1.grow(&bins[i].1);
            acc.2 += bins[i].2;
            right[i] = acc;
        }
        // Cost of splitting after bin i: left area × count + right area × count.
        let mut left = (Bounds::EMPTY, Bounds::EMPTY, 0usize);
        // (cost, last bin on the left, left boxes, right boxes)
        let mut best: Option<(f64, usize, Side, Side)> = None;
        for i in 0..BINS - 1 {
            left.0.grow(&bins[i].0);
            left.1.grow(&bins[i].1);
            left.2 += bins[i].2;
            let r = right[i + 1];
            if left.2 == 0 || r.2 == 0 {
                continue;
            }
            let cost = left.0.area() * left.2 as f64 + r.0.area() * r.2 as f64;
            if best.is_none_or(|b| cost < b.0) {
                best = Some((cost, i, (left.0, left.1), (r.0, r.1)));
            }
        }
        if let Some((_, last, l, r)) = best {
            // Those in bins up to `last` first (in place; the same order every time).
            let (mut i, mut j) = (0, slots.len());
            while i < j {
                if bin(slots[i]) <= last {
                    i += 1;
                } else {
                    j -= 1;
                    slots.swap(i, j);
                }
            }
            split = Some((i, l, r));
        }
    }
    let (mid, l, r) = split.unwrap_or_else(|| {
        let mid = slots.len() / 2;
        (
            mid,
            bounds_of(items, &slots[..mid]),
            bounds_of(items, &slots[mid..]),
        )
    });
    let first = nodes.len();
    nodes.push(Node::EMPTY);
    nodes.push(Node::EMPTY);
    let (a, b) = slots.split_at_mut(mid);
    build(nodes, first, items, a, offset, depth + 1, l.0, l.1);
    build(
        nodes,
        first + 1,
        items,
        b,
        offset + mid,
        depth + 1,
        r.0,
        r.1,
    );
    nodes[at] = Node {
        lo: all.lo(),
        hi: all.hi(),
        start: first as u32,
        count: 0,
    };
}

/// The squared distance from `p` to `node`'s box, rounded down a little so that a box is
/// never skipped for rounding when a point in it is as near as the best one.
fn box_distance_squared(p: DVec3, node: &Node) -> f64 {
    let (lo, hi) = (DVec3::from_array(node.lo), DVec3::from_array(node.hi));
    let d = (lo - p).max(p - hi).max(DVec3::ZERO);
    d.length_squared() * (1.0 - 1e-12)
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
        // A fan of 64 triangles through one axis, all with the same centroid (no split
        // separates them: the tree halves their range instead).
        let mut positions = vec![Vec3::Z];
        let mut triangles = Vec::new();
        for k in 0..64 {
            let a = k as f32 / 64.0 * std::f32::consts::PI;
            let u = Vec3::new(a.cos(), a.sin(), 0.0);
            positions.extend([u, -u]);
            triangles.push([0, 2 * k + 1, 2 * k + 2]);
        }
        let fan = Mesh::from_triangles(positions, triangles).unwrap();
        for mesh in [
            shapes::icosphere(1.0, 3),
            shapes::bumpy_blob(2),
            shapes::grid(9, 5),
            fan,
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
