//! Costing a candidate collapse: which direction the kind rules allow, the summed geometric
//! and attribute quadrics, the placement of the merged vertex, its cost (curvature-weighted) and
//! its error. A plan depends only on the edge's two vertices (their quadrics, positions, kinds,
//! importance) and the wedges of the triangles on the edge, so a plan stays exact for as long
//! as neither end changes — both engines rely on that.

use glam::DVec3;

use crate::adjacency::{slot, DEAD};
use crate::kinds::{EdgeKind, VertexKind, CAN_COLLAPSE, REQUIRED_EDGE};
use crate::quadric::reduced_attribute_quadric;
use crate::queue::cost_bits;
use crate::state::State;
use crate::{GuidanceForm, PLACEMENT_MARGIN};

/// The key of an edge that has no allowed collapse (or was refused). Above every
/// [`cost_bits`] value.
pub(crate) const NO_EDGE: u32 = u32::MAX;

/// An optimal position farther than this many edge lengths from the edge's midpoint is not
/// trusted: a nearly singular but accepted system can still put the minimizer far out along a
/// weak direction, where it would spike the surface. Two edge lengths still let a collapse
/// reach the apex of a cone or the corner of a box from a nearby edge.
const MAX_PLACEMENT_REACH: f64 = 2.0;

/// Every collapse costs at least as much as if the merged vertex sat `√TIE_BREAK` (3e-5) edge
/// lengths off all of its planes: `TIE_BREAK · weight · edge²` is added to the quadric cost. It
/// decides between collapses that cost nothing — on a flat region every one does — in favour of
/// the shorter edge, instead of letting a flat region collapse into a star around one vertex.
/// For an edge of 1/300 of the diagonal, 1e-9 sits 100× above the rounding of a quadric's value
/// (~1e-16 of its weight) and far below real errors; BENCHMARKS.md "Ties" has the measurements
/// behind the value.
const TIE_BREAK: f64 = 1e-9;

/// Where a collapse puts the kept vertex.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum At {
    Keep,
    Remove,
    New,
}

/// A candidate collapse `remove → keep`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Plan {
    pub(crate) remove: u32,
    pub(crate) keep: u32,
    pub(crate) p: DVec3,
    pub(crate) at: At,
    /// The queue key: quadric cost, curvature-weighted.
    pub(crate) priority: f64,
    /// Geometric mean squared distance to the merged planes, in diagonals².
    pub(crate) error_sq: f64,
    /// `(removed wedge, kept wedge)` pairs: along the edge, and for a crossing collapse every
    /// other wedge of the removed vertex too.
    pub(crate) pairs: [[u32; 2]; MAX_PAIRS],
    pub(crate) npairs: usize,
    /// Whether wedges merge across a seam (permissive seams): the UV charts are checked.
    pub(crate) crossing: bool,
}

/// The most wedges a crossing collapse merges (a removed vertex with more stays).
pub(crate) const MAX_PAIRS: usize = 8;

/// The queue key of a candidate collapse: its cost's bits, or [`NO_EDGE`] when there is none.
pub(crate) fn key_of(plan: Option<&Plan>) -> u32 {
    plan.map_or(NO_EDGE, |plan| cost_bits(plan.priority as f32))
}

/// The first two triangles of a run of [`State::fan_edges`] (one edge's triangles), as
/// [`State::edge_faces`] gives them.
pub(crate) fn run_faces(run: &[(u32, u32, u8)]) -> [u32; 2] {
    [run[0].1, run.get(1).map_or(DEAD, |e| e.1)]
}

