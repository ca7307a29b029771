//! The collapse engine: state, candidate evaluation, validity checks and the main loop.
//!
//! Positions are moved to the unit-diagonal frame `(p − min) / diagonal` in f64, so that
//! every error is already relative to the bounding-box diagonal and every tolerance below is
//! scale-free. Output positions are kept separately in f32 and only rewritten for vertices that
//! move, so untouched vertices come out bit for bit.
//!
//! Each position keeps the list of its live triangles (a slice of one shared array; a collapse
//! appends the merged list at the end, and the array is compacted when it has doubled).

use curvlod_mesh::{Attributes, Mesh, Vec3};
use glam::DVec3;
use rayon::prelude::*;

use crate::attributes::{assemble, Layout};
use crate::kinds::{EdgeKind, VertexKind, CAN_COLLAPSE, REQUIRED_EDGE};
use crate::quadric::{
    add_attribute_plane, attribute_gradients, attribute_stride, boundary_edge_weight,
    optimal_attributes, reduced_attribute_quadric, triangle_weight, Quadric,
};
use crate::queue::{cost_bits, VertexHeap};
use crate::record::CollapseRecord;
use crate::{
    target_triangles, DecimateError, Progress, Simplified, SimplifyOptions, SimplifyReport,
    StopReason,
};

/// Marks a removed triangle.
const DEAD: u32 = u32::MAX;

/// The cached key of an edge that is not in the queue: no collapse of it is allowed, or it was
/// refused and waits for one of its vertices to change. Above every [`cost_bits`] value.
const NO_EDGE: u32 = u32::MAX;

/// An optimal position farther than this many edge lengths from the edge's midpoint is not
/// trusted: a nearly singular but accepted system can still put the minimizer far out along a
/// weak direction, where it would spike the surface. Two edge lengths still let a collapse
/// reach the apex of a cone or the corner of a box from a nearby edge.
const MAX_PLACEMENT_REACH: f64 = 2.0;

/// Every collapse costs at least as much as if the merged vertex sat `√TIE_BREAK` (3e-5) edge
/// lengths off all of its planes: `TIE_BREAK · weight · edge²` is added to the quadric cost. It
/// decides between collapses that cost nothing — on a flat region every one does — in favour of
/// the shorter edge. With exact ties broken by vertex index instead, a flat region collapses
/// into a star around one vertex: the built-in blob's flat bottom grew a vertex of valence 57,
/// every collapse into it re-costed all its edges and failed the flip checks of its slivers
/// (85 815 refusals for 9 216 collapses, 0.21 s at ratio 0.1); with this term 0.04 s, slivers
/// 2.3 % → 1.1 %. 1e-6 (a thousandth of an edge) cut slivers further but moved curved
/// regions' order enough to change the peers check; 1e-9 sits, for an edge of 1/300 of the
/// diagonal, 100× above the rounding of a quadric's value (~1e-16 of its weight) and far below
/// real errors.
const TIE_BREAK: f64 = 1e-9;

/// A triangle quality (see [`quality`]) below this counts as zero area: an aspect ratio of about
/// a million, which no collapse may create (it may keep one the input already had).
const DEGENERATE_QUALITY: f64 = 1e-6;

/// After a pass runs out of candidates short of the target, another pass re-tries every edge:
/// an edge refused by a validity check is only re-queued when one of its two vertices changes,
/// yet a change next to it can make it valid. Passes stop as soon as one makes no progress;
/// this cap bounds the work on meshes that give up only a few collapses per pass.
const MAX_PASSES: usize = 4;

/// How often (in collapses) the progress callback is called.
const PROGRESS_EVERY: usize = 4096;

/// Where a collapse puts the kept vertex.
#[derive(Clone, Copy, Debug, PartialEq)]
enum At {
    Keep,
    Remove,
    New,
}

/// A candidate collapse `remove → keep`.
#[derive(Clone, Copy, Debug)]
struct Plan {
    remove: u32,
    keep: u32,
    p: DVec3,
    at: At,
    /// The queue key: quadric cost, curvature-weighted.
    priority: f64,
    /// Geometric mean squared distance to the merged planes, in diagonals².
    error_sq: f64,
    /// `(removed wedge, kept wedge)` pairs along the edge.
    pairs: [[u32; 2]; 2],
    npairs: usize,
}

/// Per-wedge attribute state.
struct AttributeState {
    layout: Layout,
    channels: usize,
    stride: usize,
    weights: Vec<f64>,
    quadrics: Vec<f64>,
    /// The output attributes, updated as wedges change.
    out: Attributes,
}

/// Why candidates were refused in the current pass.
#[derive(Default)]
struct Refusals {
    error: usize,
    overshoot: usize,
    invalid: usize,
}

/// Why one candidate was refused.
enum Refusal {
    /// Its error exceeds the bound.
    Error,
    /// It would remove more triangles than are left above the target.
    Overshoot,
    /// Topology, geometry or attributes forbid it.
    Invalid,
}

