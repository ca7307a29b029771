//! Edge swaps that make way for collapses ([`crate::Stage::Swap`]).
//!
//! Greedy collapsing of a closed surface of genus `g` can get stuck well above the fewest
//! triangles its topology allows: every edge left lies on a 3-cycle that is not a triangle
//! (the link condition refuses it) or would turn a face over. That is the connectivity, not
//! the topology: swapping an interior edge `ab` of triangles `abc`, `bad` for `cd` keeps the
//! topology and changes the connectivity. Here a swap is made only to let one refused
//! collapse through, and only together with it (the swaps and the collapse are one step of the
//! record, so a replay takes all or none): for a collapse refused by the link condition, each
//! shared neighbour `x` of its ends that is not an apex of its triangles is cut off from one
//! end by swapping that end's edge to `x` (when no such cut is allowed, another edge at either
//! end is swapped, which lowers its degree and changes the edges a later cut creates; the
//! three best first swaps are tried in turn); for one refused because a face would turn over
//! or become a sliver, one swap of an edge around its ends is tried. When the collapse still
//! fails, the swaps are undone.
//!
//! A swap is allowed only within the level's error, as [`crate::Stage::Prune`] and
//! [`crate::Stage::Holes`] bound theirs: the height of the tetrahedron `abcd` (the distance
//! between the lines `ab` and `cd`, how far the new surface is from the old) is at most
//! [`crate::SimplifyOptions::max_error`], or without a bound the largest collapse error of the
//! run so far. It keeps the mesh manifold (no edge `cd` may exist already), turns neither new
//! face past the level's normal limit (as for a collapse of that error, see
//! [`crate::Stage::Turn`]) from the face whose slot it takes nor away from that face's
//! input face, makes no sliver, and leaves borders, seams, material borders, twins and
//! complex or locked ends alone.

use glam::DVec3;

use crate::adjacency::slot;
use crate::candidate::{key_of, Plan};
use crate::kinds::VertexKind;
use crate::state::State;
use crate::validity::{cross, quality_of, Refusal, Scratch, DEGENERATE_QUALITY};
use crate::Blocker;

/// At most this many swaps make way for one collapse: one per shared neighbour under the link
/// condition (most refusals have one or two), and one for a face that would turn over.
const MAX_SWAPS_PER_COLLAPSE: usize = 6;

/// A collapse the link condition refuses is tried with each of this many first swaps (the
/// best, then the next ones): a first cut that leads nowhere can block a second.
const FIRST_CHOICES: usize = 3;

/// Two diagonals closer to parallel than this (the sine of their angle) span no tetrahedron
/// whose height can be trusted: the swap is refused.
const MIN_DIAGONAL_SINE: f64 = 1e-9;

/// A swap of interior edge `(a, b)`: triangle `f` runs `a → b` (apex `c`), triangle `g` runs
/// `b → a` (apex `d`); afterwards the two are `(a, d, c)` and `(b, c, d)`: the corner of `f` at
/// `from_f` goes to `d`, that of `g` at `from_g` to `c`, where `(from_f, from_g)` is `(b, a)`
/// (`f` becomes `(a, d, c)`) or `(a, b)` (`f` becomes `(d, b, c)`), whichever passes the face
/// checks, the first if both do.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Swap {
    a: u32,
    b: u32,
    c: u32,
    d: u32,
    f: u32,
    g: u32,
    from_f: u32,
    from_g: u32,
    /// The height of the tetrahedron `abcd`, squared, in diagonals².
    height_sq: f64,
    /// The triangles and wedges of `f` and `g` before the swap (for undoing it).
    old: [([u32; 3], [u32; 3]); 2],
}

