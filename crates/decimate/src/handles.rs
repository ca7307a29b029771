//! Cutting handles thinner than the level's error ([`crate::Stage::Handles`]).
//!
//! A closed surface of genus `g` stops where every edge left lies on a 3-cycle that is not a
//! triangle: the link condition refuses to collapse it, since that would pinch the surface.
//! Edge swaps ([`crate::Stage::Swap`]) remove the 3-cycles that only the connectivity made;
//! the ones that go around a handle (a bar's cross-section, a through-hole's rim) no swap can
//! remove, and the surface stops far above the target (a CAD part of genus 9 at 94 triangles
//! of its 74). Here such a handle is cut where it is thinner than the level's error.
//!
//! A cut is one collapse and some splits. Edge `(a, b)` of two triangles whose ends share
//! neighbours `c₁ … c_m` besides its triangles' apexes (each cycle `a b cᵢ` goes around a
//! handle) collapses through the link condition: the surface is pinched at each edge
//! `(v, cᵢ)`, which now has four triangles, two from each side of its cycle, and `v`'s link is
//! a closed walk through each `cᵢ` twice. Then `v` splits into closed fans: at each `cᵢ` the
//! two arcs of the walk that arrive are joined to the two that leave, one way or the other,
//! so that the walk falls apart into simple cycles (`m + 1` of them when the cycles lie side
//! by side, fewer when they cross), one fan and one copy of `v` each. Each `cᵢ` then splits
//! into one copy per cycle of its own link (one or two). The result is a manifold again, with
//! two triangles fewer, as after any collapse, and χ higher by the copies made: the genus
//! drops by half that. The copies start where `v` and `cᵢ` are, each with the quadric of the
//! vertex it came from, and the collapses that follow move the sides apart.
//!
//! A cut is allowed when half the length of `(a, b)` (the most the cycle's sides move to meet)
//! and the collapse's error are within the level's error, as [`crate::Stage::Prune`] bounds a
//! pruned piece (so that cuts do not raise the bound they are held to), and the collapse
//! passes every other check (faces turning over, slivers, the error bound). Only
//! vertices of one closed fan and one wedge take part (no border, seam, curve or twin), and
//! the thinnest handles go first. A cut must leave the surface one piece: a cycle that
//! separates it (a thin neck) removes no handle, and the two closed pieces would each need
//! four triangles at least. Only after pruning, and when the piece it cuts off is smaller
//! than the rest and within the level's error, does such a cut go ahead, the piece pruned at
//! once.

use crate::adjacency::{slot, DEAD};
use crate::kinds::VertexKind;
use crate::state::State;
use crate::validity::Scratch;

/// The most shared neighbours a cut goes through (each a handle).
pub(crate) const MAX_PINCHES: usize = 4;

/// A handle that can be cut: edge `(a, b)` whose ends share `c[..pinches]` besides the apexes
/// of its two triangles, `width_sq` a quarter of its length squared (in diagonals²).
#[derive(Clone, Copy, Debug)]
struct Handle {
    width_sq: f64,
    a: u32,
    b: u32,
    c: [u32; MAX_PINCHES],
    pinches: usize,
}

/// The triangles that move to new copies in a cut: per copy of the collapse's kept vertex, its
/// fan; per shared neighbour, the fan that moves to its copy.
struct Sides {
    kept: Vec<Vec<u32>>,
    pinched: Vec<(u32, Vec<u32>)>,
}

