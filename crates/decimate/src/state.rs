//! The mesh being simplified, shared by both engines: positions, quadrics, vertex kinds,
//! triangles with their wedges, the per-position triangle lists, attribute quadrics, the
//! collapse record and the stop bookkeeping.
//!
//! Positions are moved to the unit-diagonal frame `(p − min) / diagonal` in f64, so that
//! every error is already relative to the bounding-box diagonal and every tolerance is
//! scale-free. Output positions are kept separately in f32 and only rewritten for vertices that
//! move, so untouched vertices come out bit for bit.

use curvlod_mesh::{Attributes, Mesh, Vec3};
use glam::DVec3;

use crate::adjacency::{slot, FaceLists, DEAD};
use crate::attributes::{assemble, Grown, Layout};
use crate::kinds::VertexKind;
use crate::quadric::Quadric;
use crate::record::CollapseRecord;
use crate::twins::Twins;
use crate::{
    target_triangles, DecimateError, GuidanceForm, Simplified, SimplifyOptions, SimplifyReport,
    StopReason,
};

/// Per-wedge attribute state.
pub(crate) struct AttributeState {
    pub(crate) layout: Layout,
    pub(crate) channels: usize,
    pub(crate) stride: usize,
    pub(crate) weights: Vec<f64>,
    pub(crate) quadrics: Vec<f64>,
    /// The output attributes, updated as wedges change.
    pub(crate) out: Attributes,
}

/// Why candidates were refused since the counts were last reset.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct SweepRefusals {
    pub(crate) error: usize,
    pub(crate) overshoot: usize,
    pub(crate) invalid: usize,
}

