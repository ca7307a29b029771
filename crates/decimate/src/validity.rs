//! Whether a candidate collapse may happen on the current mesh: the stop conditions (target,
//! error bound), the link condition of Dey, Edelsbrunner, Guha and Nekhayev (so that a manifold
//! stays a manifold with its genus), wedge pairing across seams, and per-triangle checks
//! (no flips or sharp turns of a face's normal, no new zero-area faces, the optional quality
//! floor). Both engines check every collapse here against the mesh as it is at that moment.

use glam::DVec3;

use crate::adjacency::{slot, DEAD};
use crate::candidate::{At, Plan};
use crate::kinds::VertexKind;
use crate::quadric::optimal_attributes;
use crate::state::State;
use crate::Blocker;

/// A triangle quality (see [`quality`]) below this counts as zero area: an aspect ratio of about
/// a million, which no collapse may create (it may keep one the input already had).
pub(crate) const DEGENERATE_QUALITY: f64 = 1e-6;

/// Why one candidate was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Refusal {
    /// Its error exceeds the bound.
    Error,
    /// It would remove more triangles than are left above the target.
    Overshoot,
    /// Topology, geometry or attributes forbid it, for this reason.
    Invalid(Blocker),
}

impl Refusal {
    /// The reason, as the report counts it.
    pub(crate) fn blocker(self) -> Blocker {
        match self {
            Refusal::Error => Blocker::ErrorBound,
            Refusal::Overshoot => Blocker::Overshoot,
            Refusal::Invalid(b) => b,
        }
    }
}

/// Reused buffers of [`State::check`] and [`State::apply`].
#[derive(Default)]
pub(crate) struct Scratch {
    /// Per position: equal to `stamp` when marked in the current check.
    pub(crate) mark: Vec<u32>,
    pub(crate) stamp: u32,
    /// Every triangle edge at a vertex, see [`State::fan_edges`].
    pub(crate) around: Vec<(u32, u32, u8)>,
    pub(crate) faces_r: Vec<u32>,
    pub(crate) faces_k: Vec<u32>,
    pub(crate) nbr_k: Vec<u32>,
    pub(crate) values: Vec<f64>,
    pub(crate) values_f32: Vec<f32>,
    /// One merged wedge attribute quadric (the UV chart check).
    pub(crate) merged: Vec<f64>,
    /// A twin wedge's attributes ([`crate::twins`]).
    pub(crate) twin_values: Vec<f32>,
}

impl Scratch {
    /// Buffers for `channels` attribute channels (the mark array grows when first needed).
    pub(crate) fn new(channels: usize) -> Scratch {
        Scratch {
            values: vec![0.0; channels],
            values_f32: vec![0.0; channels],
            merged: vec![0.0; crate::quadric::attribute_stride(channels)],
            ..Scratch::default()
        }
    }
}

pub(crate) fn cross(a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    (b - a).cross(c - a)
}

/// `q = 2√3·|cross| / Σ edge² = 4√3·area / Σ edge²` of triangle `[a, b, c]` whose cross
/// product has length `cross_length`: 1 for an equilateral triangle, 0 for a degenerate one.
pub(crate) fn quality_of([a, b, c]: [DVec3; 3], cross_length: f64) -> f64 {
    let s = (b - a).length_squared() + (c - b).length_squared() + (a - c).length_squared();
    if s > 0.0 {
        2.0 * 3f64.sqrt() * cross_length / s
    } else {
        0.0
    }
}

/// The most triangles an edge of a non-manifold curve may hold for a vertex to move along it.
const MAX_SHEETS: usize = 8;

/// Up to this many neighbour entries of the kept vertex, the link condition looks them up in a
/// list (a few cache lines); beyond, in a per-position mark array.
const MAX_LISTED_NEIGHBOURS: usize = 48;