struct Engine<'m> {
    mesh: &'m Mesh,
    pos: Vec<DVec3>,
    out_pos: Vec<Vec3>,
    origin: DVec3,
    diagonal: f64,
    quadric: Vec<Quadric>,
    kind: Vec<VertexKind>,
    importance: Vec<f32>,
    lambda: f64,
    dead: Vec<bool>,
    tris: Vec<[u32; 3]>,
    /// Per-triangle wedges; empty when attributes are ignored (wedges are positions).
    corners: Vec<[u32; 3]>,
    materials: &'m [u32],
    fstart: Vec<u32>,
    fcount: Vec<u32>,
    frefs: Vec<u32>,
    frefs_sweep: usize,
    attr: Option<AttributeState>,
    live: usize,
    target: usize,
    max_error_sq: f64,
    cos_max_turn: f64,
    min_quality: f64,
    record: CollapseRecord,
    queue: VertexHeap,
    /// The cached queue key of every triangle's edges (slot `s` is the edge from corner `s` to
    /// corner `s + 1`), or [`NO_EDGE`]: an edge's key is written into every triangle on it.
    edge_key: Vec<[u32; 3]>,
    largest_error_sq: f64,
    collapses: usize,
    refusals: Refusals,
    scratch: Scratch,
    /// Room for one summed wedge attribute quadric, for [`Engine::evaluate`].
    attr_buf: Vec<f64>,
    /// Whether any vertex is a movable border vertex (else no collapse removes one triangle).
    has_border: bool,
}

/// Reused buffers.
#[derive(Default)]
struct Scratch {
    /// Per position: equal to `stamp` when marked in the current check.
    mark: Vec<u32>,
    stamp: u32,
    /// Every triangle edge at a vertex, see [`Engine::fan_edges`].
    around: Vec<(u32, u32, u8)>,
    faces_r: Vec<u32>,
    faces_k: Vec<u32>,
    nbr_r: Vec<u32>,
    nbr_k: Vec<u32>,
    values: Vec<f64>,
    values_f32: Vec<f32>,
}

/// Runs a simplification with queue `Q`.
pub(crate) fn run(
    mesh: &Mesh,
    options: &SimplifyOptions,
    progress: &mut dyn FnMut(Progress),
) -> Result<Simplified, DecimateError> {
    let mut engine = Engine::new(mesh, options);
    engine.simplify(progress);
    engine.finish()
}

fn cross(a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    (b - a).cross(c - a)
}

/// `q = 2√3·|cross| / Σ edge² = 4√3·area / Σ edge²`: 1 for an equilateral triangle, 0 for a
/// degenerate one.
fn quality(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let s = (b - a).length_squared() + (c - b).length_squared() + (a - c).length_squared();
    if s > 0.0 {
        2.0 * 3f64.sqrt() * cross(a, b, c).length() / s
    } else {
        0.0
    }
}

/// The queue key of a candidate collapse: its cost's bits, or [`NO_EDGE`] when there is none.
fn key_of(plan: Option<&Plan>) -> u32 {
    plan.map_or(NO_EDGE, |plan| cost_bits(plan.priority as f32))
}

/// The first two triangles of a run of [`Engine::fan_edges`] (one edge's triangles), as
/// [`Engine::edge_faces`] gives them.
fn run_faces(run: &[(u32, u32, u8)]) -> [u32; 2] {
    [run[0].1, run.get(1).map_or(DEAD, |e| e.1)]
}

fn slot(t: &[u32; 3], v: u32) -> usize {
    (t[1] == v) as usize + 2 * (t[2] == v) as usize
}