impl State<'_> {
    /// Whether `v` may take part in a cut: alive, one closed fan with one wedge, and every
    /// triangle at it stands for one output triangle.
    fn cuttable(&self, v: u32) -> bool {
        !self.dead[v as usize]
            && self.kind[v as usize] == VertexKind::Manifold
            && self.faces(v).iter().all(|&f| self.weight(f) == 1)
    }

    /// The neighbours of `v`, ascending.
    fn neighbours(&self, v: u32, out: &mut Vec<u32>) {
        out.clear();
        for &f in self.faces(v) {
            out.extend(self.tris[f as usize].iter().filter(|&&x| x != v));
        }
        out.sort_unstable();
        out.dedup();
    }

    /// The handle at edge `(a, b)` with neighbour lists `na`, `nb`, if it is one (see the
    /// module doc), whatever its width.
    fn handle_at(&self, a: u32, b: u32, na: &[u32], nb: &[u32]) -> Option<Handle> {
        let (count, ef) = self.edge_faces(a, b);
        if count != 2 {
            return None;
        }
        let apex = |f: u32| {
            let t = self.tris[f as usize];
            t[3 - slot(&t, a) - slot(&t, b)]
        };
        let apexes = [apex(ef[0]), apex(ef[1])];
        let mut c = [DEAD; MAX_PINCHES];
        let mut pinches = 0;
        for &x in na {
            if nb.binary_search(&x).is_err() || apexes.contains(&x) {
                continue;
            }
            if pinches == MAX_PINCHES
                || !self.cuttable(x)
                || self.edge_faces(a, x).0 != 2
                || self.edge_faces(b, x).0 != 2
            {
                return None;
            }
            c[pinches] = x;
            pinches += 1;
        }
        let width_sq = 0.25 * self.pos[a as usize].distance_squared(self.pos[b as usize]);
        (pinches > 0).then_some(Handle {
            width_sq,
            a,
            b,
            c,
            pinches,
        })
    }

    /// Every handle of width at most `bound_sq`, thinnest first (ties by vertex).
    fn handles_within(&self, bound_sq: f64) -> Vec<Handle> {
        // Neighbour lists, made when first needed (as the far end of an earlier edge, or here).
        let mut lists: Vec<Option<Vec<u32>>> = vec![None; self.pos.len()];
        let mut out = Vec::new();
        for a in 0..self.pos.len() as u32 {
            if !self.cuttable(a) {
                continue;
            }
            let na = lists[a as usize].take().unwrap_or_else(|| {
                let mut na = Vec::new();
                self.neighbours(a, &mut na);
                na
            });
            for &b in &na {
                if b <= a || !self.cuttable(b) {
                    continue;
                }
                let width_sq = 0.25 * self.pos[a as usize].distance_squared(self.pos[b as usize]);
                if width_sq > bound_sq {
                    continue;
                }
                let nb = lists[b as usize].get_or_insert_with(|| {
                    let mut nb = Vec::new();
                    self.neighbours(b, &mut nb);
                    nb
                });
                if let Some(h) = self.handle_at(a, b, &na, nb) {
                    out.push(h);
                }
            }
        }
        out.sort_by(|x, y| {
            x.width_sq
                .total_cmp(&y.width_sq)
                .then(x.a.cmp(&y.a))
                .then(x.b.cmp(&y.b))
        });
        out
    }

    /// Cuts up to `limit` handles within `bound_sq`, thinnest first (see the module doc); with
    /// `pruning` (pieces within the bound may go, [`crate::Stage::Prune`]) a cut may also cut
    /// off a piece within the bound, which then goes. Returns how many cuts were made.
    pub(crate) fn cut_handles(
        &mut self,
        bound_sq: f64,
        limit: usize,
        pruning: bool,
        s: &mut Scratch,
    ) -> usize {
        let mut cut = 0;
        for h in self.handles_within(bound_sq) {
            if cut == limit || self.reached() || self.one_short_without_border() {
                break;
            }
            if self.cut_handle(h, bound_sq, pruning, s) {
                cut += 1;
            }
        }
        cut
    }

    /// Cuts handle `h` if it still is one (an earlier cut may have changed it) and its
    /// collapse passes the checks, its error within `bound_sq` too; a cut that cuts off a
    /// piece only with `pruning`, the piece then pruned.
    fn cut_handle(&mut self, h: Handle, bound_sq: f64, pruning: bool, s: &mut Scratch) -> bool {
        let pinched = &h.c[..h.pinches];
        if ![h.a, h.b].iter().chain(pinched).all(|&v| self.cuttable(v)) {
            return false;
        }
        let (mut na, mut nb) = (Vec::new(), Vec::new());
        self.neighbours(h.a, &mut na);
        self.neighbours(h.b, &mut nb);
        if self
            .handle_at(h.a, h.b, &na, &nb)
            .is_none_or(|now| now.c != h.c)
        {
            return false;
        }
        let mut buf = std::mem::take(&mut self.attr_buf);
        let plan = self.evaluate(h.a, h.b, &mut buf);
        self.attr_buf = buf;
        let Some(mut plan) = plan else {
            return false;
        };
        plan.error_sq = plan.error_sq.max(h.width_sq);
        if plan.error_sq > bound_sq {
            return false;
        }
        let Some(sides) = self.pinch_sides(plan.remove, plan.keep, pinched) else {
            return false;
        };
        let Some(split) = self.splits_off(plan.remove, plan.keep, &sides, bound_sq) else {
            return false;
        };
        if split && !pruning {
            return false;
        }
        self.pinch_apexes = h.c;
        let passed = self.check_placed(&mut plan, s);
        self.pinch_apexes = [DEAD; MAX_PINCHES];
        if passed.is_err() {
            return false;
        }
        let error = plan.error_sq.sqrt() as f32;
        let first_entry = self.record.collapses().len();
        self.apply(&plan, s);
        let v = plan.keep;
        let mut touched: Vec<u32> = vec![v];
        for fan in &sides.kept {
            touched.push(self.split_off(v, fan, error));
        }
        for (c, fan) in &sides.pinched {
            touched.push(*c);
            touched.push(self.split_off(*c, fan, error));
        }
        let (mut around, mut parent, mut classes) = (Vec::new(), Vec::new(), Vec::new());
        for x in touched {
            self.kind[x as usize] = self.classify(x, &mut around, &mut parent, &mut classes).0;
        }
        // The collapse leaves χ as it was (two triangles, three edges and one vertex go, the
        // edges to the pinched vertices merging and splitting again), and every copy adds a
        // vertex: χ rises by the copies made, and χ = 2·pieces − 2·genus, so the genus drops
        // by half that, less the piece split off.
        let copies = sides.kept.len() + sides.pinched.len();
        debug_assert_eq!(copies % 2, 0);
        self.handles += (copies / 2).saturating_sub(usize::from(split));
        if split {
            // The piece goes with the cut: one step of the record, so that no level holds it
            // cut off but not yet gone.
            self.prune(bound_sq);
            self.record.one_step_from(first_entry, self.live);
        }
        true
    }

    /// For a collapse `r → k` pinched at `pinched`: the triangles that move to copies (see
    /// [`Sides`]). Once `r`'s triangles are `k`'s and the edge's are gone, `k`'s link (the
    /// edges opposite it, in winding order) is a closed walk through each of `pinched` twice:
    /// at each, the two arcs that arrive are joined to the two that leave one way or the other
    /// (the first way that works, in a fixed order), so that the walk falls apart into simple
    /// cycles, one fan each (the first stays at `k`). Each of `pinched` then splits into one
    /// copy per cycle of its own link, once the copies of `k` in it are told apart (one or
    /// two cycles; the first stays). `None` when no joining gives simple cycles.
    fn pinch_sides(&self, r: u32, k: u32, pinched: &[u32]) -> Option<Sides> {
        let at_k = |x: u32| if x == r { k } else { x };
        let tri = |f: u32| self.tris[f as usize].map(at_k);
        let mut faces: Vec<u32> = self
            .faces(k)
            .iter()
            .chain(self.faces(r))
            .copied()
            .filter(|&f| {
                let t = self.tris[f as usize];
                !(t.contains(&r) && t.contains(&k))
            })
            .collect();
        faces.sort_unstable();
        faces.dedup();
        let link = link_of(&faces, tri, k, |x, _| x)?;
        let fans_k =
            (0..1u32 << pinched.len()).find_map(|ways| split_link(&link, pinched, ways))?;
        // Around each pinched vertex, `k` stands for the copy whose fan holds the triangle.
        let copy_of = |f: u32| {
            let i = fans_k.iter().position(|fan| fan.contains(&f)).unwrap_or(0);
            DEAD - i as u32
        };
        let mut moving = Vec::new();
        for &c in pinched {
            let around = self.faces(c);
            let link_c = link_of(around, tri, c, |x, f| if x == k { copy_of(f) } else { x })?;
            let fans = split_link(&link_c, &[], 0)?;
            moving.extend(fans.into_iter().skip(1).map(|fan| (c, fan)));
        }
        Some(Sides {
            kept: fans_k[1..].to_vec(),
            pinched: moving,
        })
    }

    /// What the cut `sides` of collapse `r → k` does to the surface's pieces: `Some(false)`
    /// when it stays one piece (every fan that moves to a copy is still reached from the fan
    /// that stays, through shared vertices: a breadth-first walk over the triangles as the cut
    /// leaves them), `Some(true)` when it splits off a piece within `bound_sq` (half its
    /// bounding-box diagonal, squared, as [`crate::Stage::Prune`] measures a piece, which then
    /// prunes it) with fewer triangles than the rest and than the run has left above its
    /// target, `None` otherwise. A cycle that separates its surface
    /// (a thin neck) is not a handle: cutting it makes two closed pieces, each with its own
    /// floor of four triangles, unless one of them is small enough to go.
    fn splits_off(&self, r: u32, k: u32, sides: &Sides, bound_sq: f64) -> Option<bool> {
        // The triangles that move to a copy, with the vertex they leave and the copy's name
        // (`DEAD - i`, no vertex's index).
        let mut copies: Vec<(u32, u32, u32)> = Vec::new();
        for (i, fan) in sides.kept.iter().enumerate() {
            copies.extend(fan.iter().map(|&f| (f, k, DEAD - i as u32 - 1)));
        }
        let base = sides.kept.len() as u32 + 1;
        for (i, (c, fan)) in sides.pinched.iter().enumerate() {
            copies.extend(fan.iter().map(|&f| (f, *c, DEAD - base - i as u32)));
        }
        copies.sort_unstable();
        let name = |f: u32, x: u32| {
            let x = if x == r { k } else { x };
            let i = copies.partition_point(|e| (e.0, e.1) < (f, x));
            match copies.get(i) {
                Some(&(g, y, copy)) if g == f && y == x => copy,
                _ => x,
            }
        };
        let gone = |f: u32| {
            let t = self.tris[f as usize];
            t[0] == DEAD || (t.contains(&r) && t.contains(&k))
        };
        let mut seen = vec![false; self.tris.len()];
        // Marks and returns the triangles reached from `first`.
        let walk = |first: u32, seen: &mut Vec<bool>| {
            let mut reached = vec![first];
            seen[first as usize] = true;
            let mut next = 0;
            while let Some(&f) = reached.get(next) {
                next += 1;
                for x in self.tris[f as usize] {
                    let named = name(f, x);
                    let x = if x == r { k } else { x };
                    let at_r: &[u32] = if x == k { self.faces(r) } else { &[] };
                    for &g in self.faces(x).iter().chain(at_r) {
                        if !seen[g as usize] && !gone(g) && name(g, x) == named {
                            seen[g as usize] = true;
                            reached.push(g);
                        }
                    }
                }
            }
            reached
        };
        let first = *self.faces(k).iter().find(|&&f| {
            !gone(f) && name(f, k) == k && !sides.pinched.iter().any(|p| p.1.contains(&f))
        })?;
        let rest = walk(first, &mut seen).len();
        let fans = sides.kept.iter().chain(sides.pinched.iter().map(|p| &p.1));
        let cut_off: Vec<u32> = fans
            .filter(|fan| !seen[fan[0] as usize])
            .map(|fan| fan[0])
            .collect();
        if cut_off.is_empty() {
            return Some(false);
        }
        // The piece cut off (one: the cut pinches at one edge, so it splits one piece in two
        // at most).
        let piece = walk(cut_off[0], &mut seen);
        if cut_off.iter().any(|&f| !seen[f as usize])
            || piece.len() >= rest
            || self.live < self.target + 2 + piece.len()
        {
            return None;
        }
        let (mut lo, mut hi) = (
            glam::DVec3::splat(f64::INFINITY),
            glam::DVec3::splat(f64::NEG_INFINITY),
        );
        for &f in &piece {
            for x in self.tris[f as usize] {
                let p = self.pos[if x == r { k } else { x } as usize];
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        (0.25 * lo.distance_squared(hi) <= bound_sq).then_some(true)
    }

    /// Moves triangles `moving` of `v` to a new copy of `v` (with its quadric, kind,
    /// importance and, with attributes, a copy of its one wedge on those triangles) and
    /// records the split (see [`crate::record::CollapseRecord::push_split`]). Returns the
    /// copy.
    fn split_off(&mut self, v: u32, moving: &[u32], error: f32) -> u32 {
        let (vi, new) = (v as usize, self.pos.len() as u32);
        self.pos.push(self.pos[vi]);
        self.out_pos.push(self.out_pos[vi]);
        self.quadric.push(self.quadric[vi]);
        self.kind.push(self.kind[vi]);
        self.dead.push(false);
        if !self.importance.is_empty() {
            self.importance.push(self.importance[vi]);
        }
        if !self.curve_part.is_empty() {
            self.curve_part.push(self.curve_part[vi]);
        }
        let source = self.grown.source_of(new, v);
        self.grown.vertex_source.push(source);
        let wedge = self.attr.is_some().then(|| {
            let f = moving[0] as usize;
            let old = self.corners[f][slot(&self.tris[f], v)];
            (old, self.copy_wedge(old, new))
        });
        for &f in moving {
            let sl = slot(&self.tris[f as usize], v);
            self.tris[f as usize][sl] = new;
            if let Some((_, w)) = wedge {
                self.corners[f as usize][sl] = w;
            }
            self.record.push_swap(f, v, new, self.wedge(f, sl));
        }
        let staying: Vec<u32> = self
            .faces(v)
            .iter()
            .copied()
            .filter(|f| !moving.contains(f))
            .collect();
        self.lists.replace(v, staying.into_iter());
        self.lists.push_vertex(moving.iter().copied());
        let mut values = Vec::new();
        if let (Some(attr), Some((_, w))) = (&self.attr, wedge) {
            values.resize(attr.channels, 0.0);
            attr.layout.stored(&attr.out, w as usize, &mut values);
        }
        self.record.push_split(
            v,
            new,
            self.out_pos[vi],
            wedge.map(|(old, w)| (old, w, values.as_slice())),
            self.live,
            error,
        );
        new
    }

    /// A new wedge at position `at`, a copy of wedge `w` (attributes and attribute quadric).
    fn copy_wedge(&mut self, w: u32, at: u32) -> u32 {
        let attr = self
            .attr
            .as_mut()
            .expect("wedges are copied only with attributes");
        let st = attr.stride;
        let w = w as usize;
        attr.quadrics.extend_from_within(w * st..(w + 1) * st);
        let new = attr.out.push_copy(w) as u32;
        self.grown.wedge_position.push(at);
        new
    }
}

/// The link of `v` among `faces` (its triangles, `tri` giving their corners in winding
/// order): per triangle `(v, p, q)`, the directed edge `p → q` and the triangle, sorted.
/// Corners are named by `rename(corner, triangle)` (a vertex split in copies is the copy that
/// holds the triangle). `None` when a triangle does not hold `v`.
fn link_of(
    faces: &[u32],
    tri: impl Fn(u32) -> [u32; 3],
    v: u32,
    rename: impl Fn(u32, u32) -> u32,
) -> Option<Vec<(u32, u32, u32)>> {
    let mut link = Vec::with_capacity(faces.len());
    for &f in faces {
        let t = tri(f);
        let s = t.iter().position(|&x| x == v)?;
        let (p, q) = (rename(t[(s + 1) % 3], f), rename(t[(s + 2) % 3], f));
        link.push((p, q, f));
    }
    link.sort_unstable();
    Some(link)
}

/// The link `link` ([`link_of`]) split into simple cycles, each as its triangles, the cycle of
/// the first triangle first: every vertex has one edge in and one out, but those of `twice`
/// have two of each, and bit `i` of `ways` says how the two arriving at `twice[i]` go on (in
/// the order of their triangles: to the leaving ones in their order, or crossed). `None`
/// when the degrees are otherwise or a cycle comes through a vertex twice.
fn split_link(link: &[(u32, u32, u32)], twice: &[u32], ways: u32) -> Option<Vec<Vec<u32>>> {
    let n = link.len();
    let expected = |x: u32| if twice.contains(&x) { 2 } else { 1 };
    // Leaving edges per vertex: a run of `link` (sorted by start).
    let leaving = |x: u32| {
        let lo = link.partition_point(|e| e.0 < x);
        let hi = link.partition_point(|e| e.0 <= x);
        lo..hi
    };
    let mut arriving: Vec<(u32, usize)> = link.iter().enumerate().map(|(i, e)| (e.1, i)).collect();
    arriving.sort_unstable();
    for run in arriving.chunk_by(|p, q| p.0 == q.0) {
        let x = run[0].0;
        if run.len() != expected(x) || leaving(x).len() != expected(x) {
            return None;
        }
    }
    let next = |i: usize| -> usize {
        let x = link[i].1;
        let out = leaving(x);
        match twice.iter().position(|&t| t == x) {
            None => out.start,
            Some(bit) => {
                let first_in = arriving[arriving.partition_point(|p| p.0 < x)].1;
                let crossed = (ways >> bit) & 1 == 1;
                if (i == first_in) != crossed {
                    out.start
                } else {
                    out.start + 1
                }
            }
        }
    };
    let mut seen = vec![false; n];
    let mut cycles: Vec<Vec<u32>> = Vec::new();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_unstable_by_key(|&i| link[i].2);
    for start in order {
        if seen[start] {
            continue;
        }
        let (mut cycle, mut through) = (Vec::new(), Vec::new());
        let mut i = start;
        while !seen[i] {
            seen[i] = true;
            cycle.push(link[i].2);
            through.push(link[i].1);
            i = next(i);
        }
        if i != start {
            return None;
        }
        through.sort_unstable();
        if through.windows(2).any(|w| w[0] == w[1]) {
            return None;
        }
        cycles.push(cycle);
    }
    Some(cycles)
}
