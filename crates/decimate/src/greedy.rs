//! The greedy engine: always the cheapest collapse of the whole mesh next, with every edge of
//! the kept vertex re-costed after each collapse (Garland and Heckbert's order, exactly).
//!
//! Edge keys are cached per triangle corner (slot `s` of a triangle is its edge from corner `s`
//! to corner `s + 1`; an edge's key is written into every triangle on it), and the queue holds
//! one entry per vertex, keyed by its cheapest edge ([`VertexHeap`]), so a collapse costs one
//! in-place update per vertex around it.

use rayon::prelude::*;

use crate::candidate::{key_of, run_faces, NO_EDGE};
use crate::queue::VertexHeap;
use crate::state::{State, SweepRefusals};
use crate::validity::Scratch;

/// After a sweep runs out of candidates short of the target, another sweep re-tries every
/// edge: an edge refused by a validity check is only re-queued when one of its two vertices
/// changes, yet a change next to it can make it valid. Sweeps stop as soon as one makes no
/// progress; this cap bounds the work on meshes that give up only a few collapses per sweep.
const MAX_SWEEPS: usize = 4;

/// How often (in collapses) the progress callback is called.
pub(crate) const PROGRESS_EVERY: usize = 4096;

/// The greedy engine's own state on top of the shared one.
pub(crate) struct Greedy {
    queue: VertexHeap,
    /// The cached key of every triangle's edges, or [`NO_EDGE`].
    edge_key: Vec<[u32; 3]>,
}

impl Greedy {
    pub(crate) fn new(state: &State) -> Greedy {
        Greedy {
            queue: VertexHeap::new(state.pos.len()),
            edge_key: vec![[NO_EDGE; 3]; state.tris.len()],
        }
    }

    /// Collapses until the target, the error bound or the candidates run out.
    pub(crate) fn run(&mut self, st: &mut State, s: &mut Scratch, report: &mut dyn FnMut(usize)) {
        for _ in 0..MAX_SWEEPS {
            if st.reached() {
                break;
            }
            self.fill_queue(st);
            st.refusals = SweepRefusals::default();
            let before = st.collapses;
            while !st.reached() {
                if st.one_short_without_border() {
                    break;
                }
                let Some((a, b)) = self.queue.peek() else {
                    break;
                };
                let mut buf = std::mem::take(&mut st.attr_buf);
                let plan = st.evaluate(a, b, &mut buf);
                st.attr_buf = buf;
                match plan {
                    Some(mut plan) => {
                        if st.try_collapse(&mut plan, s) {
                            self.requeue(st, plan.remove, plan.keep, s);
                            if st.collapses.is_multiple_of(PROGRESS_EVERY) {
                                report(st.live);
                            }
                        } else {
                            self.refuse(st, a, b);
                        }
                    }
                    None => self.refuse(st, a, b),
                }
            }
            // Another sweep can only help when validity checks refused something and more
            // than one triangle is left to remove (one more needs a one-triangle collapse, at a
            // border, which this sweep has already looked at).
            if st.collapses == before || st.refusals.invalid == 0 || st.live < st.target + 2 {
                break;
            }
        }
    }

    /// Edge `(a, b)` was refused: out of the queue until one of its vertices changes. Only an
    /// end that held this edge as its cheapest needs a new one.
    fn refuse(&mut self, st: &State, a: u32, b: u32) {
        self.set_edge_key(st, a, b, NO_EDGE);
        for v in [a, b] {
            if self.queue.edge_of(v).is_some_and(|e| (e.1, e.2) == (a, b)) {
                self.queue.set(v, self.cheapest_edge(st, v));
            }
        }
    }

