//! Set-up of the shared state: vertex kinds, vertex quadrics and wedge attribute quadrics, each
//! computed per vertex (or per triangle) independently and in parallel where it pays, so the
//! result does not depend on the thread count.

use glam::DVec3;
use rayon::prelude::*;

use crate::adjacency::{slot, DEAD};
use crate::attributes::Layout;
use crate::kinds::VertexKind;
use crate::quadric::{
    add_attribute_plane, attribute_gradients, attribute_stride, boundary_edge_weight,
    triangle_weight, Quadric,
};
use crate::state::{AttributeState, State};
use crate::validity::cross;
use crate::{GuidanceForm, SimplifyOptions};

impl State<'_> {
    /// Every vertex's quadric (in parallel, see [`State::vertex_quadric`]), scaled by
    /// `1 + λ·w` under [`GuidanceForm::Quadric`].
    /// The planes of non-manifold curves are also kept apart ([`State::curve_part`], only when
    /// there are any), so that they can leave a vertex that is on no curve any more. A vertex
    /// on an edge of three or more triangles is a curve or complex one: without either kind,
    /// no curve part is made at all.
    pub(crate) fn init_quadrics(&mut self, boundary_weight: f64) {
        let scale = |v: u32| {
            if self.guidance == GuidanceForm::Quadric && self.lambda > 0.0 {
                1.0 + self.lambda * self.importance[v as usize] as f64
            } else {
                1.0
            }
        };
        let may_curve = self
            .kind
            .iter()
            .any(|k| matches!(k, VertexKind::Complex | VertexKind::Curve));
        if !may_curve {
            self.quadric = (0..self.pos.len() as u32)
                .into_par_iter()
                .map(|v| self.vertex_quadric(v, boundary_weight).0.scaled(scale(v)))
                .collect();
            self.curve_part = Vec::new();
            return;
        }
        let (quadric, curve): (Vec<Quadric>, Vec<Option<Quadric>>) = (0..self.pos.len() as u32)
            .into_par_iter()
            .map(|v| {
                let (q, c) = self.vertex_quadric(v, boundary_weight);
                (q.scaled(scale(v)), c.map(|c| c.scaled(scale(v))))
            })
            .unzip();
        self.quadric = quadric;
        self.curve_part = if curve.iter().any(Option::is_some) {
            curve.into_iter().map(Option::unwrap_or_default).collect()
        } else {
            Vec::new()
        };
    }

    /// Vertex `v`'s initial quadric: the planes of its triangles (weighted by
    /// [`triangle_weight`]) and the perpendicular planes of its boundary edges and of its
    /// edges of three or more triangles (one per triangle on such an edge). The sum runs over
    /// the triangles in order and, within one, over its plane then its edges, whatever the thread
    /// count.
    /// With it, the planes of its edges of three or more triangles alone, when it has any.
    fn vertex_quadric(&self, v: u32, boundary_weight: f64) -> (Quadric, Option<Quadric>) {
        let mut sum = Quadric::default();
        let mut curve: Option<Quadric> = None;
        for &f in self.faces(v) {
            let t = self.tris[f as usize];
            let [a, b, c] = t.map(|x| self.pos[x as usize]);
            let n = cross(a, b, c);
            let len = n.length();
            if len <= 0.0 {
                continue;
            }
            let unit = n / len;
            sum.add(&Quadric::from_plane(
                unit,
                -unit.dot(a),
                triangle_weight(0.5 * len),
            ));
            // Manifold and seam vertices have closed fans: no boundary edge to look for.
            let interior = matches!(
                self.kind[v as usize],
                VertexKind::Manifold | VertexKind::Seam | VertexKind::Crossing
            );
            if boundary_weight <= 0.0 || interior {
                continue;
            }
            // A boundary edge's plane keeps the border on its outline; an edge of three or
            // more triangles gets one per triangle on it, which keeps a non-manifold curve on
            // its line as its vertices move along it.
            for k in 0..3 {
                let (u, w) = (t[k], t[(k + 1) % 3]);
                let count = self.edge_faces(u, w).0;
                if (u != v && w != v) || count == 2 {
                    continue;
                }
                let (pu, pw) = (self.pos[u as usize], self.pos[w as usize]);
                let edge = pw - pu;
                let m = edge.cross(unit).normalize_or_zero();
                if m == DVec3::ZERO {
                    continue;
                }
                let plane = Quadric::from_plane(
                    m,
                    -m.dot(pu),
                    boundary_weight * boundary_edge_weight(edge.length()),
                );
                sum.add(&plane);
                if count > 2 {
                    curve.get_or_insert_with(Quadric::default).add(&plane);
                }
            }
        }
        (sum, curve)
    }

    pub(crate) fn classify_all(&mut self, o: &SimplifyOptions) {
        self.kind = (0..self.pos.len() as u32)
            .into_par_iter()
            .map_init(
                || (Vec::new(), Vec::new(), Vec::new()),
                |(around, parent, classes), v| {
                    let (k, _) = self.classify(v, around, parent, classes);
                    // Complex vertices on a boundary need no lock: they never move anyway.
                    if o.lock_border && matches!(k, VertexKind::Border | VertexKind::Rim) {
                        VertexKind::Locked
                    } else {
                        k
                    }
                },
            )
            .collect();
        for &v in &o.locked_vertices {
            self.kind[v as usize] = VertexKind::Locked;
        }
        self.has_border = self
            .kind
            .iter()
            .any(|k| matches!(k, VertexKind::Border | VertexKind::Rim));
    }

    /// Position `v`'s kind on the current mesh, and whether a complex kind comes from its
    /// topology (several fans, non-manifold edges, inconsistent orientation) rather than from
    /// seams.
    pub(crate) fn classify(
        &self,
        v: u32,
        around: &mut Vec<(u32, u32, bool)>,
        parent: &mut Vec<u32>,
        classes: &mut Vec<(u32, u32)>,
    ) -> (VertexKind, bool) {
        let faces = self.faces(v);
        if faces.is_empty() {
            return (VertexKind::Complex, true);
        }
        // For each incident triangle, its two edges at v: (other vertex, local face, v → other?).
        around.clear();
        for (i, &f) in faces.iter().enumerate() {
            let t = self.tris[f as usize];
            let s = slot(&t, v);
            around.push((t[(s + 1) % 3], i as u32, true));
            around.push((t[(s + 2) % 3], i as u32, false));
        }
        around.sort_unstable();
        parent.clear();
        parent.extend(0..faces.len() as u32);
        fn root(p: &mut [u32], mut x: u32) -> u32 {
            while p[x as usize] != x {
                x = p[x as usize];
            }
            x
        }
        let (mut border_edges, mut seam_edges, mut misoriented) = (0, 0, false);
        // The first entries of the runs of `around` on edges of three or more triangles.
        let mut curve_edges = [usize::MAX; 3];
        let mut curve_count = 0;
        let mut i = 0;
        while i < around.len() {
            let mut j = i + 1;
            while j < around.len() && around[j].0 == around[i].0 {
                j += 1;
            }
            match j - i {
                1 => border_edges += 1,
                2 => {
                    let (f1, f2) = (around[i].1, around[i + 1].1);
                    // Consistent orientation: one triangle runs v → x, the other x → v.
                    misoriented |= around[i].2 == around[i + 1].2;
                    let (r1, r2) = (root(parent, f1), root(parent, f2));
                    parent[r1.max(r2) as usize] = r1.min(r2);
                    if self.class(faces[f1 as usize], v) != self.class(faces[f2 as usize], v) {
                        seam_edges += 1;
                    }
                }
                _ => {
                    if curve_count < curve_edges.len() {
                        curve_edges[curve_count] = i;
                    }
                    curve_count += 1;
                }
            }
            i = j;
        }
        let fans = (0..faces.len() as u32)
            .filter(|&x| root(parent, x) == x)
            .count();
        if misoriented || curve_count > 0 || fans != 1 {
            let curve = curve_count == 2
                && border_edges == 0
                && !misoriented
                && Self::fans_span_curve(around, parent, curve_edges[0], curve_edges[1], fans)
                && self.one_class_per_fan(v, faces, parent);
            return if curve {
                (VertexKind::Curve, false)
            } else {
                (VertexKind::Complex, true)
            };
        }
        classes.clear();
        classes.extend(faces.iter().map(|&f| self.class(f, v)));
        classes.sort_unstable();
        classes.dedup();
        let kind = match (border_edges, classes.len(), seam_edges) {
            (0, 1, _) => VertexKind::Manifold,
            (0, _, _) if self.permissive => VertexKind::Crossing,
            (2, 1, _) => VertexKind::Border,
            (2, _, _) if self.rims => VertexKind::Rim,
            (0, 2, 2) => VertexKind::Seam,
            _ => VertexKind::Complex,
        };
        (kind, kind == VertexKind::Complex && classes.len() == 1)
    }

    /// Whether every one of a vertex's `fans` (the roots of `parent` over its local triangles)
    /// holds exactly one triangle of each of its two non-manifold edges, whose runs start at
    /// `a` and `b` in `around` (see [`State::classify`]): each sheet at the vertex is a
    /// half-disc from one edge of the curve to the other.
    fn fans_span_curve(
        around: &[(u32, u32, bool)],
        parent: &mut [u32],
        a: usize,
        b: usize,
        fans: usize,
    ) -> bool {
        fn root(p: &[u32], mut x: u32) -> u32 {
            while p[x as usize] != x {
                x = p[x as usize];
            }
            x
        }
        let run = |start: usize| {
            around[start..]
                .iter()
                .take_while(move |e| e.0 == around[start].0)
        };
        if run(a).count() != fans || run(b).count() != fans {
            return false;
        }
        // Each fan's root once along the first edge and once along the second.
        let roots = |start: usize| {
            let mut r: Vec<u32> = run(start).map(|e| root(parent, e.1)).collect();
            r.sort_unstable();
            r.dedup();
            r.len()
        };
        roots(a) == fans && roots(b) == fans
    }

    /// Whether every fan of `v` (the roots of `parent` over its local triangles `faces`) has
    /// one class (one wedge, one material): a curve vertex has one wedge per sheet at most,
    /// each sheet's moving with it (the sheets' wedges may differ, as the normals of sheets
    /// meeting at an angle do).
    fn one_class_per_fan(&self, v: u32, faces: &[u32], parent: &[u32]) -> bool {
        fn root(p: &[u32], mut x: u32) -> u32 {
            while p[x as usize] != x {
                x = p[x as usize];
            }
            x
        }
        (0..faces.len()).all(|i| {
            let r = root(parent, i as u32) as usize;
            self.class(faces[i], v) == self.class(faces[r], v)
        })
    }

    pub(crate) fn init_attributes(&mut self, o: &SimplifyOptions) {
        let attributes = self.mesh.attributes();
        let layout = Layout::of(attributes);
        let channels = layout.channels();
        let stride = attribute_stride(channels);
        let weights = layout.weights(&o.attribute_weights);
        let mut quadrics = vec![0.0; stride * self.mesh.wedge_count()];
        let mut values = vec![0.0; 3 * channels];
        let (mut g, mut d) = (vec![DVec3::ZERO; channels], vec![0.0; channels]);
        for f in 0..self.tris.len() {
            let t = self.tris[f];
            if t[0] == DEAD {
                continue;
            }
            let p = t.map(|v| self.pos[v as usize]);
            let area = 0.5 * cross(p[0], p[1], p[2]).length();
            let c = self.corners[f];
            for k in 0..3 {
                layout.gather(
                    attributes,
                    c[k] as usize,
                    &mut values[k * channels..(k + 1) * channels],
                );
            }
            let (s0, rest) = values.split_at(channels);
            let (s1, s2) = rest.split_at(channels);
            if area <= 0.0 || !attribute_gradients(p, [s0, s1, s2], &mut g, &mut d) {
                continue;
            }
            for &w in &c {
                let q = &mut quadrics[w as usize * stride..(w as usize + 1) * stride];
                add_attribute_plane(q, triangle_weight(area), &g, &d, &weights);
            }
        }
        self.attr_buf = vec![0.0; stride];
        self.attr = Some(AttributeState {
            layout,
            channels,
            stride,
            weights,
            quadrics,
            out: attributes.clone(),
        });
    }
}
