//! Performing a checked collapse on the shared state: the triangles on the edge retire, the
//! removed vertex's other triangles (and their wedges) move to the kept vertex, the quadrics
//! add up, the kept vertex and its wedges take their new position and attributes, and the
//! collapse goes into the record. What an engine keeps on top of this (a queue, candidate
//! lists) it updates itself afterwards.

use crate::adjacency::{slot, DEAD};
use crate::candidate::{At, Plan};
use crate::kinds::VertexKind;
use crate::quadric::optimal_attributes;
use crate::state::State;
use crate::validity::{Refusal, Scratch};

impl State<'_> {
    /// Checks `plan` on the current mesh and performs it; counts the refusal otherwise.
    pub(crate) fn try_collapse(&mut self, plan: &mut Plan, s: &mut Scratch) -> bool {
        match self.check_placed(plan, s) {
            Ok(()) => {
                self.apply(plan, s);
                true
            }
            Err(refusal) => {
                self.count_refusal(refusal);
                false
            }
        }
    }

    pub(crate) fn count_refusal(&mut self, refusal: Refusal) {
        self.refused.add(refusal.blocker());
        match refusal {
            Refusal::Error => self.refusals.error += 1,
            Refusal::Overshoot => self.refusals.overshoot += 1,
            Refusal::Invalid(_) => self.refusals.invalid += 1,
        }
    }

    /// Performs `plan`, which [`State::check`] accepted with the same `s`.
    pub(crate) fn apply(&mut self, plan: &Plan, s: &mut Scratch) {
        let (r, k) = (plan.remove, plan.keep);
        let closing =
            (self.free_borders || self.hole_bound_sq.is_some()) && self.closes_a_hole(r, k);
        // A vertex moving along a non-manifold curve.
        let on_curve = self.kind[r as usize] == VertexKind::Curve;
        self.retire_edge_triangles(r, k, s);
        self.repoint_triangles(plan, s);
        // The kept vertex's list: its own survivors, then the removed vertex's. The triangles
        // both lists shared were on the edge and are dead now.
        let tris = &self.tris;
        let survivors = s
            .faces_k
            .iter()
            .chain(&s.faces_r)
            .copied()
            .filter(|&f| tris[f as usize][0] != DEAD);
        self.lists.replace(k, survivors);
        self.lists.clear(r);
        let q = self.quadric[r as usize];
        self.quadric[k as usize].add(&q);
        if !self.curve_part.is_empty() {
            let c = self.curve_part[r as usize];
            self.curve_part[k as usize].add(&c);
        }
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
        self.merge_wedges(plan, s);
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
        if closing {
            self.closed_holes += 1;
        }
        if on_curve {
            self.curve_collapses += 1;
            // The sheets that met at the edge may have come apart or vanished (a fin's last
            // triangle): the vertices around are classified again, curve ends too.
            self.reclassify_around(k, true, true);
        } else if self.free_borders || closing {
            self.reclassify_around(k, closing && self.hole_bound_sq.is_some(), false);
        }
    }

    /// Whether collapsing `r → k` closes a hole of three edges ([`State::closes_hole`]).
    fn closes_a_hole(&self, r: u32, k: u32) -> bool {
        self.edge_faces(r, k).0 == 1
            && self.faces(r).iter().any(|&f| {
                let t = self.tris[f as usize];
                !t.contains(&k) && t.iter().any(|&c| c != r && self.closes_hole(r, k, c))
            })
    }

    /// Under [`crate::Stage::Border`] a collapse can move the border onto an interior vertex,
    /// and under it or [`crate::Stage::Holes`] close a hole: the kept vertex and its neighbours
    /// of border or manifold kind (and, after closing a hole, of complex kind: where holes met)
    /// are classified again. After a collapse along a non-manifold curve (`curve`), complex
    /// and curve vertices too; a vertex that comes out on a
    /// border is then locked under [`crate::SimplifyOptions::lock_border`], as
    /// [`State::classify_all`] locks it, and counts for [`State::has_border`].
    fn reclassify_around(&mut self, k: u32, complex_too: bool, curve: bool) {
        let (mut around, mut parent, mut classes) = (Vec::new(), Vec::new(), Vec::new());
        let mut near: Vec<u32> = self
            .faces(k)
            .iter()
            .flat_map(|&f| self.tris[f as usize])
            .collect();
        near.sort_unstable();
        near.dedup();
        for v in near {
            let kind = self.kind[v as usize];
            if matches!(kind, VertexKind::Border | VertexKind::Manifold)
                || (complex_too && matches!(kind, VertexKind::Complex | VertexKind::Curve))
            {
                let mut new = self.classify(v, &mut around, &mut parent, &mut classes).0;
                if curve && matches!(new, VertexKind::Border | VertexKind::Rim) {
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

    /// Retires the triangles on edge `(r, k)` and drops them from their apexes' lists.
    fn retire_edge_triangles(&mut self, r: u32, k: u32, s: &Scratch) {
        for &f in &s.faces_r {
            let t = self.tris[f as usize];
            if !t.contains(&k) {
                continue;
            }
            for &x in &t {
                if x != r && x != k {
                    self.lists.remove(x, f);
                }
            }
            self.live -= self.weight(f);
            self.live_twins -= self.weight(f) - 1;
            self.tris[f as usize] = [DEAD; 3];
        }
    }

    /// Re-points the removed vertex's surviving triangles (and their wedges) at the kept one.
    fn repoint_triangles(&mut self, plan: &Plan, s: &Scratch) {
        let (r, k) = (plan.remove, plan.keep);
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
    }

    /// Adds each removed wedge's attribute quadric into its kept partner, gives the kept wedge
    /// its optimal attributes at the new position, and records them.
    fn merge_wedges(&mut self, plan: &Plan, s: &mut Scratch) {
        let Some(attr) = &mut self.attr else {
            return;
        };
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
            // What was stored (normals renormalized), bit for bit, is what a replay writes
            // (`gather` would normalize the normal once more, in f64).
            attr.layout.stored(&attr.out, wk, &mut s.values_f32);
            self.record.push_pair(wr as u32, wk as u32, &s.values_f32);
        }
        if self.twins.parent.is_empty() {
            return;
        }
        // The twin wedges follow, with the kept wedges' final attributes.
        for &[wr, wk] in &plan.pairs[..plan.npairs] {
            if let Some(attr) = &self.attr {
                attr.layout.gather(&attr.out, wk as usize, &mut s.values);
            }
            for (o, v) in s.values_f32.iter_mut().zip(&s.values) {
                *o = *v as f32;
            }
            let values = std::mem::take(&mut s.values_f32);
            let mut buf = std::mem::take(&mut s.twin_values);
            self.merge_twin_wedges(wr, wk, &values, &mut buf);
            s.values_f32 = values;
            s.twin_values = buf;
        }
    }
}