/// The shared state (see the module doc).
pub(crate) struct State<'m> {
    pub(crate) mesh: &'m Mesh,
    pub(crate) pos: Vec<DVec3>,
    pub(crate) out_pos: Vec<Vec3>,
    pub(crate) origin: DVec3,
    pub(crate) diagonal: f64,
    pub(crate) quadric: Vec<Quadric>,
    pub(crate) kind: Vec<VertexKind>,
    /// Per-position importance; empty when the curvature weight is 0.
    pub(crate) importance: Vec<f32>,
    pub(crate) lambda: f64,
    pub(crate) guidance: GuidanceForm,
    pub(crate) dead: Vec<bool>,
    pub(crate) tris: Vec<[u32; 3]>,
    /// Per-triangle wedges; empty when attributes are ignored (wedges are positions).
    pub(crate) corners: Vec<[u32; 3]>,
    pub(crate) materials: &'m [u32],
    pub(crate) lists: FaceLists,
    pub(crate) attr: Option<AttributeState>,
    pub(crate) live: usize,
    pub(crate) target: usize,
    pub(crate) max_error_sq: f64,
    pub(crate) cos_max_turn: f64,
    pub(crate) min_quality: f64,
    pub(crate) record: CollapseRecord,
    pub(crate) largest_error_sq: f64,
    pub(crate) collapses: usize,
    pub(crate) refusals: SweepRefusals,
    /// Every refusal of the run, by reason.
    pub(crate) refused: crate::Refusals,
    /// Room for one summed wedge attribute quadric (see [`crate::candidate`]).
    pub(crate) attr_buf: Vec<f64>,
    /// Whether any vertex is a movable border vertex (else no collapse removes one triangle).
    pub(crate) has_border: bool,
    /// Whether collapses may cross seams now ([`crate::Seams`]).
    pub(crate) permissive: bool,
    /// The live triangle count when collapses started crossing seams.
    pub(crate) permissive_from: Option<usize>,
    /// Whether border vertices with several wedges are rim vertices ([`crate::Stage::Rims`]).
    pub(crate) rims: bool,
    /// Whether a plan whose optimal position turns a face over may fall back to an end or the
    /// midpoint ([`State::check_placed`]).
    pub(crate) fallback_placement: bool,
    /// Which triangles [`crate::orient`] turned over (empty when none).
    pub(crate) turned: Vec<bool>,
    /// The twin triangles set aside ([`crate::twins`]).
    pub(crate) twins: Twins,
    /// How many of `live` are twins (of live primaries).
    pub(crate) live_twins: usize,
    /// Whether border vertices may leave their border now ([`crate::Stage::Border`]).
    pub(crate) free_borders: bool,
    /// Whether a face may not face away from the input face it comes from
    /// ([`crate::Stage::Turn`]).
    pub(crate) keep_input_facing: bool,
    /// The ladder stages used so far.
    pub(crate) relaxed: Vec<crate::Relaxation>,
    /// The components pruned so far.
    pub(crate) pruned: crate::Pruned,
    /// Whether bubbles may be removed ([`crate::Stage::Bubbles`]).
    pub(crate) bubbling: bool,
    /// The least bound bubbles go under (squared), on a run started again so that they can
    /// go: the bound they met on the run before ([`crate::Stage::Bubbles`]).
    pub(crate) bubble_floor_sq: f64,
    /// The bubbles removed so far.
    pub(crate) bubbles: crate::Bubbles,
    /// Under [`crate::Stage::Turn`]: the largest error (squared, in diagonals²) of a collapse
    /// whose faces may turn by up to 90°; `None` before the stage.
    pub(crate) turn_bound_sq: Option<f64>,
    /// Under [`crate::Stage::Holes`]: the largest hole that may close (half its bounding-box
    /// diagonal, squared, in diagonals²); `None` before the stage.
    pub(crate) hole_bound_sq: Option<f64>,
    /// The holes closed so far.
    pub(crate) closed_holes: usize,
    /// Whether edges may be swapped to let collapses through ([`crate::Stage::Swap`]).
    pub(crate) swapping: bool,
    /// The edges swapped so far.
    pub(crate) swaps: usize,
    /// [`crate::SimplifyOptions::lock_border`].
    pub(crate) lock_border: bool,
    /// Collapses along non-manifold curves so far.
    pub(crate) curve_collapses: usize,
    /// Per vertex, the part of its quadric that the planes of non-manifold curves make (its own
    /// and those of the vertices merged into it); empty when the input has no such edge.
    /// When a vertex is on no curve any more (the bubbles on it went), it leaves the quadric.
    pub(crate) curve_part: Vec<Quadric>,
    /// Whether handles may be cut ([`crate::Stage::Handles`]).
    pub(crate) cutting: bool,
    /// The handles cut so far.
    pub(crate) handles: usize,
    /// While a cut's collapse is checked: the shared neighbours of its ends that the link
    /// condition lets through ([`crate::handles`]); [`DEAD`] otherwise.
    pub(crate) pinch_apexes: [u32; crate::handles::MAX_PINCHES],
    /// The positions and wedges cuts made, past the input's.
    pub(crate) grown: Grown,
}

/// A disconnected component of the live mesh (see [`State::pieces`]).
pub(crate) struct Piece {
    /// Half its bounding-box diagonal, squared, in diagonals².
    pub(crate) error_sq: f64,
    pub(crate) triangles: usize,
    /// Its live positions, ascending.
    pub(crate) vertices: Vec<u32>,
}

