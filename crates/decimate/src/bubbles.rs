//! Bubbles: closed sheets hanging on non-manifold edges, removed when they are thinner than
//! the level's error ([`crate::Stage::Bubbles`]).
//!
//! A *sheet* is a maximal set of live triangles connected across edges of exactly two
//! triangles. A *bubble* is a sheet that touches at least one edge of three or more triangles
//! and has no boundary edge, nor an edge with three or more of its own triangles: every edge of
//! its triangles has two of them, or one on an edge of three or more triangles. Either it is
//! closed by itself (two of its triangles on every edge): a flat tetrahedron zipped onto a
//! surface along one of its edges (its four faces are one sheet, bounded only by non-manifold
//! edges), a closed pillow standing on a surface along a line. Or it is open only onto
//! non-manifold edges and rises off the other sheets (a vertex of its triangles is on none of
//! theirs): a cap on a surface, a blister. Nothing near them collapses: every vertex on a
//! non-manifold edge is pinned. A membrane across a tube (one triangle on three edges of the
//! tube) is not one: every vertex of it is on the tube.
//!
//! Bubbles that share non-manifold edges (a chain of tetrahedra, each sharing an edge with the
//! next) are decided together, as one *cluster*: every bubble of it goes, or none. Of the
//! cluster and the other sheets on its non-manifold edges (the surface it hangs on), the
//! largest (by area, the first on ties) stays, as pruning keeps the largest component:
//! when it is a bubble (a closed surface with bubbles on it, or a closed surface with a
//! membrane inside) it is the surface the others hang on. Deciding bubble by bubble would let
//! a wide ribbon go piece by piece, each piece costing only its distance to the pieces not yet
//! gone.
//!
//! A cluster goes only when
//! * no edge it touches is left with exactly one triangle (no hole opens: an edge keeps two
//!   or more triangles, or none when all of them go),
//! * removing it leaves at least the target,
//! * its *width* is within the level's error: the largest distance from a point that goes (a
//!   vertex left on no triangle, the centroid or an edge midpoint of a removed triangle) to the
//!   nearest triangle that stays and shares a vertex with the cluster. A flat ribbon has no
//!   volume, yet removing it moves the surface by its width; a large flat closed plate is as
//!   far from what stays as it is wide, and stays. With nothing left around it, the width is
//!   infinite.
//!
//! The planes of the removed triangles leave the quadrics of the vertices that stay, where they
//! are the planes the set-up put there (the triangle and its positions as in the input): what
//! went is no longer a surface to stay near, and a cap's steep planes would otherwise pull the
//! surface under it off its plane. The removal's width enters the run's largest error, as a
//! pruned component's error does. The vertices the
//! removal touched are classified again: those whose edges are manifold now may collapse.

use curvlod_mesh::closest_on_triangle;
use glam::DVec3;

use crate::adjacency::DEAD;
use crate::kinds::VertexKind;
use crate::quadric::{triangle_weight, Quadric};
use crate::state::State;
use crate::validity::cross;

/// A sheet of a cluster: its root (its first triangle) and its triangles, ascending.
type Sheet = (u32, Vec<u32>);

/// A cluster of bubbles that may go (see the module doc).
struct Cluster {
    /// Its triangles, ascending.
    faces: Vec<u32>,
    /// The output triangles they stand for (twins included).
    triangles: usize,
    /// Its bubbles.
    sheets: usize,
}

fn root(p: &mut [u32], mut x: u32) -> u32 {
    while p[x as usize] != x {
        let up = p[p[x as usize] as usize];
        p[x as usize] = up;
        x = up;
    }
    x
}

/// Joins the sets of `a` and `b`, the smaller root becoming the root (order-free).
fn join(p: &mut [u32], a: u32, b: u32) {
    let (a, b) = (root(p, a), root(p, b));
    p[a.max(b) as usize] = a.min(b);
}

