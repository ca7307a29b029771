//! The queue of candidate edge collapses, cheapest first.
//!
//! Two implementations were measured (BENCHMARKS.md, "Queue"): the `priority-queue` crate's
//! indexed heap, which updates and removes entries in place but hashes every edge key, and a
//! lazily invalidated heap, which only pushes and recognizes stale entries by a version stamp
//! when they surface. The lazy heap was faster (about 1.4× on the turbine blade at ratio 0.1,
//! and 10 % fewer instructions on the bunny) and is the one kept; commit 4569d58 has both.
//!
//! A stale entry is not thrown away but handed back marked stale: its cost is a lower bound
//! (collapses only add to quadrics), so the engine re-costs the edge when it surfaces instead of
//! re-costing every edge around a collapse at once (BENCHMARKS.md, "Decimation").

/// A queue of edges `(a, b)`, `a < b`, keyed by cost; ties go to the smaller pair, so that the
/// order is the same on every run.
pub(crate) trait CollapseQueue: Default {
    /// Sets the cost of edge `(a, b)`; `stamp` is the sum of the two vertices' versions now.
    fn set(&mut self, a: u32, b: u32, cost: f32, stamp: u32);
    /// The cheapest edge between two live vertices, and whether its cost is current (both
    /// vertices' versions unchanged since it was set); a stale cost is a lower bound.
    fn pop(&mut self, version: &[u32], dead: &[bool]) -> Option<(u32, u32, bool)>;
    /// Empties the queue.
    fn clear(&mut self);
}

/// Costs are finite and `>= 0`, where the bits of an `f32` order like the numbers.
fn key(cost: f32) -> u32 {
    cost.max(0.0).to_bits()
}

/// A heap entry, packed into one integer from the most significant end: the cost's bits, the
/// smaller vertex, the larger vertex, the stamp. One `u128` comparison then orders by cost, then
/// by edge (ties), then by stamp, which is the same order as comparing the four fields in turn
/// but without a branch per field (the comparisons were an eighth of the instructions of a run).
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Entry(u128);

impl Entry {
    fn new(cost: f32, a: u32, b: u32, stamp: u32) -> Entry {
        Entry((key(cost) as u128) << 96 | (a as u128) << 64 | (b as u128) << 32 | stamp as u128)
    }

    fn a(&self) -> u32 {
        (self.0 >> 64) as u32
    }

    fn b(&self) -> u32 {
        (self.0 >> 32) as u32
    }

    fn stamp(&self) -> u32 {
        self.0 as u32
    }
}

/// Children per node of the heap. With 16-byte entries, four children fill one 64-byte cache
/// line, and the tree is half as deep as a binary one: a pop, which walks from the root to a
/// leaf, touches about half as many lines. Measured on the turbine blade (BENCHMARKS.md).
const ARITY: usize = 4;

/// A 4-ary min-heap whose entries go stale when either vertex's version moves on. Stale
/// entries are skipped when popped, and swept out whenever the heap has doubled since the last
/// sweep, so that it holds at most about twice the live edges.
#[derive(Default)]
pub(crate) struct LazyHeap {
    heap: Vec<Entry>,
    sweep_at: usize,
}

impl LazyHeap {
    fn sift_up(&mut self, mut i: usize) {
        let e = self.heap[i];
        while i > 0 {
            let parent = (i - 1) / ARITY;
            if self.heap[parent] <= e {
                break;
            }
            self.heap[i] = self.heap[parent];
            i = parent;
        }
        self.heap[i] = e;
    }

    /// Removes the smallest entry. Bottom-up (Wegener's variant): the last leaf, which takes
    /// the root's place, nearly always belongs near the bottom again, so instead of comparing
    /// it against the best child at every level, the hole left by the root walks down along
    /// the best children to a leaf, and the leaf only sifts up from there (a step or two).
    /// That saves one comparison in four per level on the walk that dominates the pops.
    fn pop_top(&mut self) -> Option<Entry> {
        let last = self.heap.pop()?;
        if self.heap.is_empty() {
            return Some(last);
        }
        let top = self.heap[0];
        let n = self.heap.len();
        let mut i = 0;
        loop {
            let first = ARITY * i + 1;
            if first >= n {
                break;
            }
            let mut best = first;
            for c in first + 1..(first + ARITY).min(n) {
                if self.heap[c] < self.heap[best] {
                    best = c;
                }
            }
            self.heap[i] = self.heap[best];
            i = best;
        }
        self.heap[i] = last;
        self.sift_up(i);
        Some(top)
    }

    fn sift_down(&mut self, mut i: usize) {
        let n = self.heap.len();
        let e = self.heap[i];
        loop {
            let first = ARITY * i + 1;
            if first >= n {
                break;
            }
            let mut best = first;
            for c in first + 1..(first + ARITY).min(n) {
                if self.heap[c] < self.heap[best] {
                    best = c;
                }
            }
            if self.heap[best] >= e {
                break;
            }
            self.heap[i] = self.heap[best];
            i = best;
        }
        self.heap[i] = e;
    }
}

impl CollapseQueue for LazyHeap {
    fn set(&mut self, a: u32, b: u32, cost: f32, stamp: u32) {
        self.heap.push(Entry::new(cost, a, b, stamp));
        self.sift_up(self.heap.len() - 1);
    }

    fn pop(&mut self, version: &[u32], dead: &[bool]) -> Option<(u32, u32, bool)> {
        let live = |e: &Entry| !dead[e.a() as usize] && !dead[e.b() as usize];
        if self.heap.len() > self.sweep_at.max(1024) {
            self.heap.retain(live);
            for i in (0..self.heap.len() / ARITY + 1).rev() {
                if i < self.heap.len() {
                    self.sift_down(i);
                }
            }
            self.sweep_at = 2 * self.heap.len();
        }
        while let Some(top) = self.pop_top() {
            if live(&top) {
                let current = version[top.a() as usize].wrapping_add(version[top.b() as usize])
                    == top.stamp();
                return Some((top.a(), top.b(), current));
            }
        }
        None
    }

    fn clear(&mut self) {
        self.heap.clear();
        self.sweep_at = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pops_cheapest_first_with_ties_by_edge_and_skips_stale_edges() {
        let mut version = vec![0u32; 3000];
        let mut heap = LazyHeap::default();
        for i in 0..2000u32 {
            // Costs repeat (ties) and arrive out of order.
            heap.set(i, i + 1000, ((i * 7919) % 97) as f32, 0);
        }
        // Vertex 5 changes: its edge (5, 1005) is stale now; vertex 7 is gone.
        version[5] = 1;
        let mut dead = vec![false; 3000];
        dead[7] = true;
        let all: Vec<(u32, u32, bool)> = std::iter::from_fn(|| heap.pop(&version, &dead)).collect();
        assert_eq!(all.len(), 1999);
        assert!(all.contains(&(5, 1005, false)));
        assert!(!all.iter().any(|e| e.0 == 7));
        let popped: Vec<(u32, u32)> = all.iter().map(|e| (e.0, e.1)).collect();
        let cost = |&(i, _): &(u32, u32)| (i * 7919) % 97;
        assert!(popped
            .windows(2)
            .all(|w| (cost(&w[0]), w[0]) < (cost(&w[1]), w[1])));
    }
}