impl<'m> State<'m> {
    pub(crate) fn new(mesh: &'m Mesh, o: &SimplifyOptions) -> Self {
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
        let mut corners = if use_attributes {
            mesh.corners().to_vec()
        } else {
            Vec::new()
        };
        let normals = if use_attributes {
            mesh.attributes().normals.as_deref()
        } else {
            None
        };
        let mut lists = FaceLists::build(n, &tris);
        let twins = Twins::find(&mut tris, &lists, &corners, normals, mesh.wedge_count());
        if !twins.twins.is_empty() {
            lists = FaceLists::build(n, &tris);
        }
        let turned = crate::orient::orient(&mut tris, &mut corners, &lists);
        let target = target_triangles(o.target, mesh.triangle_count());
        let mut state = State {
            mesh,
            out_pos: mesh.positions().to_vec(),
            origin,
            diagonal,
            // Both are filled in parallel below.
            quadric: Vec::new(),
            kind: Vec::new(),
            importance: match &o.guidance {
                Some(g) if g.weight > 0.0 => g.importance.clone(),
                _ => Vec::new(),
            },
            lambda: o.guidance.as_ref().map_or(0.0, |g| g.weight as f64),
            guidance: o.guidance.as_ref().map_or(GuidanceForm::Cost, |g| g.form),
            dead: vec![false; n],
            tris,
            corners,
            materials: mesh.materials(),
            lists,
            attr: None,
            live,
            target,
            max_error_sq: o
                .max_error
                .map_or(f64::INFINITY, |e| (e as f64) * (e as f64)),
            cos_max_turn: (o.max_normal_change_degrees as f64).to_radians().cos(),
            min_quality: o.min_quality as f64,
            record: CollapseRecord::default(),
            largest_error_sq: 0.0,
            collapses: 0,
            refusals: SweepRefusals::default(),
            refused: crate::Refusals::default(),
            attr_buf: Vec::new(),
            has_border: false,
            permissive: o.seams == crate::Seams::Permissive,
            permissive_from: (o.seams == crate::Seams::Permissive).then_some(live),
            rims: false,
            fallback_placement: false,
            free_borders: false,
            keep_input_facing: false,
            relaxed: Vec::new(),
            pruned: crate::Pruned::default(),
            bubbling: false,
            bubble_floor_sq: 0.0,
            bubbles: crate::Bubbles::default(),
            hole_bound_sq: None,
            turn_bound_sq: None,
            closed_holes: 0,
            swapping: false,
            swaps: 0,
            lock_border: o.lock_border,
            curve_collapses: 0,
            curve_part: Vec::new(),
            cutting: false,
            handles: 0,
            pinch_apexes: [DEAD; crate::handles::MAX_PINCHES],
            grown: Grown::default(),
            pos,
            turned,
            live_twins: twins.twins.len(),
            twins,
        };
        state.classify_all(o);
        state.init_quadrics(o.boundary_weight as f64);
        if use_attributes {
            state.init_attributes(o);
        }
        let channels = state.attr.as_ref().map_or(0, |a| a.channels);
        state.record = CollapseRecord::new(mesh.triangle_count(), use_attributes, channels);
        state
    }

    /// How many output triangles live triangle `f` stands for (itself and its twins).
    pub(crate) fn weight(&self, f: u32) -> usize {
        self.twins.weight.get(f as usize).map_or(1, |&w| w as usize)
    }

    /// The live triangles the engines see (`live` without the twins).
    pub(crate) fn live_primaries(&self) -> usize {
        self.live - self.live_twins
    }

    /// The live triangles at `v`.
    pub(crate) fn faces(&self, v: u32) -> &[u32] {
        self.lists.faces(v)
    }

    /// The wedge at slot `s` of triangle `f` (the position itself without attributes).
    pub(crate) fn wedge(&self, f: u32, s: usize) -> u32 {
        if self.corners.is_empty() {
            self.tris[f as usize][s]
        } else {
            self.corners[f as usize][s]
        }
    }

    /// A corner's class: its wedge and its triangle's material. Two classes meeting at an edge
    /// make a seam.
    pub(crate) fn class(&self, f: u32, v: u32) -> (u32, u32) {
        let s = slot(&self.tris[f as usize], v);
        let m = self.materials.get(f as usize).copied().unwrap_or(0);
        (self.wedge(f, s), m)
    }