    /// After collapse `r → k`: the removed vertex leaves the queue; every edge of the kept
    /// vertex gets a new cost, and the kept vertex and its neighbours their new cheapest edges.
    fn requeue(&mut self, st: &mut State, r: u32, k: u32, s: &mut Scratch) {
        self.queue.set(r, None);
        // Each neighbour with the kept vertex's triangles on their edge, found in one pass over
        // those triangles (they are in cache).
        st.fan_edges(k, &mut s.around);
        let mut buf = std::mem::take(&mut st.attr_buf);
        let mut best_k: Option<(u32, u32, u32)> = None;
        for run in s.around.chunk_by(|a, b| a.0 == b.0) {
            let x = run[0].0;
            let key = st.cost_on(k, x, run.len(), run_faces(run), &mut buf);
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
                    Some(if key != NO_EDGE && edge < old {
                        edge
                    } else {
                        old
                    })
                }
                _ => self.cheapest_edge(st, x),
            };
            if best != old {
                self.queue.set(x, best);
            }
        }
        st.attr_buf = buf;
        self.queue.set(k, best_k);
    }

    /// Writes `key` for edge `(v, x)` into every live triangle on it.
    fn set_edge_key(&mut self, st: &State, v: u32, x: u32, key: u32) {
        for &f in st.faces(v) {
            let t = st.tris[f as usize];
            let sv = crate::adjacency::slot(&t, v);
            if t[(sv + 1) % 3] == x {
                self.edge_key[f as usize][sv] = key;
            } else if t[(sv + 2) % 3] == x {
                self.edge_key[f as usize][(sv + 2) % 3] = key;
            }
        }
    }

    /// Vertex `v`'s cheapest queued edge, `(cost bits, a, b)` with `a < b`, ties to the smaller
    /// edge.
    fn cheapest_edge(&self, st: &State, v: u32) -> Option<(u32, u32, u32)> {
        let mut best: Option<(u32, u32, u32)> = None;
        for &f in st.faces(v) {
            let (t, keys) = (st.tris[f as usize], self.edge_key[f as usize]);
            let sv = crate::adjacency::slot(&t, v);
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

    /// Costs every edge and queues every vertex, in parallel (each edge is evaluated on its own,
    /// so the result does not depend on the thread count).
    fn fill_queue(&mut self, st: &State) {
        self.queue.clear();
        /// Vertices per parallel task.
        const CHUNK: usize = 2048;
        /// Tasks per round: each round's results are written before the next round starts, so
        /// that the temporary `(triangle, slot, key)` lists stay a few MB whatever the mesh.
        const ROUND: usize = 32;
        let n = st.pos.len();
        let chunks = n.div_ceil(CHUNK);
        for first in (0..chunks).step_by(ROUND) {
            self.fill_keys(st, first..chunks.min(first + ROUND), CHUNK);
        }
        let best: Vec<_> = (0..n as u32)
            .into_par_iter()
            .map(|v| {
                (!st.dead[v as usize])
                    .then(|| self.cheapest_edge(st, v))
                    .flatten()
            })
            .collect();
        for (v, best) in best.into_iter().enumerate() {
            self.queue.set(v as u32, best);
        }
    }

    /// Costs the edges of the vertices in `chunks` (of `chunk` vertices each), in parallel, and
    /// writes their keys.
    fn fill_keys(&mut self, st: &State, chunks: std::ops::Range<usize>, chunk: usize) {
        let n = st.pos.len();
        // Per task, `(triangle, edge slot, key)` for every triangle edge, each edge costed once
        // from its smaller vertex, whose triangles give the edge's triangles without a search.
        let keys: Vec<Vec<(u32, u8, u32)>> = chunks
            .into_par_iter()
            .map(|c| {
                let mut buf = vec![0.0; st.attr_buf.len()];
                let (mut around, mut out) = (Vec::new(), Vec::new());
                for v in (c * chunk) as u32..(n.min((c + 1) * chunk)) as u32 {
                    if st.dead[v as usize] {
                        continue;
                    }
                    st.fan_edges(v, &mut around);
                    for run in around.chunk_by(|a, b| a.0 == b.0) {
                        let x = run[0].0;
                        if x > v {
                            let plan = st.evaluate_on(v, x, run.len(), run_faces(run), &mut buf);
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
}
