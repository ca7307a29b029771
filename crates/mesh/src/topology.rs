//! Topology over the welded positions: edges with their faces, boundary loops, non-manifold
//! edges and vertices, components, Euler characteristic and genus, and face defects.
//!
//! A triangle that repeats a position (two corners welded together) has no edges and no area:
//! it counts as degenerate and takes no part in edges, fans, components or the Euler
//! characteristic. A zero-area triangle with three distinct corners is degenerate too, but it
//! still connects its vertices, since removing it would open the surface.
//!
//! [`Mesh::triangle_floor`] bounds from below the triangles any mesh of the same topology
//! needs, so that a simplification that stops above its target can say whether the target
//! was within reach without removing a component, closing a hole or changing the genus.

use crate::Mesh;

/// An undirected edge between two positions (`v[0] < v[1]`) and the triangles that use it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Edge {
    /// The two positions, smaller first.
    pub v: [u32; 2],
    /// The triangles that have this edge, in increasing order.
    pub faces: Vec<u32>,
}

/// The edge structure of a mesh, computed once by [`Mesh::topology`].
#[derive(Clone, Debug, PartialEq)]
pub struct Topology {
    /// Every edge, sorted by its vertex pair.
    pub edges: Vec<Edge>,
    /// For each edge, whether its two faces traverse it in the same direction (a flipped
    /// neighbour). Always false for edges without exactly two faces.
    pub misoriented: Vec<bool>,
}

/// The counts `curvlod info` prints.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct TopologyReport {
    /// Triangles.
    pub triangles: usize,
    /// Welded positions (referenced or not).
    pub unique_positions: usize,
    /// Distinct undirected edges.
    pub edges: usize,
    /// Edges with exactly one face.
    pub boundary_edges: usize,
    /// Edges with more than two faces.
    pub nonmanifold_edges: usize,
    /// Vertices whose faces form more than one fan.
    pub nonmanifold_vertices: usize,
    /// Triangles that repeat a position or have zero area.
    pub degenerate_faces: usize,
    /// Triangles over the same three positions as an earlier triangle (in any order).
    pub duplicate_faces: usize,
    /// Edges whose two faces disagree on orientation.
    pub misoriented_edges: usize,
    /// Positions no triangle uses.
    pub unreferenced_vertices: usize,
    /// Boundary loops.
    pub boundary_loops: usize,
    /// Connected components (through shared vertices).
    pub components: usize,
    /// V - E + F over the non-collapsed triangles and the vertices they use.
    pub euler_characteristic: i64,
    /// (2 - χ) / 2, defined for a closed, manifold, consistently oriented single component.
    pub genus: Option<i64>,
    /// No boundary edges, no non-manifold edges or vertices, and at least one triangle.
    pub watertight: bool,
}

/// The fewest triangles a mesh with a given topology can have ([`Mesh::triangle_floor`]): a
/// lower bound, summed over the connected components, that no simplification keeping every
/// component, hole and handle can go below.
///
/// For a manifold component with Euler characteristic χ and `b` boundary loops, with `V`
/// vertices, `E` edges, `F` triangles and `E_b` border edges: every triangle has three edges
/// and every interior edge two triangles, so `3F = 2E − E_b`, and with `χ = V − E + F`,
/// `F = 2V − E_b − 2χ`. The edges join distinct pairs of vertices (`E ≤ V(V−1)/2`) and every
/// boundary loop has at least three vertices of its own (`E_b ≥ 3b`, `E_b ≤ V`). The least `F`
/// under those constraints is, for a closed component, `2V − 2χ` at the least `V ≥ 3` with
/// `3V − 3χ ≤ V(V−1)/2` (Heawood's bound: 14 for a torus, 22 for genus 2; 2 for a sphere, a
/// triangle written on both sides, as a double-sided sheet simplifies to), and
/// with borders `V − 2χ` (every vertex on the border) at the least `V ≥ max(3, 3b)` with
/// `2V − 3χ ≤ V(V−1)/2` (1 for a disc, 6 for an annulus). A bound, not always a triangulation
/// that exists: genus 2 needs 24, not 22. A component with a non-manifold edge or vertex
/// counts one triangle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TriangleFloor {
    /// The bound: the sum of the components' bounds.
    pub triangles: usize,
    /// Connected components (through shared vertices).
    pub components: usize,
    /// Boundary loops of the manifold components.
    pub holes: usize,
    /// Handles of the manifold components: `(2 − χ − b) / 2` each, summed (orientable).
    pub genus: i64,
    /// Components with a non-manifold edge or vertex, bounded by one triangle each.
    pub nonmanifold_components: usize,
}

