//! Whether a candidate collapse may happen on the current mesh: the stop conditions (target,
//! error bound), the link condition of Dey, Edelsbrunner, Guha and Nekhayev (so that a manifold
//! stays a manifold with its genus), wedge pairing across seams, and per-triangle checks
//! (no flips or sharp turns of a face's normal, no new zero-area faces, the optional quality
//! floor). Both engines check every collapse here against the mesh as it is at that moment.

use glam::DVec3;

use crate::adjacency::{slot, DEAD};
use crate::candidate::{At, Plan};
use crate::state::State;

/// A triangle quality (see [`quality`]) below this counts as zero area: an aspect ratio of about
/// a million, which no collapse may create (it may keep one the input already had).
const DEGENERATE_QUALITY: f64 = 1e-6;

/// Why one candidate was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Refusal {
    /// Its error exceeds the bound.
    Error,
    /// It would remove more triangles than are left above the target.
    Overshoot,
    /// Topology, geometry or attributes forbid it.
    Invalid,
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
}

impl Scratch {
    /// Buffers for `channels` attribute channels (the mark array grows when first needed).
    pub(crate) fn new(channels: usize) -> Scratch {
        Scratch {
            values: vec![0.0; channels],
            values_f32: vec![0.0; channels],
            ..Scratch::default()
        }
    }
}

pub(crate) fn cross(a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    (b - a).cross(c - a)
}

/// `q = 2√3·|cross| / Σ edge² = 4√3·area / Σ edge²` of triangle `[a, b, c]` whose cross
/// product has length `cross_length`: 1 for an equilateral triangle, 0 for a degenerate one.
fn quality_of([a, b, c]: [DVec3; 3], cross_length: f64) -> f64 {
    let s = (b - a).length_squared() + (c - b).length_squared() + (a - c).length_squared();
    if s > 0.0 {
        2.0 * 3f64.sqrt() * cross_length / s
    } else {
        0.0
    }
}

/// Up to this many neighbour entries of the kept vertex, the link condition looks them up in a
/// list (a few cache lines); beyond, in a per-position mark array.
const MAX_LISTED_NEIGHBOURS: usize = 48;

impl State<'_> {
    /// Whether moving `v` of live triangle `f` to `p` keeps the triangle acceptable.
    pub(crate) fn face_ok(&self, f: u32, v: u32, p: DVec3) -> bool {
        let t = self.tris[f as usize];
        let old = t.map(|x| self.pos[x as usize]);
        let new = t.map(|x| if x == v { p } else { self.pos[x as usize] });
        let (n_old, n_new) = (cross(old[0], old[1], old[2]), cross(new[0], new[1], new[2]));
        let (l_old, l_new) = (n_old.length_squared(), n_new.length_squared());
        let scale = (l_old * l_new).sqrt();
        if scale > 0.0 && n_old.dot(n_new) < self.cos_max_turn * scale {
            return false;
        }
        // `q_new >= min(q_old, floor)`: the old quality only matters below the floor.
        let floor = self.min_quality.max(DEGENERATE_QUALITY);
        let q_new = quality_of(new, l_new.sqrt());
        q_new >= floor || q_new >= quality_of(old, l_old.sqrt())
    }

    /// Checks `plan` against the current mesh (see the module doc); `s` keeps the two ends'
    /// triangle lists for [`State::apply`].
    pub(crate) fn check(&self, plan: &Plan, s: &mut Scratch) -> Result<(), Refusal> {
        let (r, k) = (plan.remove, plan.keep);
        s.faces_r.clear();
        s.faces_r.extend_from_slice(self.faces(r));
        s.faces_k.clear();
        s.faces_k.extend_from_slice(self.faces(k));
        // The triangles on the edge and their apexes.
        let mut apex = [DEAD; 2];
        let mut shared = 0;
        for &f in &s.faces_r {
            let t = self.tris[f as usize];
            if t.contains(&k) {
                if shared < 2 {
                    apex[shared] = t[3 - slot(&t, r) - slot(&t, k)];
                }
                shared += 1;
            }
        }
        if shared == 0 {
            return Err(Refusal::Invalid);
        }
        if self.live < self.target + shared {
            return Err(Refusal::Overshoot);
        }
        if plan.error_sq > self.max_error_sq {
            return Err(Refusal::Error);
        }
        // The last triangles of a component stay; more than two triangles on the edge make it
        // non-manifold.
        if s.faces_r.len() + s.faces_k.len() == 2 * shared || shared > 2 {
            return Err(Refusal::Invalid);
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
            if shared_neighbour(x, s) || shared_neighbour(y, s) {
                return Err(Refusal::Invalid);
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
}
