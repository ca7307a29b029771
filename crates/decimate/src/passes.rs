//! The passes engine: candidate collapses are costed in parallel and sorted once, then taken in
//! passes, cheapest first, each pass skipping every candidate that touches a vertex an earlier
//! collapse of the same pass changed.
//!
//! Why that is nearly the greedy order (Wu and Kobbelt, *Fast Mesh Decimation by
//! Multiple-Choice Techniques*, 2002, make the same argument for random choices): a candidate's
//! plan depends only on its two ends (see [`crate::candidate`]); as long as neither has changed
//! it is exactly what the greedy engine would compute now. Every collapse taken is therefore
//! exact; what the passes give up is only the order between candidates whose costs the greedy
//! engine would have interleaved with re-costed ones. Each pass is capped by an error limit
//! (see [`LIMIT_FACTOR`]) so that it does not take collapses much costlier than the greedy
//! order would have reached by the same triangle count.
//!
//! The validity checks run against the current mesh, collapse by collapse, so every pass keeps
//! the greedy engine's guarantees (link condition, no flips, no zero-area faces).
//!
//! Between passes the candidate list is updated, not rebuilt: candidates whose ends did not
//! change keep their place (the list stays sorted), the edges of every kept vertex are costed
//! again in parallel, sorted and merged in. The order is a total order on `(cost bits, a, b)`,
//! so the result does not depend on the thread count.

use rayon::prelude::*;

use crate::candidate::{run_faces, NO_EDGE};
use crate::greedy::PROGRESS_EVERY;
use crate::kinds::VertexKind;
use crate::state::{State, SweepRefusals};
use crate::validity::{Refusal, Scratch};

/// A pass stops at the first candidate costlier than [`LIMIT_FACTOR`] times the cost of the
/// candidate at rank `live / LIMIT_RANK` (`live`: the triangles left), and costlier than every
/// collapse taken so far. meshoptimizer reads its limit at rank `goal / 2` (the collapses still
/// needed, at two triangles each); but many candidates a pass walks past share a vertex with
/// one it took before, so at that rank a pass reaches far costlier candidates than the greedy
/// order would by the same count. Measured over 8 scans at 10 % and 2 % (BENCHMARKS.md
/// "Decimation: the two engines"): a tighter rank brought the passes' median Hausdorff
/// distance from +10 % over the greedy engine's to +2 %, RMS from +1.8 % to +0.7 %. The rank
/// follows the live count, not the target, so that runs to different targets share their
/// prefix.
const LIMIT_RANK: usize = 8;

/// See [`LIMIT_RANK`]; meshoptimizer's factor.
const LIMIT_FACTOR: f32 = 1.5;

/// A pass always goes on until it has selected collapses removing this fraction of the live
/// triangles, limit or not: on meshes where most candidates are blocked by their neighbours, a pass stopped at
/// the limit would remove almost nothing.
const MIN_PASS_SHARE: usize = 6;

/// When a full list of candidates has run out short of the target, the list is rebuilt from
/// every edge and the passes go on: a candidate refused by a validity check leaves the list
/// until one of its ends changes, yet a change next to it can make it valid. As in the greedy
/// engine, rebuilding stops as soon as it brings no progress, and at this many lists.
const MAX_SWEEPS: usize = 4;

/// Vertices per parallel costing task.
const CHUNK: usize = 1024;

/// A candidate edge `(a, b)`, `a < b`, with its cost bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct Candidate {
    key: u32,
    a: u32,
    b: u32,
}

/// The passes engine's own state on top of the shared one.
pub(crate) struct Passes {
    /// Sorted by `(key, a, b)`.
    candidates: Vec<Candidate>,
    /// Per position, the last pass that changed it (collapsed it away or moved it).
    changed: Vec<u32>,
    pass: u32,
    /// Kept vertices of the current pass.
    kept: Vec<u32>,
    /// The largest cost taken so far.
    largest: u32,
    /// Candidates refused in the current pass (indices).
    dropped: Vec<usize>,
    /// Per position, the last pass that selected a candidate at it.
    locked: Vec<u32>,
}

impl Passes {
    pub(crate) fn new(state: &State) -> Passes {
        Passes {
            candidates: Vec::new(),
            changed: vec![0; state.pos.len()],
            pass: 0,
            kept: Vec::new(),
            largest: 0,
            dropped: Vec::new(),
            locked: vec![0; state.pos.len()],
        }
    }

    /// Collapses until the target, the error bound or the candidates run out.
    pub(crate) fn run(&mut self, st: &mut State, s: &mut Scratch, report: &mut dyn FnMut(usize)) {
        for _ in 0..MAX_SWEEPS {
            if st.reached() {
                break;
            }
            self.candidates = cost_vertices(st, (0..st.pos.len() as u32).collect(), |v, x| v < x);
            self.candidates.par_sort_unstable();
            self.dropped.clear();
            st.refusals = SweepRefusals::default();
            let before = st.collapses;
            let mut reported = st.collapses;
            while !st.reached() && !st.one_short_without_border() {
                if self.pass(st, s) == 0 {
                    break;
                }
                self.update(st);
                if st.collapses - reported >= PROGRESS_EVERY {
                    reported = st.collapses;
                    report(st.live);
                }
            }
            if st.collapses == before || st.refusals.invalid == 0 || st.live < st.target + 2 {
                break;
            }
        }
    }