impl State<'_> {
    /// Whether moving `v` of live triangle `f` to `p` keeps the triangle acceptable: no flip
    /// or sharp turn of its normal ([`Blocker::Flip`]; with `facing`, not facing away from its
    /// input face either), no sliver ([`Blocker::Quality`]).
    pub(crate) fn face_ok(
        &self,
        f: u32,
        v: u32,
        p: DVec3,
        facing: bool,
        cos_max_turn: f64,
    ) -> Result<(), Blocker> {
        let t = self.tris[f as usize];
        let old = t.map(|x| self.pos[x as usize]);
        let new = t.map(|x| if x == v { p } else { self.pos[x as usize] });
        let (n_old, n_new) = (cross(old[0], old[1], old[2]), cross(new[0], new[1], new[2]));
        let (l_old, l_new) = (n_old.length_squared(), n_new.length_squared());
        let scale = (l_old * l_new).sqrt();
        if scale > 0.0 && n_old.dot(n_new) < cos_max_turn * scale {
            return Err(Blocker::Flip);
        }
        if facing && self.input_normal(f).dot(n_new) < 0.0 {
            return Err(Blocker::Flip);
        }
        // `q_new >= min(q_old, floor)`: the old quality only matters below the floor.
        let floor = self.min_quality.max(DEGENERATE_QUALITY);
        let q_new = quality_of(new, l_new.sqrt());
        if q_new >= floor || q_new >= quality_of(old, l_old.sqrt()) {
            Ok(())
        } else {
            Err(Blocker::Quality)
        }
    }

    /// [`State::check`]; when the plan's optimal position turns a face over and either end may
    /// go ([`At::New`]), and placements may fall back (`fallback_placement`, under
    /// [`crate::Stage::Place`]), the kept end, the removed end and the midpoint are tried
    /// instead, and the one with the least geometric error that passes every check replaces
    /// the plan's (ties: that order).
    /// A fallback must also leave every face facing the way its input face does: an end sits
    /// farther from the optimum than the optimum did, and turns below the limit add up.
    /// On success `s` holds the accepted plan's lists for [`State::apply`].
    pub(crate) fn check_placed(&self, plan: &mut Plan, s: &mut Scratch) -> Result<(), Refusal> {
        let first = self.check(plan, s);
        if !self.fallback_placement
            || plan.at != At::New
            || first != Err(Refusal::Invalid(Blocker::Flip))
        {
            return first;
        }
        let (k, r) = (plan.keep as usize, plan.remove as usize);
        let (pk, pr) = (self.pos[k], self.pos[r]);
        let q = self.quadric[k].sum(&self.quadric[r]);
        // Cheapest first (a stable sort keeps that order for ties): the first that passes is
        // the one taken, and its check leaves its lists in `s`.
        let mut places = [(pk, At::Keep), (pr, At::Remove), (0.5 * (pk + pr), At::New)]
            .map(|(p, at)| (q.eval(p), p, at));
        places.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (e, p, at) in places {
            let alt = Plan {
                p,
                at,
                error_sq: q.per_weight(e),
                ..*plan
            };
            if self.check_facing(&alt, s, true).is_ok() {
                *plan = alt;
                return Ok(());
            }
        }
        first
    }

    /// The link condition on every sheet of a collapse `r → k` along a non-manifold curve: for
    /// each triangle on the edge, the neighbours of `r` in `r`'s fan through it and those of
    /// `k` in `k`'s fan through it (fans walked over two-triangle edges) share only the
    /// triangle's apex. Else the collapse would pinch that sheet or change its genus, though
    /// the neighbour shows up as another sheet's apex in the link condition over all of them.
    fn sheets_hold(&self, r: u32, k: u32) -> bool {
        let (mut near_r, mut near_k) = (Vec::new(), Vec::new());
        self.faces(r).iter().all(|&f| {
            let t = self.tris[f as usize];
            if !t.contains(&k) {
                return true;
            }
            let apex = t[3 - slot(&t, r) - slot(&t, k)];
            self.fan_through(r, f, apex, &mut near_r);
            self.fan_through(k, f, apex, &mut near_k);
            !near_r
                .iter()
                .any(|x| *x != apex && *x != k && near_k.contains(x))
        })
    }

    /// The far vertices of `v`'s fan through triangle `f`, walked from `f` across its edge
    /// `(v, x)` over edges of two triangles until an edge of one or of more than two (or back
    /// at `f`), into `out`.
    fn fan_through(&self, v: u32, f: u32, x: u32, out: &mut Vec<u32>) {
        out.clear();
        out.push(x);
        let (mut g, mut x) = (f, x);
        for _ in 0..self.faces(v).len() {
            let (count, ef) = self.edge_faces(v, x);
            if count != 2 {
                return;
            }
            g = if ef[0] == g { ef[1] } else { ef[0] };
            if g == f {
                return;
            }
            let t = self.tris[g as usize];
            x = t[3 - slot(&t, v) - slot(&t, x)];
            out.push(x);
        }
    }

    /// Whether `r`, `k` and `c` bound a hole of three edges that collapsing `r → k` closes
    /// (only under [`crate::Stage::Border`] or [`crate::Stage::Holes`]): then `c` is a shared
    /// neighbour that does not pinch the surface, the hole's two edges at `c` become one
    /// interior edge.
    pub(crate) fn closes_hole(&self, r: u32, k: u32, c: u32) -> bool {
        let three_edges = || {
            self.edge_faces(r, k).0 == 1
                && self.edge_faces(r, c).0 == 1
                && self.edge_faces(k, c).0 == 1
        };
        if self.free_borders && self.kind[c as usize] == VertexKind::Border && three_edges() {
            return true;
        }
        self.hole_bound_sq.is_some_and(|bound| {
            three_edges() && self.hole_size_sq([r, k, c]) <= bound && self.seals(r, k, c)
        })
    }

    /// Half the bounding-box diagonal of the positions `v`, squared (as [`State::pieces`]
    /// measures a component).
    fn hole_size_sq(&self, v: [u32; 3]) -> f64 {
        let p = v.map(|x| self.pos[x as usize]);
        let (lo, hi) = (p[0].min(p[1]).min(p[2]), p[0].max(p[1]).max(p[2]));
        0.25 * (hi - lo).length_squared()
    }

    /// Whether collapsing `r → k` over the three-edge hole `r, k, c` seals it into a surface
    /// that is no less manifold than before: the hole's edges at `c` (one triangle each) become
    /// one edge whose two triangles run along it in opposite directions and have different
    /// third vertices (else they would coincide), and at `c` either the fan that ends at both
    /// edges is all of `c`'s fan (it closes) or two fans join (`c` had several).
    fn seals(&self, r: u32, k: u32, c: u32) -> bool {
        let (_, [fr, _]) = self.edge_faces(r, c);
        let (_, [fk, _]) = self.edge_faces(k, c);
        let (tr, tk) = (self.tris[fr as usize], self.tris[fk as usize]);
        let third = |t: [u32; 3], a: u32| t[3 - slot(&t, a) - slot(&t, c)];
        if third(tr, r) == third(tk, k) {
            return false;
        }
        // `c → a` in triangle `t`: the corner after `c` is `a`.
        let runs = |t: [u32; 3], a: u32| t[(slot(&t, c) + 1) % 3] == a;
        if runs(tr, r) == runs(tk, k) {
            return false;
        }
        // Walk `c`'s fan from the edge to `r` until the next boundary edge.
        let (mut f, mut x) = (fr, r);
        let mut walked = 1;
        loop {
            let y = third(self.tris[f as usize], x);
            let (count, ef) = self.edge_faces(c, y);
            match count {
                1 => {
                    return y != k || walked == self.faces(c).len();
                }
                2 => {
                    f = if ef[0] == f { ef[1] } else { ef[0] };
                    x = y;
                    walked += 1;
                    if walked > self.faces(c).len() {
                        return false;
                    }
                }
                _ => return false,
            }
        }
    }

    /// The cosine of the largest turn a face may make in a collapse of error `error_sq`:
    /// the normal-turn limit, or 90° (only a face turning over is refused) under
    /// [`crate::Stage::Turn`] for a collapse within the level's error so far.
    pub(crate) fn cos_max_turn_for(&self, error_sq: f64) -> f64 {
        match self.turn_bound_sq {
            Some(bound) if error_sq <= bound => self.cos_max_turn.min(0.0),
            _ => self.cos_max_turn,
        }
    }

    /// The cross product of input triangle `f` (the live triangle `f` descends from it).
    pub(crate) fn input_normal(&self, f: u32) -> DVec3 {
        let p = self.mesh.positions();
        let [a, b, c] = self.mesh.triangles()[f as usize].map(|x| p[x as usize].as_dvec3());
        cross(a, b, c)
    }

    /// Checks `plan` against the current mesh (see the module doc); `s` keeps the two ends'
    /// triangle lists for [`State::apply`].
    pub(crate) fn check(&self, plan: &Plan, s: &mut Scratch) -> Result<(), Refusal> {
        self.check_facing(plan, s, self.keep_input_facing)
    }

    /// [`State::check`], with `facing` for whether no face may end up facing away from its
    /// input face.
    fn check_facing(&self, plan: &Plan, s: &mut Scratch, facing: bool) -> Result<(), Refusal> {
        let (r, k) = (plan.remove, plan.keep);
        let cos_max_turn = self.cos_max_turn_for(plan.error_sq);
        s.faces_r.clear();
        s.faces_r.extend_from_slice(self.faces(r));
        s.faces_k.clear();
        s.faces_k.extend_from_slice(self.faces(k));
        // The triangles on the edge and their apexes.
        let mut apex = [DEAD; MAX_SHEETS];
        let (mut shared, mut removed) = (0, 0);
        for &f in &s.faces_r {
            let t = self.tris[f as usize];
            if t.contains(&k) {
                if shared < MAX_SHEETS {
                    apex[shared] = t[3 - slot(&t, r) - slot(&t, k)];
                }
                shared += 1;
                removed += self.weight(f);
            }
        }
        if shared == 0 {
            return Err(Refusal::Invalid(Blocker::LinkCondition));
        }
        if self.live < self.target + removed {
            return Err(Refusal::Overshoot);
        }
        if plan.error_sq > self.max_error_sq {
            return Err(Refusal::Error);
        }
        // The last triangles of a component stay; more than two triangles on the edge make it
        // non-manifold: only a curve vertex moves along such an edge.
        let along_curve = shared > 2;
        if along_curve && (self.kind[r as usize] != VertexKind::Curve || shared > MAX_SHEETS) {
            return Err(Refusal::Invalid(Blocker::NonManifold));
        }
        if s.faces_r.len() + s.faces_k.len() == 2 * shared {
            return Err(Refusal::Invalid(Blocker::LastTriangles));
        }
        let apexes = &apex[..shared];
        // Link condition: the vertices adjacent to both ends are exactly the apexes of the
        // triangles on the edge (else a non-manifold edge or a pinched vertex would appear).
        // The kept vertex's other neighbours are listed (or, for the large fans of flat CAD
        // regions, marked), then the removed vertex's are looked up.
        s.nbr_k.clear();
        for &f in &s.faces_k {
            let t = self.tris[f as usize];
            if !t.contains(&r) {
                let sk = slot(&t, k);
                s.nbr_k.push(t[(sk + 1) % 3]);
                s.nbr_k.push(t[(sk + 2) % 3]);
            }
        }
        let marked = s.nbr_k.len() > MAX_LISTED_NEIGHBOURS;
        if marked {
            s.stamp = s.stamp.wrapping_add(1);
            if s.stamp == 0 || s.mark.len() < self.pos.len() {
                s.mark.clear();
                s.mark.resize(self.pos.len(), 0);
                s.stamp = 1;
            }
            for &x in &s.nbr_k {
                s.mark[x as usize] = s.stamp;
            }
        }
        let shared_neighbour = |x: u32, s: &Scratch| {
            !apexes.contains(&x)
                && if marked {
                    s.mark[x as usize] == s.stamp
                } else {
                    s.nbr_k.contains(&x)
                }
        };
        for &f in &s.faces_r {
            let t = self.tris[f as usize];
            if t.contains(&k) {
                continue;
            }
            let sr = slot(&t, r);
            let (x, y) = (t[(sr + 1) % 3], t[(sr + 2) % 3]);
            let pinches = |z: u32, s: &Scratch| {
                shared_neighbour(z, s)
                    && !self.pinch_apexes.contains(&z)
                    && !self.closes_hole(r, k, z)
            };
            if pinches(x, s) || pinches(y, s) {
                return Err(Refusal::Invalid(Blocker::LinkCondition));
            }
            // A triangle (r, x, y) over both apexes becomes (k, x, y): refuse when that one
            // exists already (a tetrahedron would fold into two coincident triangles).
            if apexes.contains(&x)
                && apexes.contains(&y)
                && s.faces_k.iter().any(|&g| {
                    let u = self.tris[g as usize];
                    u.contains(&x) && u.contains(&y)
                })
            {
                return Err(Refusal::Invalid(Blocker::LinkCondition));
            }
            self.face_ok(f, r, plan.p, facing, cos_max_turn)
                .map_err(Refusal::Invalid)?;
            // Every wedge of the removed vertex must have a partner across the edge.
            if self.attr.is_some() {
                let w = self.corners[f as usize][sr];
                if !plan.pairs[..plan.npairs].iter().any(|p| p[0] == w) {
                    return Err(Refusal::Invalid(Blocker::WedgePairing));
                }
            }
        }
        if along_curve && !self.sheets_hold(r, k) {
            return Err(Refusal::Invalid(Blocker::LinkCondition));
        }
        if plan.at != At::Keep {
            for &f in &s.faces_k {
                if !self.tris[f as usize].contains(&r) {
                    self.face_ok(f, k, plan.p, facing, cos_max_turn)
                        .map_err(Refusal::Invalid)?;
                }
            }
        }
        if plan.crossing && !self.uv_charts_hold(plan, s) {
            return Err(Refusal::Invalid(Blocker::UvFold));
        }
        Ok(())
    }

    /// Whether no remaining triangle at either end of crossing collapse `plan` turns over in
    /// the first UV set: every kept wedge takes the optimal UV of its merged quadric at the new
    /// position, every removed wedge its kept partner's, and a triangle's signed UV area must
    /// keep its sign (a chart that folds shows the texture mirrored and overlapped).
    fn uv_charts_hold(&self, plan: &Plan, s: &mut Scratch) -> bool {
        let Some(attr) = &self.attr else {
            return true;
        };
        let Some(off) = attr.layout.uv_offset() else {
            return true;
        };
        let uv = &attr.out.uvs[0];
        let st = attr.stride;
        let pairs = &plan.pairs[..plan.npairs];
        // The new UV of every kept wedge of the plan.
        let mut moved = [(u32::MAX, [0.0f64; 2]); crate::candidate::MAX_PAIRS];
        let mut nmoved = 0;
        for &[_, t] in pairs {
            if moved[..nmoved].iter().any(|m| m.0 == t) {
                continue;
            }
            s.merged
                .copy_from_slice(&attr.quadrics[t as usize * st..(t as usize + 1) * st]);
            for &[w, _] in pairs.iter().filter(|p| p[1] == t) {
                for (m, q) in s.merged.iter_mut().zip(&attr.quadrics[w as usize * st..]) {
                    *m += q;
                }
            }
            let new = if optimal_attributes(&s.merged, plan.p, &mut s.values) {
                [s.values[off], s.values[off + 1]]
            } else {
                uv[t as usize].as_dvec2().to_array()
            };
            moved[nmoved] = (t, new);
            nmoved += 1;
        }
        let moved = &moved[..nmoved];
        let new_uv = |w: u32| -> [f64; 2] {
            let t = pairs.iter().find(|p| p[0] == w).map_or(w, |p| p[1]);
            moved
                .iter()
                .find(|m| m.0 == t)
                .map_or_else(|| uv[t as usize].as_dvec2().to_array(), |m| m.1)
        };
        let area = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
            (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        };
        let (r, k) = (plan.remove, plan.keep);
        s.faces_r.iter().chain(&s.faces_k).all(|&f| {
            let t = self.tris[f as usize];
            if t.contains(&r) && t.contains(&k) {
                return true;
            }
            let c = self.corners[f as usize];
            let old = c.map(|w| uv[w as usize].as_dvec2().to_array());
            let new = c.map(new_uv);
            let (a0, a1) = (area(old[0], old[1], old[2]), area(new[0], new[1], new[2]));
            a0 == 0.0 || a0 * a1 > 0.0
        })
    }
}