impl State<'_> {
    /// The swap of edge `(a, b)` if it is allowed with a height of at most `bound_sq` (see the
    /// module doc).
    pub(crate) fn swap_of(&self, a: u32, b: u32, bound_sq: f64) -> Option<Swap> {
        let pinned = |v: u32| {
            matches!(
                self.kind[v as usize],
                VertexKind::Complex | VertexKind::Locked
            )
        };
        if pinned(a) || pinned(b) {
            return None;
        }
        let (count, [f0, f1]) = self.edge_faces(a, b);
        if count != 2 {
            return None;
        }
        let runs = |f: u32| {
            let t = self.tris[f as usize];
            t[(slot(&t, a) + 1) % 3] == b
        };
        let (f, g) = match (runs(f0), runs(f1)) {
            (true, false) => (f0, f1),
            (false, true) => (f1, f0),
            _ => return None,
        };
        if self.weight(f) != 1 || self.weight(g) != 1 {
            return None;
        }
        // A seam or material border along the edge: its two triangles' corners differ.
        if self.class(f, a) != self.class(g, a) || self.class(f, b) != self.class(g, b) {
            return None;
        }
        let (tf, tg) = (self.tris[f as usize], self.tris[g as usize]);
        let c = tf[3 - slot(&tf, a) - slot(&tf, b)];
        let d = tg[3 - slot(&tg, a) - slot(&tg, b)];
        if c == d || pinned(c) || pinned(d) {
            return None;
        }
        if self
            .faces(c)
            .iter()
            .any(|&h| self.tris[h as usize].contains(&d))
        {
            return None;
        }
        let [pa, pb, pc, pd] = [a, b, c, d].map(|v| self.pos[v as usize]);
        let height_sq = tetrahedron_height_sq(pa, pb, pc, pd)?;
        if height_sq > bound_sq {
            return None;
        }
        let passes = |from_f: u32, from_g: u32| {
            let (mut new_f, mut new_g) = (tf, tg);
            new_f[slot(&tf, from_f)] = d;
            new_g[slot(&tg, from_g)] = c;
            let cos_max_turn = self.cos_max_turn_for(height_sq);
            self.face_swap_ok(f, new_f, cos_max_turn) && self.face_swap_ok(g, new_g, cos_max_turn)
        };
        let (from_f, from_g) = [(b, a), (a, b)].into_iter().find(|&(x, y)| passes(x, y))?;
        let wedges = |h: u32| {
            if self.corners.is_empty() {
                self.tris[h as usize]
            } else {
                self.corners[h as usize]
            }
        };
        Some(Swap {
            a,
            b,
            c,
            d,
            f,
            g,
            from_f,
            from_g,
            height_sq,
            old: [(tf, wedges(f)), (tg, wedges(g))],
        })
    }

    /// Whether live triangle `f` may become `new` (its positions after a swap): no turn past
    /// the normal limit (its cosine `cos_max_turn`: the level's, as a collapse as far from the
    /// surface would have under [`crate::Stage::Turn`]) from where it is, not facing away from
    /// its input face, no sliver (as [`State::face_ok`] checks a moved corner).
    fn face_swap_ok(&self, f: u32, new: [u32; 3], cos_max_turn: f64) -> bool {
        let old = self.tris[f as usize].map(|x| self.pos[x as usize]);
        let new = new.map(|x| self.pos[x as usize]);
        let (n_old, n_new) = (cross(old[0], old[1], old[2]), cross(new[0], new[1], new[2]));
        let (l_old, l_new) = (n_old.length_squared(), n_new.length_squared());
        let scale = (l_old * l_new).sqrt();
        if scale.is_nan() || scale <= 0.0 || n_old.dot(n_new) < cos_max_turn * scale {
            return false;
        }
        let turned = self.turned.get(f as usize).copied().unwrap_or(false);
        let input = self.input_normal(f) * if turned { -1.0 } else { 1.0 };
        if input.dot(n_new) < 0.0 {
            return false;
        }
        let floor = self.min_quality.max(DEGENERATE_QUALITY);
        let q_new = quality_of(new, l_new.sqrt());
        q_new >= floor || q_new >= quality_of(old, l_old.sqrt())
    }

    /// Performs `swap` (from [`State::swap_of`] on the current mesh).
    fn apply_swap(&mut self, w: &Swap) {
        let (f, g) = (w.f as usize, w.g as usize);
        let (sf, sd) = (slot(&self.tris[f], w.from_f), slot(&self.tris[g], w.d));
        let (sg, sc) = (slot(&self.tris[g], w.from_g), slot(&self.tris[f], w.c));
        if !self.corners.is_empty() {
            let (wd, wc) = (self.corners[g][sd], self.corners[f][sc]);
            self.corners[f][sf] = wd;
            self.corners[g][sg] = wc;
        }
        self.tris[f][sf] = w.d;
        self.tris[g][sg] = w.c;
        self.lists.remove(w.from_f, w.f);
        self.add_face(w.d, w.f);
        self.lists.remove(w.from_g, w.g);
        self.add_face(w.c, w.g);
    }

    /// Undoes `swap`, the last swap performed.
    fn undo_swap(&mut self, w: &Swap) {
        let (f, g) = (w.f as usize, w.g as usize);
        (self.tris[f], self.tris[g]) = (w.old[0].0, w.old[1].0);
        if !self.corners.is_empty() {
            (self.corners[f], self.corners[g]) = (w.old[0].1, w.old[1].1);
        }
        self.lists.remove(w.d, w.f);
        self.add_face(w.from_f, w.f);
        self.lists.remove(w.c, w.g);
        self.add_face(w.from_g, w.g);
    }

    /// Adds triangle `f` to `v`'s list.
    fn add_face(&mut self, v: u32, f: u32) {
        let faces: Vec<u32> = self.faces(v).iter().copied().chain([f]).collect();
        self.lists.replace(v, faces.into_iter());
    }

    /// Every live edge whose collapse the kind rules allow but the link condition, a face
    /// turning over or a sliver refuses, as `(cost key, a, b)`, `a < b`, cheapest first.
    fn refused_edges(&self, s: &mut Scratch) -> Vec<(u32, u32, u32)> {
        let mut out = Vec::new();
        self.each_live_edge(|v, x, _, _, plan| {
            if let Some(mut plan) = plan {
                if unblockable(self.check_placed(&mut plan, s)) {
                    out.push((key_of(Some(&plan)), v, x));
                }
            }
        });
        out.sort_unstable();
        out
    }

    /// One round of swaps: every refused edge ([`State::refused_edges`]), cheapest first, whose
    /// ends no earlier step of the round touched, gets the swaps that let its collapse through
    /// and is collapsed (see the module doc). Returns the collapses made.
    pub(crate) fn swap_round(&mut self, s: &mut Scratch) -> usize {
        let bound_sq = self.prune_bound();
        let mut touched = vec![false; self.pos.len()];
        let mut collapses = 0;
        for (_, a, b) in self.refused_edges(s) {
            if self.reached() || self.one_short_without_border() {
                break;
            }
            if self.dead[a as usize] || self.dead[b as usize] {
                continue;
            }
            if touched[a as usize] || touched[b as usize] {
                continue;
            }
            if let Some(k) = self.swap_and_collapse(a, b, bound_sq, s) {
                collapses += 1;
                for &f in self.lists.faces(k) {
                    for v in self.tris[f as usize] {
                        touched[v as usize] = true;
                    }
                }
                touched[a as usize] = true;
                touched[b as usize] = true;
            }
        }
        collapses
    }

    /// The collapse of edge `(a, b)` after the swaps that let it through, if there are such
    /// swaps within `bound_sq` (at most [`MAX_SWAPS_PER_COLLAPSE`]); returns the kept vertex.
    /// Nothing changes otherwise.
    fn swap_and_collapse(&mut self, a: u32, b: u32, bound_sq: f64, s: &mut Scratch) -> Option<u32> {
        (0..FIRST_CHOICES).find_map(|first| self.swap_and_collapse_from(a, b, bound_sq, first, s))
    }

    /// [`State::swap_and_collapse`], taking the `first`-best swap first (by the order of
    /// [`State::cut_shared_neighbour`]) and then the best each time.
    fn swap_and_collapse_from(
        &mut self,
        a: u32,
        b: u32,
        bound_sq: f64,
        first: usize,
        s: &mut Scratch,
    ) -> Option<u32> {
        let mut done: Vec<Swap> = Vec::new();
        let accepted = loop {
            let mut buf = std::mem::take(&mut self.attr_buf);
            let plan = self.evaluate(a, b, &mut buf);
            self.attr_buf = buf;
            let Some(mut plan) = plan else {
                break None;
            };
            let outcome = self.check_placed(&mut plan, s);
            if outcome.is_ok() {
                break (!done.is_empty()).then_some(plan);
            }
            if done.len() == MAX_SWAPS_PER_COLLAPSE {
                break None;
            }
            let next = match outcome {
                Err(Refusal::Invalid(Blocker::LinkCondition)) => {
                    let nth = if done.is_empty() { first } else { 0 };
                    self.cut_shared_neighbour(&plan, bound_sq, nth)
                }
                // Only the link condition's choices branch.
                Err(Refusal::Invalid(Blocker::Flip | Blocker::Quality))
                    if first == 0 || !done.is_empty() =>
                {
                    self.swap_for_faces(a, b, bound_sq, s)
                }
                _ => None,
            };
            match next {
                Some(w) => {
                    self.apply_swap(&w);
                    done.push(w);
                }
                None => break None,
            }
        };
        let Some(plan) = accepted else {
            for w in done.iter().rev() {
                self.undo_swap(w);
            }
            return None;
        };
        // `s` holds the lists of the accepted check.
        for w in &done {
            let (sd, sc) = (
                slot(&self.tris[w.f as usize], w.d),
                slot(&self.tris[w.g as usize], w.c),
            );
            self.record
                .push_swap(w.f, w.from_f, w.d, self.wedge(w.f, sd));
            self.record
                .push_swap(w.g, w.from_g, w.c, self.wedge(w.g, sc));
        }
        self.swaps += done.len();
        self.apply(&plan, s);
        Some(plan.keep)
    }

    /// For a collapse the link condition refuses: the swap, of least height, that cuts one of
    /// its ends off from a shared neighbour that is not an apex of its triangles; when there is
    /// none, the swap of least height of another edge at either end (not to an apex), which
    /// lowers that end's degree and changes the edges a later cut would create. `nth` takes
    /// the `nth` in that order instead (cuts by height, then the others by height).
    fn cut_shared_neighbour(&self, plan: &Plan, bound_sq: f64, nth: usize) -> Option<Swap> {
        let (r, k) = (plan.remove, plan.keep);
        let neighbours = |v: u32| {
            let mut n: Vec<u32> = self
                .faces(v)
                .iter()
                .flat_map(|&f| self.tris[f as usize])
                .filter(|&x| x != v)
                .collect();
            n.sort_unstable();
            n.dedup();
            n
        };
        let apexes: Vec<u32> = self
            .faces(r)
            .iter()
            .map(|&f| self.tris[f as usize])
            .filter(|t| t.contains(&k))
            .flat_map(|t| t.into_iter().filter(|&x| x != r && x != k))
            .collect();
        let (nr, nk) = (neighbours(r), neighbours(k));
        let shared = |x: &u32| nr.binary_search(x).is_ok() && nk.binary_search(x).is_ok();
        let others = |v: u32, n: &[u32]| {
            n.iter()
                .copied()
                .filter(|x| ![r, k].contains(x) && !apexes.contains(x))
                .map(move |x| (v, x))
                .collect::<Vec<_>>()
        };
        let edges: Vec<(u32, u32)> = [others(r, &nr), others(k, &nk)].concat();
        let (cuts, rest): (Vec<_>, Vec<_>) = edges.into_iter().partition(|(_, x)| shared(x));
        let by_height = |edges: Vec<(u32, u32)>| {
            let mut swaps: Vec<Swap> = edges
                .into_iter()
                .filter_map(|(v, x)| self.swap_of(v, x, bound_sq))
                .collect();
            // Stable: ties keep the order of the edges.
            swaps.sort_by(|p, q| p.height_sq.total_cmp(&q.height_sq));
            swaps
        };
        let mut swaps = by_height(cuts);
        swaps.extend(by_height(rest));
        swaps.into_iter().nth(nth)
    }

    /// For a collapse of `(a, b)` refused because a face would turn over or become a sliver:
    /// the swap of least height, of an edge of a triangle at `a` or `b` other than `(a, b)`,
    /// after which the collapse passes. Nothing changes.
    fn swap_for_faces(&mut self, a: u32, b: u32, bound_sq: f64, s: &mut Scratch) -> Option<Swap> {
        let mut edges: Vec<(u32, u32)> = Vec::new();
        for v in [a, b] {
            for &f in self.faces(v) {
                let t = self.tris[f as usize];
                for i in 0..3 {
                    let (x, y) = (t[i], t[(i + 1) % 3]);
                    edges.push((x.min(y), x.max(y)));
                }
            }
        }
        edges.sort_unstable();
        edges.dedup();
        let mut swaps: Vec<Swap> = edges
            .into_iter()
            .filter(|&e| e != (a.min(b), a.max(b)))
            .filter_map(|(x, y)| self.swap_of(x, y, bound_sq))
            .collect();
        swaps.sort_by(|p, q| {
            p.height_sq
                .total_cmp(&q.height_sq)
                .then((p.a.min(p.b), p.a.max(p.b)).cmp(&(q.a.min(q.b), q.a.max(q.b))))
        });
        for w in swaps {
            self.apply_swap(&w);
            let mut buf = std::mem::take(&mut self.attr_buf);
            let plan = self.evaluate(a, b, &mut buf);
            self.attr_buf = buf;
            let passes = plan.is_some_and(|mut plan| self.check_placed(&mut plan, s).is_ok());
            self.undo_swap(&w);
            if passes {
                return Some(w);
            }
        }
        None
    }
}

/// Whether a swap may let a collapse refused this way through.
fn unblockable(outcome: Result<(), Refusal>) -> bool {
    matches!(
        outcome,
        Err(Refusal::Invalid(
            Blocker::LinkCondition | Blocker::Flip | Blocker::Quality
        ))
    )
}

/// The squared height of tetrahedron `abcd` over its two diagonals `ab` and `cd`: the
/// distance between their lines, `6·volume / |ab × cd|`. `None` when they are too close to
/// parallel to span one.
fn tetrahedron_height_sq(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> Option<f64> {
    let (ab, cd) = (b - a, d - c);
    let n = ab.cross(cd);
    let scale = ab.length() * cd.length();
    let l = n.length();
    if l.is_nan() || l <= MIN_DIAGONAL_SINE * scale {
        return None;
    }
    let h = (c - a).dot(n) / l;
    Some(h * h)
}