impl State<'_> {
    /// Every triangle edge at `v`, as `(other end, triangle, edge slot)`, sorted: the triangles
    /// on each edge of `v` are consecutive, smallest first (see [`run_faces`]).
    pub(crate) fn fan_edges(&self, v: u32, out: &mut Vec<(u32, u32, u8)>) {
        out.clear();
        for &f in self.faces(v) {
            let t = self.tris[f as usize];
            let sv = slot(&t, v);
            out.push((t[(sv + 1) % 3], f, sv as u8));
            out.push((t[(sv + 2) % 3], f, ((sv + 2) % 3) as u8));
        }
        out.sort_unstable();
    }

    /// Whether a vertex of kind index `from` may merge into one of kind index `to`:
    /// [`CAN_COLLAPSE`], and under [`crate::Stage::Border`] a border vertex onto a manifold one.
    pub(crate) fn may_land(&self, from: usize, to: usize) -> bool {
        CAN_COLLAPSE[from][to]
            || (self.free_borders
                && from == VertexKind::Border.index()
                && to == VertexKind::Manifold.index())
    }

    /// Whether `mover`, of kind index `kind`, may travel along an edge of `count` triangles
    /// (the first two `ef`) onto a vertex of kind index `to` ([`REQUIRED_EDGE`]; under
    /// [`crate::Stage::Border`] a border vertex leaves its border along an interior edge onto a
    /// manifold vertex).
    pub(crate) fn edge_allows(
        &self,
        mover: u32,
        kind: usize,
        to: usize,
        count: usize,
        ef: [u32; 2],
    ) -> bool {
        match REQUIRED_EDGE[kind] {
            None => true,
            Some(EdgeKind::Boundary) => {
                count == 1
                    || (count == 2 && self.free_borders && to == VertexKind::Manifold.index())
            }
            Some(EdgeKind::Seam) => {
                count == 2 && self.class(ef[0], mover) != self.class(ef[1], mover)
            }
            Some(EdgeKind::NonManifold) => count > 2,
        }
    }

    /// The best collapse of edge `(a, b)` allowed by the kind rules, or `None`.
    pub(crate) fn evaluate(&self, a: u32, b: u32, buf: &mut [f64]) -> Option<Plan> {
        let (count, ef) = self.edge_faces(a, b);
        self.evaluate_on(a, b, count, ef, buf)
    }

    /// [`State::evaluate`], given [`State::edge_faces`]`(a, b)`.
    pub(crate) fn evaluate_on(
        &self,
        a: u32,
        b: u32,
        count: usize,
        ef: [u32; 2],
        buf: &mut [f64],
    ) -> Option<Plan> {
        let (ka, kb) = (self.kind[a as usize].index(), self.kind[b as usize].index());
        let (mut ab, mut ba) = (self.may_land(ka, kb), self.may_land(kb, ka));
        if !(ab || ba) {
            return None;
        }
        if count == 0 {
            return None;
        }
        ab = ab && self.edge_allows(a, ka, kb, count, ef);
        ba = ba && self.edge_allows(b, kb, ka, count, ef);
        let (remove, keep) = match (ab, ba) {
            (true, true) => (a.max(b), a.min(b)),
            (true, false) => (a, b),
            (false, true) => (b, a),
            (false, false) => return None,
        };
        let geometric = self.quadric[a as usize].sum(&self.quadric[b as usize]);
        let mut full = geometric;
        let mut pairs = [[0u32; 2]; MAX_PAIRS];
        let mut npairs = 0;
        let mut crossing = false;
        // Wedges merge across seams at crossing vertices (permissive seams) and at rim
        // vertices (which exist only under `Stage::Rims`).
        let multi = |v: u32| match self.kind[v as usize] {
            VertexKind::Crossing => self.permissive,
            VertexKind::Rim => true,
            _ => false,
        };
        if let Some(attr) = self.attr.as_ref().filter(|_| multi(remove) || multi(keep)) {
            npairs = self.edge_wedge_pairs(remove, keep, &ef[..count.min(2)], &mut pairs);
            let st = attr.stride;
            let pk = self.pos[keep as usize];
            // The cost of merging removed wedge `w` into kept wedge `t`, at the kept position.
            let merge_cost = |w: u32, t: u32, buf: &mut [f64]| {
                let (qw, qt) = (
                    &attr.quadrics[w as usize * st..(w as usize + 1) * st],
                    &attr.quadrics[t as usize * st..(t as usize + 1) * st],
                );
                for i in 0..st {
                    buf[i] = qw[i] + qt[i];
                }
                reduced_attribute_quadric(&buf[..st], &attr.weights).eval(pk)
            };
            let targets = [pairs[0][1], pairs[npairs - 1][1]];
            let nearest = |w: u32, buf: &mut [f64]| {
                if targets[0] == targets[1]
                    || merge_cost(w, targets[0], buf) <= merge_cost(w, targets[1], buf)
                {
                    targets[0]
                } else {
                    targets[1]
                }
            };
            // A removed wedge on both sides of the edge goes to one kept wedge, the cheaper.
            if npairs == 2 && pairs[0][0] == pairs[1][0] {
                pairs[0][1] = nearest(pairs[0][0], buf);
                npairs = 1;
                crossing = true;
            }
            // The removed vertex's other wedges go to the kept wedge that costs them least.
            for &f in self.faces(remove) {
                let t = &self.tris[f as usize];
                if t.contains(&keep) {
                    continue;
                }
                let w = self.corners[f as usize][slot(t, remove)];
                if pairs[..npairs].iter().any(|p| p[0] == w) {
                    continue;
                }
                if npairs == MAX_PAIRS {
                    return None;
                }
                pairs[npairs] = [w, nearest(w, buf)];
                npairs += 1;
                crossing = true;
            }
            // Every kept wedge with everything merged into it.
            for i in 0..npairs {
                let t = pairs[i][1];
                if pairs[..i].iter().any(|p| p[1] == t) {
                    continue;
                }
                let qt = &attr.quadrics[t as usize * st..(t as usize + 1) * st];
                buf[..st].copy_from_slice(qt);
                for &[w, _] in pairs[..npairs].iter().filter(|p| p[1] == t) {
                    let qw = &attr.quadrics[w as usize * st..(w as usize + 1) * st];
                    for j in 0..st {
                        buf[j] += qw[j];
                    }
                }
                full.add(&reduced_attribute_quadric(&buf[..st], &attr.weights));
            }
        } else if let Some(attr) = &self.attr {
            if count > 2 {
                // Along a non-manifold curve: every sheet's triangle on the
                // edge pairs the removed vertex's wedge in that sheet (a curve vertex has one
                // per sheet) with the kept vertex's wedge there; a removed wedge must go to
                // one kept wedge.
                for &f in self.faces(remove) {
                    let s = &self.tris[f as usize];
                    if !s.contains(&keep) {
                        continue;
                    }
                    let pair = [
                        self.corners[f as usize][slot(s, remove)],
                        self.corners[f as usize][slot(s, keep)],
                    ];
                    match pairs[..npairs].iter().find(|p| p[0] == pair[0]) {
                        Some(p) if *p == pair => {}
                        Some(_) => return None,
                        None if npairs == MAX_PAIRS => return None,
                        None => {
                            pairs[npairs] = pair;
                            npairs += 1;
                        }
                    }
                }
            } else {
                npairs = self.edge_wedge_pairs(remove, keep, &ef[..count.min(2)], &mut pairs);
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
        let (p, at, cost) = if let Some((p, at)) = self.placed_by_importance(a, b, ab && ba) {
            (p, at, full.eval(p))
        } else if ab && ba {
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
        let priority = if self.lambda > 0.0 && self.guidance != GuidanceForm::Quadric {
            let w = self.importance[a as usize].max(self.importance[b as usize]) as f64;
            cost * (1.0 + self.lambda * w)
        } else {
            cost
        };
        let error_sq = geometric.per_weight(geometric_cost);
        priority.is_finite().then_some(Plan {
            remove,
            keep,
            p,
            at,
            priority,
            error_sq,
            pairs,
            npairs,
            crossing,
        })
    }
}

impl State<'_> {
    /// The `(removed wedge, kept wedge)` pairs of the edge's triangles `faces` (at most two),
    /// the second only when it differs from the first, into `pairs`; how many.
    #[inline]
    fn edge_wedge_pairs(
        &self,
        remove: u32,
        keep: u32,
        faces: &[u32],
        pairs: &mut [[u32; 2]; MAX_PAIRS],
    ) -> usize {
        let mut n = 0;
        for &f in faces {
            let s = &self.tris[f as usize];
            let pair = [
                self.corners[f as usize][slot(s, remove)],
                self.corners[f as usize][slot(s, keep)],
            ];
            if n == 0 || pairs[0] != pair {
                pairs[n] = pair;
                n += 1;
            }
        }
        n
    }

    /// Under [`GuidanceForm::Placement`], when either end may go (`free`) and one end is more
    /// important than the other by [`PLACEMENT_MARGIN`]: that end's position, kept.
    fn placed_by_importance(&self, a: u32, b: u32, free: bool) -> Option<(DVec3, At)> {
        if !free || self.guidance != GuidanceForm::Placement || self.lambda <= 0.0 {
            return None;
        }
        let (wa, wb) = (self.importance[a as usize], self.importance[b as usize]);
        if (wa - wb).abs() < PLACEMENT_MARGIN {
            return None;
        }
        // With both directions allowed, the larger index goes and the smaller one stays.
        let important = if wa > wb { a } else { b };
        let at = if important == a.min(b) {
            At::Keep
        } else {
            At::Remove
        };
        Some((self.pos[important as usize], at))
    }

    /// The key of edge `(a, b)`, given [`State::edge_faces`]`(a, b)`: its best collapse's cost
    /// bits, or [`NO_EDGE`]. The edge is always evaluated from its smaller end, so the key does
    /// not depend on which end asks.
    pub(crate) fn cost_on(
        &self,
        a: u32,
        b: u32,
        count: usize,
        ef: [u32; 2],
        buf: &mut [f64],
    ) -> u32 {
        let (lo, hi) = (a.min(b), a.max(b));
        key_of(self.evaluate_on(lo, hi, count, ef, buf).as_ref())
    }
}