impl State<'_> {
    /// Why no collapse of edge `(a, b)` passes the kind rules ([`State::evaluate_on`] gave
    /// none): the blocker of the end that could otherwise move.
    fn kind_blocker(&self, a: u32, b: u32, count: usize, ef: [u32; 2]) -> Blocker {
        let pinned = |v: u32| {
            matches!(
                self.kind[v as usize],
                VertexKind::Complex | VertexKind::Locked
            )
        };
        let why = |v: u32| -> Blocker {
            match self.kind[v as usize] {
                VertexKind::Seam | VertexKind::Crossing => Blocker::Seam,
                VertexKind::Border | VertexKind::Rim => Blocker::Border,
                VertexKind::Curve => Blocker::NonManifold,
                VertexKind::Locked => Blocker::Locked,
                VertexKind::Manifold => Blocker::WedgePairing,
                VertexKind::Complex => {
                    let (mut around, mut parent, mut classes) =
                        (Vec::new(), Vec::new(), Vec::new());
                    if self.classify(v, &mut around, &mut parent, &mut classes).1 {
                        Blocker::NonManifold
                    } else {
                        Blocker::SeamJunction
                    }
                }
            }
        };
        // An edge with more than two triangles has no edge kind a curve vertex may follow.
        if count > 2 {
            return Blocker::NonManifold;
        }
        let (ka, kb) = (self.kind[a as usize].index(), self.kind[b as usize].index());
        let ab = self.may_land(ka, kb) && self.edge_allows(a, ka, kb, count, ef);
        let ba = self.may_land(kb, ka) && self.edge_allows(b, kb, ka, count, ef);
        if ab || ba {
            // The rules allow it: the wedges along the edge do not pair up.
            return Blocker::WedgePairing;
        }
        match (pinned(a), pinned(b)) {
            (true, false) => why(b),
            (false, true) => why(a),
            // Both pinned: topology outranks seams, seams outrank locks.
            (true, true) => why(a).max(why(b)),
            (false, false) => why(a),
        }
    }

    /// Every live edge by the first rule or check that forbids its collapse now (see
    /// [`crate::SimplifyReport::blocked`]).
    pub(crate) fn census(&self, s: &mut Scratch) -> crate::Refusals {
        let mut out = crate::Refusals::default();
        self.each_live_edge(|v, x, count, ef, plan| match plan {
            None => out.add(self.kind_blocker(v, x, count, ef)),
            Some(plan) => {
                if let Err(refusal) = self.check(&plan, s) {
                    out.add(refusal.blocker());
                }
            }
        });
        out
    }

    /// Calls `f(a, b, triangles, their first two, plan)` for every live edge once, `a < b`, in
    /// vertex order, with its best collapse under the kind rules (`None` when they forbid it).
    pub(crate) fn each_live_edge(
        &self,
        mut f: impl FnMut(u32, u32, usize, [u32; 2], Option<crate::candidate::Plan>),
    ) {
        let mut buf = vec![0.0; self.attr_buf.len()];
        let mut around = Vec::new();
        for v in 0..self.pos.len() as u32 {
            if self.dead[v as usize] {
                continue;
            }
            self.fan_edges(v, &mut around);
            for run in around.chunk_by(|a, b| a.0 == b.0) {
                let x = run[0].0;
                if x < v {
                    continue;
                }
                let ef = crate::candidate::run_faces(run);
                let plan = self.evaluate_on(v, x, run.len(), ef, &mut buf);
                f(v, x, run.len(), ef, plan);
            }
        }
    }
}