/// The least triangles of one manifold component with Euler characteristic `chi` and `holes`
/// boundary loops (see [`TriangleFloor`]).
pub fn component_floor(chi: i64, holes: usize) -> usize {
    let holes = holes as i64;
    // Edges of the least triangulation with `v` vertices, and whether they fit in `v`
    // vertices' pairs.
    let fits = |v: i64, edges: i64| edges <= v * (v - 1) / 2;
    let mut v = 3.max(3 * holes);
    if holes == 0 {
        while !fits(v, 3 * v - 3 * chi) {
            v += 1;
        }
        (2 * v - 2 * chi).max(1) as usize
    } else {
        while !fits(v, 2 * v - 3 * chi) {
            v += 1;
        }
        (v - 2 * chi).max(1) as usize
    }
}

/// True when triangle `t` repeats a position.
fn collapsed(t: &[u32; 3]) -> bool {
    t[0] == t[1] || t[1] == t[2] || t[0] == t[2]
}

/// A tiny union-find with path halving.
struct DisjointSets(Vec<u32>);

impl DisjointSets {
    fn new(n: usize) -> Self {
        DisjointSets((0..n as u32).collect())
    }
    fn find(&mut self, mut x: u32) -> u32 {
        while self.0[x as usize] != x {
            let parent = self.0[self.0[x as usize] as usize];
            self.0[x as usize] = parent;
            x = parent;
        }
        x
    }
    fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            self.0[ra.max(rb) as usize] = ra.min(rb);
        }
    }
}