    /// The number of live triangles on edge `(a, b)` and the two smallest of them, in order.
    pub(crate) fn edge_faces(&self, a: u32, b: u32) -> (usize, [u32; 2]) {
        let (x, y) = if self.lists.len(a) <= self.lists.len(b) {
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

    /// Whether the run should stop because it reached the target.
    pub(crate) fn reached(&self) -> bool {
        self.live <= self.target
    }

    /// Whether one triangle is left to remove and no collapse can remove just one (only a
    /// border collapse does). Counted as an overshoot refusal.
    pub(crate) fn one_short_without_border(&mut self) -> bool {
        let stuck = self.live == self.target + 1 && !self.has_border;
        if stuck {
            self.refusals.overshoot += 1;
            self.refused.add(crate::Blocker::Overshoot);
        }
        stuck
    }

    /// From now on collapses may cross seams: every vertex is classified again with the
    /// permissive rules (see [`crate::Seams::Auto`]). False, and nothing changed, when no
    /// vertex is a crossing vertex under them (no seams off the borders).
    pub(crate) fn go_permissive(&mut self, o: &SimplifyOptions) -> bool {
        self.permissive = true;
        self.classify_all(o);
        if self.kind.contains(&VertexKind::Crossing) {
            self.permissive_from = Some(self.live);
            true
        } else {
            self.permissive = false;
            false
        }
    }

    /// From now on border vertices with several wedges may move along their border
    /// ([`crate::Stage::Rims`]): every vertex is classified again. False, and nothing changed,
    /// when no vertex is a rim vertex.
    fn go_rims(&mut self, o: &SimplifyOptions) -> bool {
        let before = (self.kind.clone(), self.has_border);
        self.rims = true;
        self.classify_all(o);
        if self.kind.contains(&VertexKind::Rim) {
            true
        } else {
            self.rims = false;
            (self.kind, self.has_border) = before;
            false
        }
    }

    /// Every surviving input triangle in input order, with its input winding: its index, its
    /// positions and its wedges (its positions again without attributes). A twin follows its
    /// primary ([`crate::twins`]).
    fn output_faces(&self) -> Vec<(usize, [u32; 3], [u32; 3])> {
        let use_wedges = !self.corners.is_empty();
        let turned = |f: usize| self.turned.get(f).copied().unwrap_or(false);
        let current = |f: usize| {
            let t = crate::orient::unturn(self.tris[f], turned(f));
            let c = if use_wedges {
                crate::orient::unturn(self.corners[f], turned(f))
            } else {
                t
            };
            (t, c)
        };
        let mut twins = self.twins.twins.iter().peekable();
        let mut out = Vec::with_capacity(self.live);
        for f in 0..self.tris.len() {
            if let Some(tw) = twins.next_if(|tw| tw.face as usize == f) {
                let p = tw.primary as usize;
                if self.tris[p][0] == DEAD {
                    continue;
                }
                let (pt, _) = current(p);
                let t = tw.map.map(|i| pt[i as usize]);
                let c = if use_wedges {
                    self.mesh.corners()[f].map(|w| self.twins.find_wedge(w))
                } else {
                    t
                };
                out.push((f, t, c));
            } else if self.tris[f][0] != DEAD {
                let (t, c) = current(f);
                out.push((f, t, c));
            }
        }
        out
    }

    /// Relaxes the rule of ladder stage `stage` (not [`crate::Stage::Prune`], see
    /// [`State::prune`]); false, and nothing changed, when there is nothing to relax.
    pub(crate) fn relax(&mut self, stage: crate::Stage, o: &SimplifyOptions) -> bool {
        use crate::Stage;
        match stage {
            Stage::Seams => !self.permissive && self.go_permissive(o),
            Stage::Turn => {
                // Only a turn past 90° (the face turned over) is refused now, in collapses
                // within the level's error (see `cos_max_turn_for`).
                let relaxed = self.cos_max_turn > 0.0 && self.turn_bound_sq.is_none();
                if relaxed {
                    self.turn_bound_sq = Some(self.prune_bound());
                }
                // Turns of up to 90° add up: no face may end up facing away from its input.
                self.keep_input_facing |= relaxed;
                relaxed
            }
            Stage::Holes => {
                // Only a vertex on a border (or where borders meet) can be on a hole.
                let relaxed = self.hole_bound_sq.is_none()
                    && self
                        .kind
                        .iter()
                        .any(|k| matches!(k, VertexKind::Border | VertexKind::Complex));
                if relaxed {
                    self.hole_bound_sq = Some(self.prune_bound());
                }
                relaxed
            }
            Stage::Border => {
                let relaxed = !self.free_borders && self.kind.contains(&VertexKind::Border);
                self.free_borders |= relaxed;
                relaxed
            }
            Stage::Place => {
                let relaxed = !self.fallback_placement;
                self.fallback_placement = true;
                relaxed
            }
            Stage::Rims => !self.rims && self.attr.is_some() && self.go_rims(o),
            Stage::Swap => !std::mem::replace(&mut self.swapping, true),
            Stage::Bubbles => !std::mem::replace(&mut self.bubbling, true),
            // A cut copies wedges, which twins' wedge lists do not follow.
            Stage::Handles => {
                self.twins.parent.is_empty() && !std::mem::replace(&mut self.cutting, true)
            }
            Stage::Prune => false,
        }
    }

    /// The largest error a pruned component may have: the error bound, or without one the
    /// largest collapse error so far (squared, in diagonals²).
    pub(crate) fn prune_bound(&self) -> f64 {
        if self.max_error_sq.is_finite() {
            self.max_error_sq
        } else {
            self.largest_error_sq
        }
    }

    /// The components of the live mesh that may be pruned under `bound_sq`: every one but the
    /// largest (most triangles, the first on ties) whose error is at most `bound_sq`, smallest
    /// error first (ties by first vertex).
    pub(crate) fn pieces(&self, bound_sq: f64) -> Vec<Piece> {
        let n = self.pos.len();
        let mut parent: Vec<u32> = (0..n as u32).collect();
        fn root(p: &mut [u32], mut x: u32) -> u32 {
            while p[x as usize] != x {
                let up = p[p[x as usize] as usize];
                p[x as usize] = up;
                x = up;
            }
            x
        }
        for t in self.tris.iter().filter(|t| t[0] != DEAD) {
            for k in 1..3 {
                let (a, b) = (root(&mut parent, t[0]), root(&mut parent, t[k]));
                // The smaller index becomes the root, so roots do not depend on the order.
                parent[a.max(b) as usize] = a.min(b);
            }
        }
        let mut index = vec![u32::MAX; n];
        let mut pieces: Vec<Piece> = Vec::new();
        let mut boxes: Vec<(DVec3, DVec3)> = Vec::new();
        for v in 0..n as u32 {
            if self.dead[v as usize] || self.faces(v).is_empty() {
                continue;
            }
            let r = root(&mut parent, v) as usize;
            if index[r] == u32::MAX {
                index[r] = pieces.len() as u32;
                pieces.push(Piece {
                    error_sq: 0.0,
                    triangles: 0,
                    vertices: Vec::new(),
                });
                boxes.push((DVec3::INFINITY, DVec3::NEG_INFINITY));
            }
            let i = index[r] as usize;
            pieces[i].vertices.push(v);
            let p = self.pos[v as usize];
            boxes[i] = (boxes[i].0.min(p), boxes[i].1.max(p));
        }
        for (f, t) in self.tris.iter().enumerate().filter(|(_, t)| t[0] != DEAD) {
            let r = root(&mut parent, t[0]) as usize;
            pieces[index[r] as usize].triangles += self.weight(f as u32);
        }
        for (piece, (lo, hi)) in pieces.iter_mut().zip(&boxes) {
            piece.error_sq = ((*hi - *lo).length() * 0.5).powi(2);
        }
        let largest = pieces
            .iter()
            .enumerate()
            .max_by_key(|(i, p)| (p.triangles, std::cmp::Reverse(*i)))
            .map(|(i, _)| i);
        let mut out: Vec<Piece> = pieces
            .into_iter()
            .enumerate()
            .filter(|&(i, ref p)| Some(i) != largest && p.error_sq <= bound_sq)
            .map(|(_, p)| p)
            .collect();
        out.sort_by(|a, b| {
            a.error_sq
                .total_cmp(&b.error_sq)
                .then(a.vertices[0].cmp(&b.vertices[0]))
        });
        out
    }

    /// Removes the components [`State::pieces`] gives under `bound_sq`, smallest first, each
    /// as long as it leaves at least the target; records each one (its positions merged into its
    /// first, see [`crate::Collapse::pruned`]). Returns the triangles removed.
    pub(crate) fn prune(&mut self, bound_sq: f64) -> usize {
        let from = self.live;
        for piece in self.pieces(bound_sq) {
            if self.live < self.target + piece.triangles {
                continue;
            }
            for &v in &piece.vertices {
                for i in 0..self.lists.len(v) {
                    let f = self.lists.faces(v)[i] as usize;
                    if self.tris[f][0] != DEAD {
                        // A triangle stands for itself and its twins ([`crate::twins`]).
                        self.live -= self.weight(f as u32);
                        self.live_twins -= self.weight(f as u32) - 1;
                        self.tris[f] = [DEAD; 3];
                    }
                }
            }
            for &v in &piece.vertices {
                self.lists.clear(v);
                self.dead[v as usize] = true;
            }
            let keep = piece.vertices[0];
            let error = piece.error_sq.sqrt() as f32;
            for &v in &piece.vertices[1..] {
                self.record
                    .push_pruned(v, keep, self.out_pos[keep as usize], self.live, error);
            }
            self.largest_error_sq = self.largest_error_sq.max(piece.error_sq);
            self.pruned.components += 1;
            self.pruned.triangles += piece.triangles;
        }
        let removed = from - self.live;
        if removed > 0 && !self.relaxed.iter().any(|r| r.stage == crate::Stage::Prune) {
            self.relaxed.push(crate::Relaxation {
                stage: crate::Stage::Prune,
                from_triangles: from,
            });
        }
        removed
    }

    /// The output mesh and the report.
    pub(crate) fn finish(self, blocked: crate::Refusals) -> Result<Simplified, DecimateError> {
        let stop = if self.live <= self.target {
            StopReason::TargetReached
        } else if self.refusals.error > 0 {
            StopReason::ErrorBound
        } else if self.refusals.overshoot > 0 {
            StopReason::WouldOvershoot
        } else {
            StopReason::NothingCollapsible
        };
        let faces = self.output_faces();
        let mesh = assemble(
            self.mesh,
            &self.out_pos,
            self.attr.as_ref().map(|a| &a.out),
            &self.grown,
            faces.into_iter(),
        )?;
        let topology_floor = (stop != StopReason::TargetReached).then(|| mesh.triangle_floor());
        Ok(Simplified {
            report: SimplifyReport {
                topology_floor,
                input_triangles: self.mesh.triangle_count(),
                target_triangles: self.target,
                triangles: mesh.triangle_count(),
                collapses: self.collapses,
                max_error: self.largest_error_sq.sqrt(),
                stop,
                refused: self.refused,
                permissive_from: self.permissive_from,
                relaxed: self.relaxed,
                pruned: self.pruned,
                bubbles: self.bubbles,
                closed_holes: self.closed_holes,
                swaps: self.swaps,
                handles: self.handles,
                blocked,
                reoriented: self.turned.iter().filter(|&&t| t).count(),
                double_sided: self.twins.double_sided,
                duplicates: self.twins.duplicates,
            },
            mesh,
            record: self.record,
        })
    }
}