impl State<'_> {
    /// The clusters of bubbles of the live mesh that no hole forbids (see the module doc), in
    /// the order of their first triangles.
    fn bubble_clusters(&self) -> Vec<Cluster> {
        // Every live edge with its triangle, sorted: each run is one edge.
        let mut edges: Vec<(u32, u32, u32)> = Vec::new();
        for (f, t) in self.tris.iter().enumerate().filter(|(_, t)| t[0] != DEAD) {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                edges.push((a.min(b), a.max(b), f as u32));
            }
        }
        edges.sort_unstable();
        let runs: Vec<&[(u32, u32, u32)]> =
            edges.chunk_by(|x, y| (x.0, x.1) == (y.0, y.1)).collect();
        // Sheets: triangles joined across edges of two.
        let mut sheet: Vec<u32> = (0..self.tris.len() as u32).collect();
        for run in runs.iter().filter(|r| r.len() == 2) {
            join(&mut sheet, run[0].2, run[1].2);
        }
        for f in 0..sheet.len() as u32 {
            let r = root(&mut sheet, f);
            sheet[f as usize] = r;
        }
        // Per sheet (by its root): its area; whether it is torn (an edge of its triangles is a
        // boundary edge or has three or more of them); whether it is open (an edge of three or
        // more triangles has one of its own); whether it rises off the other sheets (a vertex
        // of its triangles is on no other sheet's); whether it touches an edge of three or
        // more triangles.
        let n = self.tris.len();
        let mut area = vec![0.0f64; n];
        let (mut torn, mut open) = (vec![false; n], vec![false; n]);
        let (mut rises, mut touches) = (vec![false; n], vec![false; n]);
        for f in (0..n as u32).filter(|&f| self.tris[f as usize][0] != DEAD) {
            let [a, b, c] = self.tris[f as usize].map(|x| self.pos[x as usize]);
            area[sheet[f as usize] as usize] += 0.5 * cross(a, b, c).length();
        }
        for v in 0..self.pos.len() as u32 {
            if let Some((&first, rest)) = self.faces(v).split_first() {
                let s = sheet[first as usize];
                if rest.iter().all(|&f| sheet[f as usize] == s) {
                    rises[s as usize] = true;
                }
            }
        }
        // Counted as output triangles: a triangle with a back-to-back twin stands for two
        // (`State::weight`), so that a double-sided triangle's edge is no boundary. A closed
        // sheet folded onto itself along an edge (a zero-thickness pillow whose front and back
        // came to share it) holds an even number of its own triangles there, as on every
        // other edge: not torn.
        let mut own: Vec<(u32, usize)> = Vec::new();
        for run in &runs {
            own.clear();
            own.extend(run.iter().map(|e| (sheet[e.2 as usize], self.weight(e.2))));
            own.sort_unstable();
            let total: usize = own.iter().map(|o| o.1).sum();
            for same in own.chunk_by(|a, b| a.0 == b.0) {
                let s = same[0].0 as usize;
                let mine: usize = same.iter().map(|o| o.1).sum();
                torn[s] |= (mine > 2 && mine % 2 == 1) || total == 1;
                open[s] |= mine == 1 && total >= 3;
                touches[s] |= total >= 3;
            }
        }
        let bubble = |f: u32| {
            let s = sheet[f as usize] as usize;
            touches[s] && !torn[s] && (!open[s] || rises[s])
        };
        // Clusters: bubbles joined across the non-manifold edges they share.
        let mut cluster: Vec<u32> = (0..n as u32).collect();
        for run in runs.iter().filter(|r| r.len() >= 3) {
            let mut first = None;
            for e in run.iter().filter(|e| bubble(e.2)) {
                let s = sheet[e.2 as usize];
                match first {
                    None => first = Some(s),
                    Some(a) => join(&mut cluster, a, s),
                }
            }
        }
        // Per cluster: the largest other sheet on its non-manifold edges (largest area, the
        // first on ties: `larger`).
        let larger = |a: u32, b: u32| {
            area[a as usize]
                .total_cmp(&area[b as usize])
                .then(b.cmp(&a))
                .is_gt()
        };
        let mut anchor: Vec<Option<u32>> = vec![None; n];
        for run in runs.iter().filter(|r| r.len() >= 3) {
            if let Some(e) = run.iter().find(|e| bubble(e.2)) {
                let c = root(&mut cluster, sheet[e.2 as usize]) as usize;
                for e in run.iter().filter(|e| !bubble(e.2)) {
                    let s = sheet[e.2 as usize];
                    if anchor[c].is_none_or(|a| larger(s, a)) {
                        anchor[c] = Some(s);
                    }
                }
            }
        }
        // The bubbles of each cluster, and their triangles, in triangle order.
        let (mut index, mut at) = (vec![u32::MAX; n], vec![u32::MAX; n]);
        let mut members: Vec<(u32, Vec<Sheet>)> = Vec::new();
        for f in (0..n as u32).filter(|&f| self.tris[f as usize][0] != DEAD && bubble(f)) {
            let s = sheet[f as usize];
            let c = root(&mut cluster, s);
            if index[c as usize] == u32::MAX {
                index[c as usize] = members.len() as u32;
                members.push((c, Vec::new()));
            }
            let sheets = &mut members[index[c as usize] as usize].1;
            if at[s as usize] == u32::MAX {
                at[s as usize] = sheets.len() as u32;
                sheets.push((s, Vec::new()));
            }
            sheets[at[s as usize] as usize].1.push(f);
        }
        let mut out = Vec::new();
        for (c, mut sheets) in members {
            // The largest sheet of the cluster and the sheets it hangs on stays (largest area,
            // the first on ties): when it is a bubble, it is the surface the others hang on, as
            // pruning keeps the largest component.
            let mut largest = 0;
            for i in 1..sheets.len() {
                if larger(sheets[i].0, sheets[largest].0) {
                    largest = i;
                }
            }
            if anchor[c as usize].is_none_or(|a| larger(sheets[largest].0, a)) {
                sheets.remove(largest);
            }
            if sheets.is_empty() {
                continue;
            }
            let count = sheets.len();
            let mut faces: Vec<u32> = sheets.into_iter().flat_map(|(_, f)| f).collect();
            faces.sort_unstable();
            let triangles = faces.iter().map(|&f| self.weight(f)).sum();
            out.push(Cluster {
                faces,
                triangles,
                sheets: count,
            });
        }
        out.retain(|c| self.opens_no_hole(&c.faces));
        out
    }

    /// Whether removing `faces` (ascending) leaves no edge of theirs with exactly one output
    /// triangle: a triangle that stays counts with its twins ([`crate::twins`]), so that a
    /// back-to-back pair left on an edge (two triangles of the output there) opens no hole.
    fn opens_no_hole(&self, faces: &[u32]) -> bool {
        let gone = |f: u32| faces.binary_search(&f).is_ok();
        faces.iter().all(|&f| {
            let t = self.tris[f as usize];
            (0..3).all(|k| {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let left: usize = self
                    .faces(a)
                    .iter()
                    .filter(|&&g| !gone(g) && self.tris[g as usize].contains(&b))
                    .map(|&g| self.weight(g))
                    .sum();
                left != 1
            })
        })
    }

    /// The width of removing `faces` (ascending), squared, in diagonals² (see the module doc);
    /// any value above `bound_sq` once it is known to exceed it.
    fn removal_width_sq(&self, faces: &[u32], bound_sq: f64) -> f64 {
        let gone = |f: u32| faces.binary_search(&f).is_ok();
        let mut vertices: Vec<u32> = faces.iter().flat_map(|&f| self.tris[f as usize]).collect();
        vertices.sort_unstable();
        vertices.dedup();
        let mut stays: Vec<u32> = vertices
            .iter()
            .flat_map(|&v| self.faces(v).iter().copied())
            .filter(|&g| !gone(g))
            .collect();
        stays.sort_unstable();
        stays.dedup();
        let stays: Vec<[DVec3; 3]> = stays
            .iter()
            .map(|&g| self.tris[g as usize].map(|x| self.pos[x as usize]))
            .collect();
        let mut samples: Vec<DVec3> = vertices
            .iter()
            .filter(|&&v| self.faces(v).iter().all(|&g| gone(g)))
            .map(|&v| self.pos[v as usize])
            .collect();
        for &f in faces {
            let [a, b, c] = self.tris[f as usize].map(|x| self.pos[x as usize]);
            samples.extend([
                (a + b + c) / 3.0,
                (a + b) * 0.5,
                (b + c) * 0.5,
                (c + a) * 0.5,
            ]);
        }
        let mut width_sq: f64 = 0.0;
        for p in samples {
            let mut nearest = f64::INFINITY;
            for &[a, b, c] in &stays {
                nearest = nearest.min((closest_on_triangle(p, &[a, b, c]).0 - p).length_squared());
                // This sample cannot raise the width any more.
                if nearest <= width_sq {
                    break;
                }
            }
            width_sq = width_sq.max(nearest);
            if width_sq > bound_sq {
                break;
            }
        }
        width_sq
    }

    /// The triangles (output triangles, twins included) of the clusters of bubbles whose width
    /// is at most `bound_sq`, whatever the target: what a run needs above its target for all of
    /// them to go.
    pub(crate) fn bubble_triangles(&self, bound_sq: f64) -> usize {
        self.bubble_clusters()
            .iter()
            .filter(|c| self.removal_width_sq(&c.faces, bound_sq) <= bound_sq)
            .map(|c| c.triangles)
            .sum()
    }

    /// Removes the clusters of bubbles whose width is at most `bound_sq` (squared, in
    /// diagonals²), each as long as it leaves at least the target, in rounds until none goes
    /// (a removal can join sheets into new bubbles); records each cluster as one entry
    /// ([`crate::Collapse::bubble`]) and classifies the vertices it touched again. Returns the
    /// triangles removed.
    pub(crate) fn remove_bubbles(&mut self, bound_sq: f64) -> usize {
        let from = self.live;
        loop {
            let before = self.live;
            for cluster in self.bubble_clusters() {
                if self.live < self.target + cluster.triangles {
                    continue;
                }
                let width_sq = self.removal_width_sq(&cluster.faces, bound_sq);
                if width_sq > bound_sq {
                    continue;
                }
                self.remove_cluster(&cluster, width_sq);
            }
            if self.live == before {
                break;
            }
        }
        from - self.live
    }

    /// Takes the plane of live triangle `f` back out of its vertices' quadrics, when it is the
    /// plane [`State::init_quadrics`] put there: `f` is over its input positions, none of which
    /// moved, and the importance does not scale the quadrics ([`crate::GuidanceForm::Quadric`]).
    /// Otherwise the plane stays, as a collapse's vertices keep the planes of the triangles it
    /// retires.
    fn forget_plane(&mut self, f: u32) {
        if self.guidance == crate::GuidanceForm::Quadric && self.lambda > 0.0 {
            return;
        }
        let t = self.tris[f as usize];
        let input = self.mesh.triangles()[f as usize];
        let unmoved = |v: u32| {
            let p = self.mesh.positions()[v as usize].as_dvec3();
            (p - self.origin) / self.diagonal == self.pos[v as usize]
        };
        if !t.iter().all(|v| input.contains(v) && unmoved(*v)) {
            return;
        }
        let [a, b, c] = t.map(|x| self.pos[x as usize]);
        let n = cross(a, b, c);
        let len = n.length();
        if len <= 0.0 {
            return;
        }
        let unit = n / len;
        let plane = Quadric::from_plane(unit, -unit.dot(a), triangle_weight(0.5 * len));
        for v in t {
            self.quadric[v as usize].add(&plane.scaled(-1.0));
        }
    }

    /// Takes the planes of non-manifold curves ([`State::curve_part`]) out of the quadric of
    /// vertex `v` when no edge of three or more triangles is left at it: it is on no curve any
    /// more, and they would hold it as a border holds its outline.
    fn forget_curves_at(&mut self, v: u32) {
        if self.curve_part.is_empty() || self.curve_part[v as usize] == Quadric::default() {
            return;
        }
        let on_curve = self.faces(v).iter().any(|&f| {
            let t = self.tris[f as usize];
            t.iter().any(|&x| x != v && self.edge_faces(v, x).0 > 2)
        });
        if !on_curve {
            let c = std::mem::take(&mut self.curve_part[v as usize]);
            self.quadric[v as usize].add(&c.scaled(-1.0));
        }
    }

    /// Removes `cluster` (of width `width_sq`, see [`State::removal_width_sq`]).
    fn remove_cluster(&mut self, cluster: &Cluster, width_sq: f64) {
        let mut vertices: Vec<u32> = cluster
            .faces
            .iter()
            .flat_map(|&f| self.tris[f as usize])
            .collect();
        vertices.sort_unstable();
        vertices.dedup();
        for &f in &cluster.faces {
            self.forget_plane(f);
            for v in self.tris[f as usize] {
                self.lists.remove(v, f);
            }
            self.live -= self.weight(f);
            self.live_twins -= self.weight(f) - 1;
            self.tris[f as usize] = [DEAD; 3];
        }
        // The input triangles that go: each removed triangle and its twins.
        let mut input: Vec<u32> = cluster.faces.clone();
        input.extend(
            self.twins
                .twins
                .iter()
                .filter(|tw| cluster.faces.binary_search(&tw.primary).is_ok())
                .map(|tw| tw.face),
        );
        input.sort_unstable();
        let anchor = vertices[0];
        self.record.push_bubble(
            &input,
            anchor,
            self.out_pos[anchor as usize],
            self.live,
            width_sq.sqrt() as f32,
        );
        self.largest_error_sq = self.largest_error_sq.max(width_sq);
        self.bubbles.sheets += cluster.sheets;
        self.bubbles.triangles += cluster.triangles;
        let (mut around, mut parent, mut classes) = (Vec::new(), Vec::new(), Vec::new());
        for v in vertices {
            if self.faces(v).is_empty() {
                self.dead[v as usize] = true;
                continue;
            }
            self.forget_curves_at(v);
            if self.kind[v as usize] == VertexKind::Locked {
                continue;
            }
            let mut new = self.classify(v, &mut around, &mut parent, &mut classes).0;
            if matches!(new, VertexKind::Border | VertexKind::Rim) {
                if self.lock_border {
                    new = VertexKind::Locked;
                } else {
                    self.has_border = true;
                }
            }
            self.kind[v as usize] = new;
        }
    }
}