impl Mesh {
    /// Edges with their faces, and which of them are misoriented.
    pub fn topology(&self) -> Topology {
        // (min, max, face, forward) per half-edge, sorted: equal edges become runs.
        let mut half: Vec<(u32, u32, u32, bool)> = Vec::with_capacity(self.triangle_count() * 3);
        for (f, t) in self.triangles().iter().enumerate() {
            if collapsed(t) {
                continue;
            }
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                half.push((a.min(b), a.max(b), f as u32, a < b));
            }
        }
        half.sort_unstable();
        let mut edges = Vec::with_capacity(half.len() / 2 + 1);
        let mut misoriented = Vec::with_capacity(half.len() / 2 + 1);
        let mut i = 0;
        while i < half.len() {
            let mut j = i + 1;
            while j < half.len() && half[j].0 == half[i].0 && half[j].1 == half[i].1 {
                j += 1;
            }
            let run = &half[i..j];
            edges.push(Edge {
                v: [run[0].0, run[0].1],
                faces: run.iter().map(|h| h.2).collect(),
            });
            misoriented.push(run.len() == 2 && run[0].3 == run[1].3);
            i = j;
        }
        Topology { edges, misoriented }
    }

    /// For each position, the non-collapsed triangles that use it (compressed rows).
    pub fn vertex_faces(&self) -> (Vec<u32>, Vec<u32>) {
        let mut offsets = vec![0u32; self.vertex_count() + 1];
        for t in self.triangles().iter().filter(|t| !collapsed(t)) {
            for &v in t {
                offsets[v as usize + 1] += 1;
            }
        }
        for i in 1..offsets.len() {
            offsets[i] += offsets[i - 1];
        }
        let mut fill = offsets.clone();
        let mut faces = vec![0u32; offsets[self.vertex_count()] as usize];
        for (f, t) in self.triangles().iter().enumerate() {
            if collapsed(t) {
                continue;
            }
            for &v in t {
                faces[fill[v as usize] as usize] = f as u32;
                fill[v as usize] += 1;
            }
        }
        (offsets, faces)
    }

    /// The positions whose neighbourhood is not a disk or a half-disk: those on a non-manifold
    /// edge (more than two faces), and those whose faces form more than one fan
    /// (edge-connected group of triangles around the vertex), such as bow-ties. Counting the
    /// ends of non-manifold edges is the usual definition (a vertex whose link is not a
    /// single path or cycle), and the one the shared test manifest uses.
    pub fn nonmanifold_vertices(&self) -> Vec<u32> {
        let (offsets, faces) = self.vertex_faces();
        let mut out = Vec::new();
        let mut pairs: Vec<(u32, u32)> = Vec::new();
        for v in 0..self.vertex_count() {
            let fs = &faces[offsets[v] as usize..offsets[v + 1] as usize];
            if fs.len() < 2 {
                continue;
            }
            pairs.clear();
            for (local, &f) in fs.iter().enumerate() {
                for &u in &self.triangles()[f as usize] {
                    if u != v as u32 {
                        pairs.push((u, local as u32));
                    }
                }
            }
            pairs.sort_unstable();
            // A neighbour that appears in three or more of the faces is the far end of a
            // non-manifold edge.
            let on_nonmanifold_edge = pairs.windows(3).any(|w| w[0].0 == w[2].0);
            let mut sets = DisjointSets::new(fs.len());
            for w in pairs.windows(2) {
                if w[0].0 == w[1].0 {
                    sets.union(w[0].1, w[1].1);
                }
            }
            let fans = (0..fs.len() as u32).filter(|&i| sets.find(i) == i).count();
            if on_nonmanifold_edge || fans > 1 {
                out.push(v as u32);
            }
        }
        out
    }

    /// For each position, its component id (the smallest position index in it), or `u32::MAX`
    /// for a position no non-collapsed triangle uses; and the number of components.
    pub fn components(&self) -> (Vec<u32>, usize) {
        let mut sets = DisjointSets::new(self.vertex_count());
        let mut used = vec![false; self.vertex_count()];
        for t in self.triangles().iter().filter(|t| !collapsed(t)) {
            sets.union(t[0], t[1]);
            sets.union(t[1], t[2]);
            for &v in t {
                used[v as usize] = true;
            }
        }
        let mut count = 0;
        let ids = (0..self.vertex_count() as u32)
            .map(|v| {
                if !used[v as usize] {
                    return u32::MAX;
                }
                let r = sets.find(v);
                if r == v {
                    count += 1;
                }
                r
            })
            .collect();
        (ids, count)
    }

    /// Boundary loops as position sequences. Where more than two boundary edges meet at a
    /// vertex the walk takes them in index order, so every boundary edge is in exactly one loop.
    pub fn boundary_loops(&self, topology: &Topology) -> Vec<Vec<u32>> {
        let boundary: Vec<[u32; 2]> = topology
            .edges
            .iter()
            .filter(|e| e.faces.len() == 1)
            .map(|e| e.v)
            .collect();
        let mut adjacency: Vec<(u32, u32)> = boundary
            .iter()
            .enumerate()
            .flat_map(|(i, e)| [(e[0], i as u32), (e[1], i as u32)])
            .collect();
        adjacency.sort_unstable();
        let incident = |v: u32| {
            let lo = adjacency.partition_point(|a| a.0 < v);
            let hi = adjacency.partition_point(|a| a.0 <= v);
            &adjacency[lo..hi]
        };
        let mut used = vec![false; boundary.len()];
        let mut loops = Vec::new();
        for start in 0..boundary.len() {
            if used[start] {
                continue;
            }
            used[start] = true;
            let first = boundary[start][0];
            let mut chain = vec![first];
            let mut at = boundary[start][1];
            while at != first {
                chain.push(at);
                match incident(at).iter().find(|&&(_, e)| !used[e as usize]) {
                    Some(&(_, e)) => {
                        used[e as usize] = true;
                        let [a, b] = boundary[e as usize];
                        at = if a == at { b } else { a };
                    }
                    None => break,
                }
            }
            loops.push(chain);
        }
        loops
    }

    /// The fewest triangles a mesh of this topology can have: every component kept, every
    /// hole and handle kept ([`TriangleFloor`]).
    pub fn triangle_floor(&self) -> TriangleFloor {
        let topology = self.topology();
        let (ids, _) = self.components();
        // Per component root: (vertices, edges, faces, boundary loops, non-manifold).
        let mut parts: std::collections::BTreeMap<u32, (i64, i64, i64, usize, bool)> =
            std::collections::BTreeMap::new();
        for (v, &id) in ids.iter().enumerate() {
            if id != u32::MAX {
                parts.entry(id).or_default().0 += 1;
                debug_assert!(id as usize <= v);
            }
        }
        for e in &topology.edges {
            let part = parts.entry(ids[e.v[0] as usize]).or_default();
            part.1 += 1;
            part.4 |= e.faces.len() > 2;
        }
        for t in self.triangles().iter().filter(|t| !collapsed(t)) {
            parts.entry(ids[t[0] as usize]).or_default().2 += 1;
        }
        for chain in self.boundary_loops(&topology) {
            parts.entry(ids[chain[0] as usize]).or_default().3 += 1;
        }
        for v in self.nonmanifold_vertices() {
            parts.entry(ids[v as usize]).or_default().4 = true;
        }
        let mut floor = TriangleFloor {
            components: parts.len(),
            ..TriangleFloor::default()
        };
        for &(v, e, f, holes, nonmanifold) in parts.values() {
            if nonmanifold {
                floor.nonmanifold_components += 1;
                floor.triangles += 1;
                continue;
            }
            let chi = v - e + f;
            floor.triangles += component_floor(chi, holes);
            floor.holes += holes;
            floor.genus += (2 - chi - holes as i64) / 2;
        }
        floor
    }

    /// Every count `curvlod info` reports.
    pub fn topology_report(&self) -> TopologyReport {
        let topology = self.topology();
        let mut used = vec![false; self.vertex_count()];
        let mut referenced = vec![false; self.vertex_count()];
        let mut degenerate = 0;
        let mut keys: Vec<[u32; 3]> = Vec::with_capacity(self.triangle_count());
        for (f, t) in self.triangles().iter().enumerate() {
            for &v in t {
                referenced[v as usize] = true;
            }
            if collapsed(t) {
                degenerate += 1;
                continue;
            }
            if self.face_cross(f) == glam::DVec3::ZERO {
                degenerate += 1;
            }
            for &v in t {
                used[v as usize] = true;
            }
            let mut k = *t;
            k.sort_unstable();
            keys.push(k);
        }
        keys.sort_unstable();
        let duplicate_faces = keys.windows(2).filter(|w| w[0] == w[1]).count();
        let boundary_edges = topology.edges.iter().filter(|e| e.faces.len() == 1).count();
        let nonmanifold_edges = topology.edges.iter().filter(|e| e.faces.len() > 2).count();
        let misoriented_edges = topology.misoriented.iter().filter(|&&m| m).count();
        let nonmanifold_vertices = self.nonmanifold_vertices().len();
        let (_, components) = self.components();
        let v = used.iter().filter(|&&u| u).count() as i64;
        let f = keys.len() as i64;
        let euler_characteristic = v - topology.edges.len() as i64 + f;
        let watertight =
            f > 0 && boundary_edges == 0 && nonmanifold_edges == 0 && nonmanifold_vertices == 0;
        let genus = (watertight && components == 1 && misoriented_edges == 0)
            .then_some((2 - euler_characteristic) / 2);
        TopologyReport {
            triangles: self.triangle_count(),
            unique_positions: self.vertex_count(),
            edges: topology.edges.len(),
            boundary_edges,
            nonmanifold_edges,
            nonmanifold_vertices,
            degenerate_faces: degenerate,
            duplicate_faces,
            misoriented_edges,
            unreferenced_vertices: referenced.iter().filter(|&&r| !r).count(),
            boundary_loops: self.boundary_loops(&topology).len(),
            components,
            euler_characteristic,
            genus,
            watertight,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::{Mesh, Vec3};

    fn tetrahedron() -> Mesh {
        Mesh::from_triangles(
            vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z],
            vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
        )
        .unwrap()
    }

    #[test]
    fn tetrahedron_is_a_watertight_sphere() {
        let r = tetrahedron().topology_report();
        assert_eq!(r.edges, 6);
        assert_eq!(r.boundary_edges, 0);
        assert_eq!(r.euler_characteristic, 2);
        assert_eq!(r.genus, Some(0));
        assert!(r.watertight);
        assert_eq!(r.misoriented_edges, 0);
    }

    #[test]
    fn single_triangle_has_one_boundary_loop_of_three_edges() {
        let m = Mesh::from_triangles(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]).unwrap();
        let r = m.topology_report();
        assert_eq!(r.boundary_edges, 3);
        assert_eq!(r.boundary_loops, 1);
        assert_eq!(r.genus, None);
        assert_eq!(m.boundary_loops(&m.topology())[0].len(), 3);
    }

    #[test]
    fn bow_tie_vertex_is_nonmanifold() {
        let m = Mesh::from_triangles(
            vec![
                Vec3::ZERO,
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(1.0, -1.0, 0.0),
                Vec3::new(-1.0, 1.0, 0.0),
                Vec3::new(-1.0, -1.0, 0.0),
            ],
            vec![[0, 2, 1], [0, 3, 4]],
        )
        .unwrap();
        assert_eq!(m.nonmanifold_vertices(), vec![0]);
        assert_eq!(m.topology_report().components, 1);
    }

    #[test]
    fn three_faces_on_one_edge_make_it_and_its_ends_nonmanifold() {
        let m = Mesh::from_triangles(
            vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z, Vec3::NEG_Y],
            vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
        )
        .unwrap();
        assert_eq!(m.topology_report().nonmanifold_edges, 1);
        assert_eq!(m.nonmanifold_vertices(), vec![0, 1]);
    }

    #[test]
    fn defects_are_counted() {
        let m = Mesh::from_triangles(
            vec![
                Vec3::ZERO,
                Vec3::X,
                Vec3::Y,
                Vec3::new(2.0, 0.0, 0.0),
                Vec3::Z,
            ],
            vec![[0, 1, 2], [2, 1, 0], [0, 0, 1], [0, 1, 3]],
        )
        .unwrap();
        let r = m.topology_report();
        assert_eq!(r.duplicate_faces, 1);
        assert_eq!(r.degenerate_faces, 2);
        assert_eq!(r.unreferenced_vertices, 1);
    }

    #[test]
    fn floors_of_known_minimal_triangulations() {
        use super::component_floor;
        // A triangle on both sides, the 7-vertex torus, a triangle, the 6-triangle annulus.
        assert_eq!(component_floor(2, 0), 2);
        assert_eq!(component_floor(0, 0), 14);
        assert_eq!(component_floor(1, 1), 1);
        assert_eq!(component_floor(0, 2), 6);
        // Heawood's bound for genus 2 and 4: V ≥ 9 and 11 vertices.
        assert_eq!(component_floor(-2, 0), 22);
        assert_eq!(component_floor(-6, 0), 34);
        // Each hole of a sphere costs vertices: a disc with two holes (χ = −1) needs 9 border
        // vertices, so 9 + 2 triangles.
        assert_eq!(component_floor(-1, 3), 11);
    }

    #[test]
    fn floor_sums_components_and_never_exceeds_the_mesh() {
        use crate::shapes;
        let torus = shapes::torus(1.0, 0.3, 12, 8);
        let f = torus.triangle_floor();
        assert_eq!((f.triangles, f.components, f.genus, f.holes), (14, 1, 1, 0));
        let grid = shapes::grid(4, 4);
        let g = grid.triangle_floor();
        assert_eq!((g.triangles, g.components, g.genus, g.holes), (1, 1, 0, 1));
        let both = shapes::disjoint(&[&torus, &shapes::icosphere(1.0, 1)]);
        let b = both.triangle_floor();
        assert_eq!((b.triangles, b.components), (16, 2));
        assert!(b.triangles <= both.triangle_count());
        let t = tetrahedron().triangle_floor();
        assert_eq!((t.triangles, t.genus), (2, 0));
    }

    #[test]
    fn a_nonmanifold_component_counts_one_triangle() {
        let m = Mesh::from_triangles(
            vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z, Vec3::NEG_Y],
            vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
        )
        .unwrap();
        let f = m.triangle_floor();
        assert_eq!((f.triangles, f.nonmanifold_components), (1, 1));
    }

    #[test]
    fn a_flipped_neighbour_makes_its_shared_edge_misoriented() {
        let m = Mesh::from_triangles(
            vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 0.0)],
            vec![[0, 1, 2], [1, 2, 3]],
        )
        .unwrap();
        let r = m.topology_report();
        assert_eq!(r.misoriented_edges, 1);
        assert_eq!(r.genus, None);
    }
}