impl<'m> Engine<'m> {
    fn new(mesh: &'m Mesh, o: &SimplifyOptions) -> Self {
        let n = mesh.vertex_count();
        let (origin, diagonal) = match mesh.bounding_box() {
            Some(b) if b.diagonal() > 0.0 && b.diagonal().is_finite() => {
                (b.min.as_dvec3(), b.size().as_dvec3().length())
            }
            Some(b) => (b.min.as_dvec3(), 1.0),
            None => (DVec3::ZERO, 1.0),
        };
        let pos: Vec<DVec3> = mesh
            .positions()
            .iter()
            .map(|p| (p.as_dvec3() - origin) / diagonal)
            .collect();
        let mut tris = mesh.triangles().to_vec();
        let mut live = 0;
        for t in &mut tris {
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                *t = [DEAD; 3];
            } else {
                live += 1;
            }
        }
        let use_attributes = o.attributes && !mesh.attributes().is_empty();
        let corners = if use_attributes {
            mesh.corners().to_vec()
        } else {
            Vec::new()
        };
        let mut fcount = vec![0u32; n];
        for t in tris.iter().filter(|t| t[0] != DEAD) {
            for &v in t {
                fcount[v as usize] += 1;
            }
        }
        let mut fstart = vec![0u32; n];
        let mut acc = 0;
        for v in 0..n {
            fstart[v] = acc;
            acc += fcount[v];
        }
        let mut frefs = vec![0u32; acc as usize];
        let mut fill = fstart.clone();
        for (f, t) in tris.iter().enumerate().filter(|(_, t)| t[0] != DEAD) {
            for &v in t {
                frefs[fill[v as usize] as usize] = f as u32;
                fill[v as usize] += 1;
            }
        }
        let target = target_triangles(o.target, mesh.triangle_count());
        let mut engine = Engine {
            mesh,
            out_pos: mesh.positions().to_vec(),
            origin,
            diagonal,
            // Both are filled in parallel below.
            quadric: Vec::new(),
            kind: Vec::new(),
            importance: if o.curvature_weight > 0.0 {
                o.importance.clone()
            } else {
                Vec::new()
            },
            lambda: o.curvature_weight as f64,
            dead: vec![false; n],
            tris,
            corners,
            materials: mesh.materials(),
            fstart,
            fcount,
            frefs_sweep: 2 * frefs.len() + 1024,
            frefs,
            attr: None,
            live,
            target,
            max_error_sq: o
                .max_error
                .map_or(f64::INFINITY, |e| (e as f64) * (e as f64)),
            cos_max_turn: (o.max_normal_change_degrees as f64).to_radians().cos(),
            min_quality: o.min_quality as f64,
            record: CollapseRecord::default(),
            queue: VertexHeap::new(n),
            edge_key: vec![[NO_EDGE; 3]; mesh.triangle_count()],
            largest_error_sq: 0.0,
            collapses: 0,
            refusals: Refusals::default(),
            scratch: Scratch {
                mark: vec![0; n],
                ..Scratch::default()
            },
            attr_buf: Vec::new(),
            has_border: false,
            pos,
        };
        engine.classify_all(o);
        engine.init_quadrics(o.boundary_weight as f64);
        if use_attributes {
            engine.init_attributes(o);
        }
        let channels = engine.attr.as_ref().map_or(0, |a| a.channels);
        engine.record = CollapseRecord::new(mesh.triangle_count(), use_attributes, channels);
        engine
    }

    fn faces(&self, v: u32) -> &[u32] {
        let s = self.fstart[v as usize] as usize;
        &self.frefs[s..s + self.fcount[v as usize] as usize]
    }

    fn wedge(&self, f: u32, s: usize) -> u32 {
        if self.corners.is_empty() {
            self.tris[f as usize][s]
        } else {
            self.corners[f as usize][s]
        }
    }

    /// A corner's class: its wedge and its triangle's material. Two classes meeting at an edge
    /// make a seam.
    fn class(&self, f: u32, v: u32) -> (u32, u32) {
        let s = slot(&self.tris[f as usize], v);
        let m = self.materials.get(f as usize).copied().unwrap_or(0);
        (self.wedge(f, s), m)
    }

    /// The number of live triangles on edge `(a, b)` and the two smallest of them, in order.
    fn edge_faces(&self, a: u32, b: u32) -> (usize, [u32; 2]) {
        let (x, y) = if self.fcount[a as usize] <= self.fcount[b as usize] {
            (a, b)
        } else {
            (b, a)
        };
        let mut out = [DEAD; 2];
        let mut count = 0;
        for &f in self.faces(x) {
            if self.tris[f as usize].contains(&y) {
                if f < out[0] {
                    out = [f, out[0]];
                } else if f < out[1] {
                    out[1] = f;
                }
                count += 1;
            }
        }
        (count, out)
    }

    /// Every vertex's quadric (in parallel, see [`Engine::vertex_quadric`]).
    fn init_quadrics(&mut self, boundary_weight: f64) {
        self.quadric = (0..self.pos.len() as u32)
            .into_par_iter()
            .map(|v| self.vertex_quadric(v, boundary_weight))
            .collect();
    }

    /// Vertex `v`'s initial quadric: the planes of its triangles (weighted by
    /// [`triangle_weight`]) and the perpendicular planes of its boundary edges. The sum runs over
    /// the triangles in order and, within one, over its plane then its edges, whatever the thread
    /// count.
    fn vertex_quadric(&self, v: u32, boundary_weight: f64) -> Quadric {
        let mut sum = Quadric::default();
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
                VertexKind::Manifold | VertexKind::Seam
            );
            if boundary_weight <= 0.0 || interior {
                continue;
            }
            for k in 0..3 {
                let (u, w) = (t[k], t[(k + 1) % 3]);
                if (u != v && w != v) || self.edge_faces(u, w).0 != 1 {
                    continue;
                }
                let (pu, pw) = (self.pos[u as usize], self.pos[w as usize]);
                let edge = pw - pu;
                let m = edge.cross(unit).normalize_or_zero();
                if m == DVec3::ZERO {
                    continue;
                }
                sum.add(&Quadric::from_plane(
                    m,
                    -m.dot(pu),
                    boundary_weight * boundary_edge_weight(edge.length()),
                ));
            }
        }
        sum
    }

    fn classify_all(&mut self, o: &SimplifyOptions) {
        self.kind = (0..self.pos.len() as u32)
            .into_par_iter()
            .map_init(
                || (Vec::new(), Vec::new(), Vec::new()),
                |(around, parent, classes), v| {
                    let k = self.classify(v, around, parent, classes);
                    // Complex vertices on a boundary need no lock: they never move anyway.
                    if o.lock_border && k == VertexKind::Border {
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
        self.has_border = self.kind.contains(&VertexKind::Border);
    }

    fn classify(
        &self,
        v: u32,
        around: &mut Vec<(u32, u32, bool)>,
        parent: &mut Vec<u32>,
        classes: &mut Vec<(u32, u32)>,
    ) -> VertexKind {
        let faces = self.faces(v);
        if faces.is_empty() {
            return VertexKind::Complex;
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
        let (mut border_edges, mut seam_edges, mut broken) = (0, 0, false);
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
                    broken |= around[i].2 == around[i + 1].2;
                    let (r1, r2) = (root(parent, f1), root(parent, f2));
                    parent[r1.max(r2) as usize] = r1.min(r2);
                    if self.class(faces[f1 as usize], v) != self.class(faces[f2 as usize], v) {
                        seam_edges += 1;
                    }
                }
                _ => broken = true,
            }
            i = j;
        }
        let fans = (0..faces.len() as u32)
            .filter(|&x| root(parent, x) == x)
            .count();
        if broken || fans != 1 {
            return VertexKind::Complex;
        }
        classes.clear();
        classes.extend(faces.iter().map(|&f| self.class(f, v)));
        classes.sort_unstable();
        classes.dedup();
        match (border_edges, classes.len(), seam_edges) {
            (0, 1, _) => VertexKind::Manifold,
            (2, 1, _) => VertexKind::Border,
            (0, 2, 2) => VertexKind::Seam,
            _ => VertexKind::Complex,
        }
    }

    fn init_attributes(&mut self, o: &SimplifyOptions) {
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
        self.scratch.values = vec![0.0; channels];
        self.scratch.values_f32 = vec![0.0; channels];
        self.attr = Some(AttributeState {
            layout,
            channels,
            stride,
            weights,
            quadrics,
            out: attributes.clone(),
        });
    }

    /// The best collapse of edge `(a, b)` allowed by the kind rules, or `None`.
    fn evaluate(&self, a: u32, b: u32, buf: &mut [f64]) -> Option<Plan> {
        let (count, ef) = self.edge_faces(a, b);
        self.evaluate_on(a, b, count, ef, buf)
    }

    /// [`Engine::evaluate`], given [`Engine::edge_faces`]`(a, b)`.
    fn evaluate_on(
        &self,
        a: u32,
        b: u32,
        count: usize,
        ef: [u32; 2],
        buf: &mut [f64],
    ) -> Option<Plan> {
        let (ka, kb) = (self.kind[a as usize].index(), self.kind[b as usize].index());
        let (mut ab, mut ba) = (CAN_COLLAPSE[ka][kb], CAN_COLLAPSE[kb][ka]);
        if !(ab || ba) {
            return None;
        }
        if count == 0 {
            return None;
        }
        let edge_allows = |mover: u32, kind: usize| match REQUIRED_EDGE[kind] {
            None => true,
            Some(EdgeKind::Boundary) => count == 1,
            Some(EdgeKind::Seam) => {
                count == 2 && self.class(ef[0], mover) != self.class(ef[1], mover)
            }
        };
        ab = ab && edge_allows(a, ka);
        ba = ba && edge_allows(b, kb);
        let (remove, keep) = match (ab, ba) {
            (true, true) => (a.max(b), a.min(b)),
            (true, false) => (a, b),
            (false, true) => (b, a),
            (false, false) => return None,
        };
        let geometric = self.quadric[a as usize].sum(&self.quadric[b as usize]);
        let mut full = geometric;
        let mut pairs = [[0u32; 2]; 2];
        let mut npairs = 0;
        if let Some(attr) = &self.attr {
            for &f in &ef[..count.min(2)] {
                let s = &self.tris[f as usize];
                let pair = [
                    self.corners[f as usize][slot(s, remove)],
                    self.corners[f as usize][slot(s, keep)],
                ];
                if npairs == 0 || pairs[0] != pair {
                    pairs[npairs] = pair;
                    npairs += 1;
                }
            }
            // A removed wedge must go to exactly one kept wedge.
            if npairs == 2 && pairs[0][0] == pairs[1][0] {
                return None;
            }
            let st = attr.stride;
            for &[wr, wk] in &pairs[..npairs] {
                let (qr, qk) = (
                    &attr.quadrics[wr as usize * st..(wr as usize + 1) * st],
                    &attr.quadrics[wk as usize * st..(wk as usize + 1) * st],
                );
                for i in 0..st {
                    buf[i] = qr[i] + qk[i];
                }
                full.add(&reduced_attribute_quadric(&buf[..st], &attr.weights));
            }
        }
        let (pk, pr) = (self.pos[keep as usize], self.pos[remove as usize]);
        let (p, at, cost) = if ab && ba {
            let mid = 0.5 * (pk + pr);
            let reach = MAX_PLACEMENT_REACH * MAX_PLACEMENT_REACH * (pk - pr).length_squared();
            match full.minimizer() {
                Some(p) if (p - mid).length_squared() <= reach => (p, At::New, full.eval(p)),
                _ => [(pk, At::Keep), (pr, At::Remove), (mid, At::New)]
                    .into_iter()
                    .fold(None, |best: Option<(DVec3, At, f64)>, (p, at)| {
                        let c = full.eval(p);
                        match best {
                            Some(b) if b.2 <= c => Some(b),
                            _ => Some((p, at, c)),
                        }
                    })?,
            }
        } else {
            (pk, At::Keep, full.eval(pk))
        };
        // Without attributes, `full` is `geometric` and `cost` its value at `p` already.
        let geometric_cost = if npairs == 0 { cost } else { geometric.eval(p) };
        let cost = cost + TIE_BREAK * geometric.weight() * (pk - pr).length_squared();
        let priority = if self.lambda > 0.0 {
            let w = self.importance[a as usize].max(self.importance[b as usize]) as f64;
            cost * (1.0 + self.lambda * w)
        } else {
            cost
        };
        let error_sq = if geometric.weight() > 0.0 {
            geometric_cost / geometric.weight()
        } else {
            0.0
        };
        priority.is_finite().then_some(Plan {
            remove,
            keep,
            p,
            at,
            priority,
            error_sq,
            pairs,
            npairs,
        })
    }

    /// Whether moving `v` of live triangle `f` to `p` keeps the triangle acceptable.
    fn face_ok(&self, f: u32, v: u32, p: DVec3) -> bool {
        let t = self.tris[f as usize];
        let old = t.map(|x| self.pos[x as usize]);
        let new = t.map(|x| if x == v { p } else { self.pos[x as usize] });
        let (n_old, n_new) = (cross(old[0], old[1], old[2]), cross(new[0], new[1], new[2]));
        let scale = (n_old.length_squared() * n_new.length_squared()).sqrt();
        if scale > 0.0 && n_old.dot(n_new) < self.cos_max_turn * scale {
            return false;
        }
        // `q_new >= min(q_old, floor)`: the old quality only matters below the floor.
        let floor = self.min_quality.max(DEGENERATE_QUALITY);
        let q_new = quality(new[0], new[1], new[2]);
        q_new >= floor || q_new >= quality(old[0], old[1], old[2])
    }

    /// Checks `plan` against the current mesh and performs it. False when refused.
    fn try_collapse(&mut self, plan: &Plan) -> bool {
        let mut s = std::mem::take(&mut self.scratch);
        let verdict = self.check(plan, &mut s);
        match verdict {
            Ok(()) => self.apply(plan, &mut s),
            Err(Refusal::Error) => self.refusals.error += 1,
            Err(Refusal::Overshoot) => self.refusals.overshoot += 1,
            Err(Refusal::Invalid) => self.refusals.invalid += 1,
        }
        self.scratch = s;
        verdict.is_ok()
    }

    fn check(&self, plan: &Plan, s: &mut Scratch) -> Result<(), Refusal> {
        let (r, k) = (plan.remove, plan.keep);
        s.faces_r.clear();
        s.faces_r.extend_from_slice(self.faces(r));
        s.faces_k.clear();
        s.faces_k.extend_from_slice(self.faces(k));
        let shared = s
            .faces_r
            .iter()
            .filter(|&&f| self.tris[f as usize].contains(&k))
            .count();
        if shared == 0 {
            return Err(Refusal::Invalid);
        }
        if self.live < self.target + shared {
            return Err(Refusal::Overshoot);
        }
        if plan.error_sq > self.max_error_sq {
            return Err(Refusal::Error);
        }
        // The last triangles of a component stay.
        if s.faces_r.len() + s.faces_k.len() == 2 * shared {
            return Err(Refusal::Invalid);
        }
        // Link condition: the vertices adjacent to both ends are exactly the apexes of the
        // triangles on the edge (else a non-manifold edge or a pinched vertex would appear).
        let mut apex = [DEAD; 2];
        let mut napex = 0;
        s.nbr_r.clear();
        for &f in &s.faces_r {
            let t = self.tris[f as usize];
            if t.contains(&k) {
                let x = t[3 - slot(&t, r) - slot(&t, k)];
                if napex < 2 {
                    apex[napex] = x;
                }
                napex += 1;
            } else {
                s.nbr_r.extend(t.iter().filter(|&&x| x != r));
            }
        }
        if napex > 2 {
            return Err(Refusal::Invalid);
        }
        let apexes = &apex[..napex];
        s.nbr_k.clear();
        for &f in &s.faces_k {
            let t = self.tris[f as usize];
            if !t.contains(&r) {
                s.nbr_k.extend(t.iter().filter(|&&x| x != k));
            }
        }
        // Linear in the two fans (flat CAD regions grow fans of hundreds of triangles): mark
        // the kept vertex's neighbours, then look the removed vertex's up.
        s.stamp = s.stamp.wrapping_add(1);
        if s.stamp == 0 {
            s.mark.fill(0);
            s.stamp = 1;
        }
        for &x in &s.nbr_k {
            s.mark[x as usize] = s.stamp;
        }
        for &x in &s.nbr_r {
            if !apexes.contains(&x) && s.mark[x as usize] == s.stamp {
                return Err(Refusal::Invalid);
            }
        }
        for &f in &s.faces_r {
            let t = self.tris[f as usize];
            if t.contains(&k) {
                continue;
            }
            // A triangle (r, x, y) over both apexes becomes (k, x, y): refuse when that one
            // exists already (a tetrahedron would fold into two coincident triangles).
            let sr = slot(&t, r);
            let (x, y) = (t[(sr + 1) % 3], t[(sr + 2) % 3]);
            if apexes.contains(&x)
                && apexes.contains(&y)
                && s.faces_k.iter().any(|&g| {
                    let u = self.tris[g as usize];
                    u.contains(&x) && u.contains(&y)
                })
            {
                return Err(Refusal::Invalid);
            }
            if !self.face_ok(f, r, plan.p) {
                return Err(Refusal::Invalid);
            }
            // Every wedge of the removed vertex must have a partner across the edge.
            if self.attr.is_some() {
                let w = self.corners[f as usize][sr];
                if !plan.pairs[..plan.npairs].iter().any(|p| p[0] == w) {
                    return Err(Refusal::Invalid);
                }
            }
        }
        if plan.at != At::Keep {
            for &f in &s.faces_k {
                if !self.tris[f as usize].contains(&r) && !self.face_ok(f, k, plan.p) {
                    return Err(Refusal::Invalid);
                }
            }
        }
        Ok(())
    }

    fn apply(&mut self, plan: &Plan, s: &mut Scratch) {
        let (r, k) = (plan.remove, plan.keep);
        // Retire the triangles on the edge, and drop them from their apexes' lists.
        for &f in &s.faces_r {
            let t = self.tris[f as usize];
            if !t.contains(&k) {
                continue;
            }
            for &x in &t {
                if x != r && x != k {
                    let (st, n) = (
                        self.fstart[x as usize] as usize,
                        self.fcount[x as usize] as usize,
                    );
                    let list = &mut self.frefs[st..st + n];
                    if let Some(i) = list.iter().position(|&g| g == f) {
                        list.swap(i, n - 1);
                        self.fcount[x as usize] -= 1;
                    }
                }
            }
            self.tris[f as usize] = [DEAD; 3];
            self.live -= 1;
        }
        // Re-point the removed vertex's other triangles (and their wedges) at the kept one.
        for &f in &s.faces_r {
            let t = self.tris[f as usize];
            if t[0] == DEAD {
                continue;
            }
            let sr = slot(&t, r);
            self.tris[f as usize][sr] = k;
            if self.attr.is_some() {
                let w = self.corners[f as usize][sr];
                if let Some(p) = plan.pairs[..plan.npairs].iter().find(|p| p[0] == w) {
                    self.corners[f as usize][sr] = p[1];
                }
            }
        }
        // The kept vertex's list: its own survivors, then the removed vertex's.
        if self.frefs.len() > self.frefs_sweep {
            self.compact_face_lists();
        }
        let start = self.frefs.len() as u32;
        // The triangles both lists shared were on the edge and are dead now.
        for &f in s.faces_k.iter().chain(&s.faces_r) {
            if self.tris[f as usize][0] != DEAD {
                self.frefs.push(f);
            }
        }
        self.fstart[k as usize] = start;
        self.fcount[k as usize] = self.frefs.len() as u32 - start;
        self.fcount[r as usize] = 0;
        let q = self.quadric[r as usize];
        self.quadric[k as usize].add(&q);
        self.pos[k as usize] = plan.p;
        self.out_pos[k as usize] = match plan.at {
            At::Keep => self.out_pos[k as usize],
            At::Remove => self.out_pos[r as usize],
            At::New => (plan.p * self.diagonal + self.origin).as_vec3(),
        };
        if !self.importance.is_empty() {
            let w = self.importance[r as usize].max(self.importance[k as usize]);
            self.importance[k as usize] = w;
        }
        if let Some(attr) = &mut self.attr {
            let st = attr.stride;
            for &[wr, wk] in &plan.pairs[..plan.npairs] {
                let (wr, wk) = (wr as usize, wk as usize);
                for i in 0..st {
                    attr.quadrics[wk * st + i] += attr.quadrics[wr * st + i];
                }
                let q = &attr.quadrics[wk * st..(wk + 1) * st];
                if optimal_attributes(q, plan.p, &mut s.values) {
                    for (o, v) in s.values_f32.iter_mut().zip(&s.values) {
                        *o = *v as f32;
                    }
                    attr.layout.scatter(&mut attr.out, wk, &s.values_f32);
                }
                // What was written (normals renormalized) is what a replay writes.
                attr.layout.gather(&attr.out, wk, &mut s.values);
                for (o, v) in s.values_f32.iter_mut().zip(&s.values) {
                    *o = *v as f32;
                }
                self.record.push_pair(wr as u32, wk as u32, &s.values_f32);
            }
        }
        self.dead[r as usize] = true;
        self.largest_error_sq = self.largest_error_sq.max(plan.error_sq);
        self.record.push(
            r,
            k,
            self.out_pos[k as usize],
            self.live,
            plan.error_sq.sqrt() as f32,
        );
        self.collapses += 1;
        // The removed vertex leaves the queue; every edge of the kept vertex gets a new cost,
        // and the kept vertex and its neighbours their new cheapest edges.
        self.queue.set(r, None);
        // Each neighbour with the kept vertex's triangles on their edge, found in one pass over
        // those triangles (they are in cache).
        self.fan_edges(k, &mut s.around);
        let mut best_k: Option<(u32, u32, u32)> = None;
        for run in s.around.chunk_by(|a, b| a.0 == b.0) {
            let x = run[0].0;
            let key = self.cost_on(k, x, run.len(), run_faces(run));
            for &(_, f, e) in run {
                self.edge_key[f as usize][e as usize] = key;
            }
            let edge = (key, k.min(x), k.max(x));
            if key != NO_EDGE && best_k.is_none_or(|b| edge < b) {
                best_k = Some(edge);
            }
            // A neighbour's other edges kept their keys: unless its cheapest edge was one that
            // changed (to r or k), the new cheapest is the old one or the new edge to k.
            let old = self.queue.edge_of(x);
            let best = match old {
                Some(old) if ![r, k].contains(&old.1) && ![r, k].contains(&old.2) => {
                    let new = (key, k.min(x), k.max(x));
                    Some(if key != NO_EDGE && new < old {
                        new
                    } else {
                        old
                    })
                }
                _ => self.cheapest_edge(x),
            };
            if best != old {
                self.queue.set(x, best);
            }
        }
        self.queue.set(k, best_k);
    }

    /// The queue key of edge `(a, b)`, given [`Engine::edge_faces`]`(a, b)`: its best
    /// collapse's cost, or [`NO_EDGE`].
    fn cost_on(&mut self, a: u32, b: u32, count: usize, ef: [u32; 2]) -> u32 {
        let (lo, hi) = (a.min(b), a.max(b));
        let mut buf = std::mem::take(&mut self.attr_buf);
        let plan = self.evaluate_on(lo, hi, count, ef, &mut buf);
        self.attr_buf = buf;
        key_of(plan.as_ref())
    }

    /// Every triangle edge at `v`, as `(other end, triangle, edge slot)`, sorted: the triangles
    /// on each edge of `v` are consecutive, smallest first (see [`run_faces`]).
    fn fan_edges(&self, v: u32, out: &mut Vec<(u32, u32, u8)>) {
        out.clear();
        for &f in self.faces(v) {
            let t = self.tris[f as usize];
            let sv = slot(&t, v);
            out.push((t[(sv + 1) % 3], f, sv as u8));
            out.push((t[(sv + 2) % 3], f, ((sv + 2) % 3) as u8));
        }
        out.sort_unstable();
    }

    /// Writes `key` for edge `(v, x)` into every live triangle on it.
    fn set_edge_key(&mut self, v: u32, x: u32, key: u32) {
        let (s, n) = (
            self.fstart[v as usize] as usize,
            self.fcount[v as usize] as usize,
        );
        for &f in &self.frefs[s..s + n] {
            let t = self.tris[f as usize];
            let sv = slot(&t, v);
            if t[(sv + 1) % 3] == x {
                self.edge_key[f as usize][sv] = key;
            } else if t[(sv + 2) % 3] == x {
                self.edge_key[f as usize][(sv + 2) % 3] = key;
            }
        }
    }

    /// Vertex `v`'s cheapest queued edge, `(cost bits, a, b)` with `a < b`, ties to the smaller
    /// edge.
    fn cheapest_edge(&self, v: u32) -> Option<(u32, u32, u32)> {
        let mut best: Option<(u32, u32, u32)> = None;
        for &f in self.faces(v) {
            let (t, keys) = (self.tris[f as usize], self.edge_key[f as usize]);
            let sv = slot(&t, v);
            for (key, x) in [
                (keys[sv], t[(sv + 1) % 3]),
                (keys[(sv + 2) % 3], t[(sv + 2) % 3]),
            ] {
                if key == NO_EDGE {
                    continue;
                }
                let candidate = (key, v.min(x), v.max(x));
                if best.is_none_or(|b| candidate < b) {
                    best = Some(candidate);
                }
            }
        }
        best
    }

    fn compact_face_lists(&mut self) {
        let mut frefs = Vec::with_capacity(self.frefs.len() / 2 + 1024);
        for v in 0..self.pos.len() {
            let s = self.fstart[v] as usize;
            let n = self.fcount[v] as usize;
            self.fstart[v] = frefs.len() as u32;
            frefs.extend_from_slice(&self.frefs[s..s + n]);
        }
        self.frefs_sweep = 2 * frefs.len() + 1024;
        self.frefs = frefs;
    }

    /// Costs every edge and queues every vertex, in parallel (each edge is evaluated on its own,
    /// so the result does not depend on the thread count).
    fn fill_queue(&mut self) {
        self.queue.clear();
        /// Vertices per parallel task.
        const CHUNK: usize = 2048;
        /// Tasks per round: each round's results are written before the next round starts, so
        /// that the temporary `(triangle, slot, key)` lists stay a few MB whatever the mesh.
        const ROUND: usize = 32;
        let n = self.pos.len();
        let chunks = n.div_ceil(CHUNK);
        for first in (0..chunks).step_by(ROUND) {
            self.fill_keys(first..chunks.min(first + ROUND), CHUNK);
        }
        let best: Vec<_> = (0..n as u32)
            .into_par_iter()
            .map(|v| {
                (!self.dead[v as usize])
                    .then(|| self.cheapest_edge(v))
                    .flatten()
            })
            .collect();
        for (v, best) in best.into_iter().enumerate() {
            self.queue.set(v as u32, best);
        }
    }

    /// Costs the edges of the vertices in `chunks` (of `chunk` vertices each), in parallel, and
    /// writes their keys.
    fn fill_keys(&mut self, chunks: std::ops::Range<usize>, chunk: usize) {
        let n = self.pos.len();
        // Per task, `(triangle, edge slot, key)` for every triangle edge, each edge costed once
        // from its smaller vertex, whose triangles give the edge's triangles without a search.
        let keys: Vec<Vec<(u32, u8, u32)>> = chunks
            .into_par_iter()
            .map(|c| {
                let mut buf = vec![0.0; self.attr_buf.len()];
                let (mut around, mut out) = (Vec::new(), Vec::new());
                for v in (c * chunk) as u32..(n.min((c + 1) * chunk)) as u32 {
                    if self.dead[v as usize] {
                        continue;
                    }
                    self.fan_edges(v, &mut around);
                    for run in around.chunk_by(|a, b| a.0 == b.0) {
                        let x = run[0].0;
                        if x > v {
                            let plan = self.evaluate_on(v, x, run.len(), run_faces(run), &mut buf);
                            let key = key_of(plan.as_ref());
                            out.extend(run.iter().map(|&(_, f, e)| (f, e, key)));
                        }
                    }
                }
                out
            })
            .collect();
        for &(f, e, key) in keys.iter().flatten() {
            self.edge_key[f as usize][e as usize] = key;
        }
    }

    fn simplify(&mut self, progress: &mut dyn FnMut(Progress)) {
        let (input_triangles, target_triangles) = (self.mesh.triangle_count(), self.target);
        let mut report = |triangles| {
            progress(Progress {
                triangles,
                input_triangles,
                target_triangles,
            })
        };
        report(self.live);
        for _ in 0..MAX_PASSES {
            if self.live <= self.target {
                break;
            }
            self.fill_queue();
            self.refusals = Refusals::default();
            let before = self.collapses;
            while self.live > self.target {
                // One triangle to go needs a border collapse: a mesh without borders is done.
                if self.live == self.target + 1 && !self.has_border {
                    self.refusals.overshoot += 1;
                    break;
                }
                let Some((a, b)) = self.queue.peek() else {
                    break;
                };
                let mut buf = std::mem::take(&mut self.attr_buf);
                let plan = self.evaluate(a, b, &mut buf);
                self.attr_buf = buf;
                if plan.is_some_and(|plan| self.try_collapse(&plan)) {
                    if self.collapses.is_multiple_of(PROGRESS_EVERY) {
                        report(self.live);
                    }
                } else {
                    // Refused: out of the queue until one of its vertices changes. Only an end
                    // that held this edge as its cheapest needs a new one.
                    self.set_edge_key(a, b, NO_EDGE);
                    for v in [a, b] {
                        if self.queue.edge_of(v).is_some_and(|e| (e.1, e.2) == (a, b)) {
                            self.queue.set(v, self.cheapest_edge(v));
                        }
                    }
                }
            }
            // Another pass can only help when validity checks refused something and more
            // than one triangle is left to remove (one more needs a one-triangle collapse, at a
            // border, which this pass has already looked at).
            if self.collapses == before || self.refusals.invalid == 0 || self.live < self.target + 2
            {
                break;
            }
        }
        report(self.live);
    }

    fn finish(self) -> Result<Simplified, DecimateError> {
        let stop = if self.live <= self.target {
            StopReason::TargetReached
        } else if self.refusals.error > 0 {
            StopReason::ErrorBound
        } else if self.refusals.overshoot > 0 {
            StopReason::WouldOvershoot
        } else {
            StopReason::NothingCollapsible
        };
        let use_wedges = !self.corners.is_empty();
        let faces = self
            .tris
            .iter()
            .enumerate()
            .filter(|(_, t)| t[0] != DEAD)
            .map(|(f, &t)| (f, t, if use_wedges { self.corners[f] } else { t }));
        let mesh = assemble(
            self.mesh,
            &self.out_pos,
            self.attr.as_ref().map(|a| &a.out),
            faces,
        )?;
        Ok(Simplified {
            report: SimplifyReport {
                input_triangles: self.mesh.triangle_count(),
                target_triangles: self.target,
                triangles: mesh.triangle_count(),
                collapses: self.collapses,
                max_error: self.largest_error_sq.sqrt(),
                stop,
            },
            mesh,
            record: self.record,
        })
    }
}
