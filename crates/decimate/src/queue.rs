//! The queue of candidate edge collapses, cheapest first.
//!
//! Three designs were measured (BENCHMARKS.md, "Queue"). The `priority-queue` crate's indexed
//! heap over edges hashes every edge key. A lazily invalidated heap over edges only pushes, and
//! recognizes stale entries by a version stamp when they surface: it beat the crate by 1.4× on
//! the turbine blade, but nearly every entry it ever holds goes stale and is popped anyway —
//! about nine root-to-leaf walks per collapse through a heap larger than the L2 cache.
//!
//! The heap kept here is indexed by *vertex*: each live vertex holds one entry, keyed by its
//! cheapest edge (the engine caches every edge's cost, so that key is a scan of the vertex's
//! triangles, not a re-evaluation). The cheapest vertex entry is the cheapest edge overall,
//! with the same tie rule, so the collapses and their order are exactly those of the edge heap;
//! but the heap has a third of the entries, fits in L2, and is updated in place: a collapse
//! costs one in-place update per vertex around it instead of nine stale pops.

/// The key of an edge `(a, b)`, `a < b`, with cost bits `cost`: one integer whose order is
/// cost first, then the smaller vertex, then the larger, then the vertex holding the entry
/// (two vertices can both hold their common edge; either may surface first).
type Entry = u128;

/// A cost with the bits of a finite `f32 >= 0` orders like the number; see [`cost_bits`].
pub(crate) fn cost_bits(cost: f32) -> u32 {
    cost.max(0.0).to_bits()
}

fn entry(cost: u32, a: u32, b: u32, v: u32) -> Entry {
    (cost as u128) << 96 | (a as u128) << 64 | (b as u128) << 32 | v as u128
}

fn holder(e: Entry) -> u32 {
    e as u32
}

/// Children per node. Four 16-byte entries fill one 64-byte cache line, and the lines are
/// aligned so that the children of a node always share one.
const ARITY: usize = 4;

/// One cache line of entries, aligned as one.
#[derive(Clone, Copy)]
#[repr(C, align(64))]
struct Line([Entry; ARITY]);

/// Logical node `i` lives at slot `i + SHIFT`, so that the children of node `i` (logical
/// `ARITY·i + 1 ..= ARITY·i + ARITY`) are exactly line `i + 1`.
const SHIFT: usize = ARITY - 1;

/// Marks a vertex without an entry.
const ABSENT: u32 = u32::MAX;

/// A 4-ary min-heap with at most one entry per vertex, updated and removed in place.
#[derive(Default)]
pub(crate) struct VertexHeap {
    lines: Vec<Line>,
    len: usize,
    /// Each vertex's node, or [`ABSENT`].
    at: Vec<u32>,
}

impl VertexHeap {
    /// An empty heap for vertices `0..n`.
    pub(crate) fn new(n: usize) -> Self {
        VertexHeap {
            lines: Vec::new(),
            len: 0,
            at: vec![ABSENT; n],
        }
    }

    fn get(&self, i: usize) -> Entry {
        let s = i + SHIFT;
        self.lines[s / ARITY].0[s % ARITY]
    }

    fn put(&mut self, i: usize, e: Entry) {
        let s = i + SHIFT;
        self.lines[s / ARITY].0[s % ARITY] = e;
        self.at[holder(e) as usize] = i as u32;
    }

    fn sift_up(&mut self, mut i: usize, e: Entry) {
        while i > 0 {
            let parent = (i - 1) / ARITY;
            let p = self.get(parent);
            if p <= e {
                break;
            }
            self.put(i, p);
            i = parent;
        }
        self.put(i, e);
    }

    fn sift_down(&mut self, mut i: usize, e: Entry) {
        loop {
            let first = ARITY * i + 1;
            if first >= self.len {
                break;
            }
            let line = &self.lines[i + 1].0;
            let mut best = 0;
            for c in 1..(self.len - first).min(ARITY) {
                if line[c] < line[best] {
                    best = c;
                }
            }
            let child = line[best];
            if child >= e {
                break;
            }
            self.put(i, child);
            i = first + best;
        }
        self.put(i, e);
    }

    /// Places `e` at node `i`, which held `old`, and restores the heap order.
    fn replace(&mut self, i: usize, old: Entry, e: Entry) {
        if e < old {
            self.sift_up(i, e);
        } else {
            self.sift_down(i, e);
        }
    }

    /// Sets vertex `v`'s cheapest edge to `(a, b)` at cost bits `cost`, or removes `v`'s entry
    /// when `edge` is `None`.
    pub(crate) fn set(&mut self, v: u32, edge: Option<(u32, u32, u32)>) {
        let i = self.at[v as usize];
        match (edge, i) {
            (None, ABSENT) => {}
            (None, i) => {
                let i = i as usize;
                let old = self.get(i);
                self.at[v as usize] = ABSENT;
                self.len -= 1;
                if i < self.len {
                    let last = self.get(self.len);
                    self.replace(i, old, last);
                }
            }
            (Some((cost, a, b)), ABSENT) => {
                if self.len + 1 + SHIFT > self.lines.len() * ARITY {
                    self.lines.push(Line([Entry::MAX; ARITY]));
                }
                self.len += 1;
                self.sift_up(self.len - 1, entry(cost, a, b, v));
            }
            (Some((cost, a, b)), i) => {
                let i = i as usize;
                let old = self.get(i);
                self.replace(i, old, entry(cost, a, b, v));
            }
        }
    }

    /// Vertex `v`'s entry: `(cost bits, a, b)`, as last set.
    pub(crate) fn edge_of(&self, v: u32) -> Option<(u32, u32, u32)> {
        let i = self.at[v as usize];
        (i != ABSENT).then(|| {
            let e = self.get(i as usize);
            ((e >> 96) as u32, (e >> 64) as u32, (e >> 32) as u32)
        })
    }

    /// The cheapest edge `(a, b)` of all, without removing it.
    pub(crate) fn peek(&self) -> Option<(u32, u32)> {
        (self.len > 0).then(|| {
            let e = self.get(0);
            ((e >> 64) as u32, (e >> 32) as u32)
        })
    }

    /// Removes every entry.
    pub(crate) fn clear(&mut self) {
        for i in 0..self.len {
            let v = holder(self.get(i));
            self.at[v as usize] = ABSENT;
        }
        self.len = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Random updates and removals against a sorted reference.
    #[test]
    fn keeps_the_cheapest_edge_on_top_through_updates_and_removals() {
        let n = 3000u32;
        let mut heap = VertexHeap::new(n as usize);
        let mut reference: Vec<Option<(u32, u32, u32)>> = vec![None; n as usize];
        let mut state = 12345u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as u32
        };
        for step in 0..40_000 {
            let v = next() % n;
            let edge = if next() % 4 == 0 {
                None
            } else {
                // Costs repeat (ties), and edges are shared between vertices.
                let u = next() % n;
                Some((next() % 97, v.min(u), v.max(u)))
            };
            heap.set(v, edge);
            reference[v as usize] = edge;
            if step % 97 == 0 {
                let best = reference
                    .iter()
                    .enumerate()
                    .filter_map(|(v, e)| e.map(|(c, a, b)| (c, a, b, v as u32)))
                    .min();
                assert_eq!(heap.peek(), best.map(|(_, a, b, _)| (a, b)));
            }
        }
        heap.clear();
        assert_eq!(heap.peek(), None);
        heap.set(7, Some((3, 1, 7)));
        assert_eq!(heap.peek(), Some((1, 7)));
    }
}