    /// One pass: [`Passes::select`] then [`Passes::commit`]. Returns the number of collapses;
    /// refused candidates are listed in `dropped`.
    fn pass(&mut self, st: &mut State, s: &mut Scratch) -> usize {
        self.pass += 1;
        self.kept.clear();
        let start_collapses = st.collapses;
        let selected = self.select(st);
        self.commit(st, s, &selected);
        st.collapses - start_collapses
    }

    /// Walks the sorted candidates and takes every one whose ends no earlier one of this pass
    /// took, until the pass's limit stops it (see [`LIMIT_RANK`], [`MIN_PASS_SHARE`]). Marks
    /// the taken ends locked. The target plays no part: [`Passes::commit`] stops there.
    fn select(&mut self, st: &State) -> Vec<usize> {
        let pass = self.pass;
        // The limit and the pass's share depend on the mesh, not on the target, so that the
        // run to a coarse target passes through the run to a finer one (the record's levels
        // are direct runs). Twins ([`crate::twins`]) play no part either.
        let live = st.live_primaries();
        let cap = self
            .candidates
            .get(live / LIMIT_RANK)
            .map_or(u32::MAX, |c| {
                (f32::from_bits(c.key) * LIMIT_FACTOR).to_bits()
            });
        let mut selected = Vec::new();
        let mut removing = 0;
        for (i, c) in self.candidates.iter().enumerate() {
            if c.key > cap && c.key > self.largest && removing > live / MIN_PASS_SHARE {
                break;
            }
            if self.locked[c.a as usize] == pass || self.locked[c.b as usize] == pass {
                continue;
            }
            self.locked[c.a as usize] = pass;
            self.locked[c.b as usize] = pass;
            // Most collapses remove two triangles, a border collapse one.
            let border = [c.a, c.b]
                .map(|v| matches!(st.kind[v as usize], VertexKind::Border | VertexKind::Rim));
            removing += if border[0] && border[1] { 1 } else { 2 };
            selected.push(i);
        }
        selected
    }

    /// Checks the selected collapses in order on the mesh as it is at that moment, and
    /// performs those that pass.
    fn commit(&mut self, st: &mut State, s: &mut Scratch, selected: &[usize]) {
        let pass = self.pass;
        for &i in selected {
            if st.reached() || st.one_short_without_border() {
                break;
            }
            let c = self.candidates[i];
            let mut buf = std::mem::take(&mut st.attr_buf);
            let mut plan = st.evaluate(c.a, c.b, &mut buf);
            st.attr_buf = buf;
            let outcome = match &mut plan {
                Some(plan) => st.check_placed(plan, s),
                None => Err(Refusal::Invalid(crate::Blocker::WedgePairing)),
            };
            match (plan, outcome) {
                (Some(plan), Ok(())) => {
                    st.apply(&plan, s);
                    self.changed[plan.remove as usize] = pass;
                    self.changed[plan.keep as usize] = pass;
                    self.kept.push(plan.keep);
                    self.largest = self.largest.max(c.key);
                }
                (plan, outcome) => {
                    self.dropped.push(i);
                    if let (Some(_), Err(refusal)) = (plan, outcome) {
                        st.count_refusal(refusal);
                    }
                }
            }
        }
    }

    /// After a pass: drops the candidates that were taken or refused or that touch a changed
    /// vertex, costs the edges of every kept vertex again and merges them in.
    fn update(&mut self, st: &State) {
        let pass = self.pass;
        for &i in &self.dropped {
            self.candidates[i].key = NO_EDGE;
        }
        self.dropped.clear();
        let changed = &self.changed;
        let keep = |c: &&Candidate| {
            c.key != NO_EDGE && changed[c.a as usize] != pass && changed[c.b as usize] != pass
        };
        let kept_candidates: Vec<Candidate> =
            self.candidates.par_iter().filter(keep).copied().collect();
        let kept = std::mem::take(&mut self.kept);
        // An edge between two kept vertices is costed from its smaller end.
        let mut fresh = cost_vertices(st, kept, |v, x| changed[x as usize] != pass || v < x);
        fresh.par_sort_unstable();
        self.candidates = merge(&kept_candidates, &fresh);
    }
}

/// The candidates of the edges at `vertices` (live ones) to every `x` with `emit(v, x)`, each
/// costed once, in parallel; unsorted, in a deterministic order.
fn cost_vertices(
    st: &State,
    vertices: Vec<u32>,
    emit: impl Fn(u32, u32) -> bool + Sync,
) -> Vec<Candidate> {
    let lists: Vec<Vec<Candidate>> = vertices
        .par_chunks(CHUNK)
        .map(|chunk| {
            let mut buf = vec![0.0; st.attr_buf.len()];
            let (mut around, mut out) = (Vec::new(), Vec::new());
            for &v in chunk {
                if st.dead[v as usize] {
                    continue;
                }
                st.fan_edges(v, &mut around);
                for run in around.chunk_by(|a, b| a.0 == b.0) {
                    let x = run[0].0;
                    if !emit(v, x) {
                        continue;
                    }
                    let key = st.cost_on(v, x, run.len(), run_faces(run), &mut buf);
                    if key != NO_EDGE {
                        out.push(Candidate {
                            key,
                            a: v.min(x),
                            b: v.max(x),
                        });
                    }
                }
            }
            out
        })
        .collect();
    lists.concat()
}

/// Merges two sorted lists.
fn merge(a: &[Candidate], b: &[Candidate]) -> Vec<Candidate> {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        if a[i] <= b[j] {
            out.push(a[i]);
            i += 1;
        } else {
            out.push(b[j]);
            j += 1;
        }
    }
    out.extend_from_slice(&a[i..]);
    out.extend_from_slice(&b[j..]);
    out
}
