//! The queue of candidate edge collapses, cheapest first.
//!
//! Two implementations were measured (BENCHMARKS.md, "Queue"): the `priority-queue` crate's
//! indexed heap, which updates and removes entries in place but hashes every edge key, and a
//! lazily invalidated heap, which only pushes and recognizes stale entries by a version stamp
//! when they surface. The lazy heap was faster (about 1.4× on the turbine blade at ratio 0.1,
//! and 10 % fewer instructions on the bunny) and is the one kept; commit 4569d58 has both.

/// A queue of edges `(a, b)`, `a < b`, keyed by cost; ties go to the smaller pair, so that the
/// order is the same on every run.
pub(crate) trait CollapseQueue: Default {
    /// Sets the cost of edge `(a, b)`; `stamp` is the sum of the two vertices' versions now.
    fn set(&mut self, a: u32, b: u32, cost: f32, stamp: u32);
    /// The cheapest edge still current, given every vertex's version.
    fn pop(&mut self, version: &[u32]) -> Option<(u32, u32)>;
    /// Empties the queue.
    fn clear(&mut self);
}

/// Costs are finite and `>= 0`, where the bits of an `f32` order like the numbers.
fn key(cost: f32) -> u32 {
    cost.max(0.0).to_bits()
}

/// A heap entry: `key` is the cost's bits above the smaller vertex, so that one integer
/// comparison orders by cost and then by edge.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Entry {
    key: u64,
    b: u32,
    stamp: u32,
}

impl Entry {
    fn a(&self) -> u32 {
        self.key as u32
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
        self.heap.push(Entry {
            key: (key(cost) as u64) << 32 | a as u64,
            b,
            stamp,
        });
        self.sift_up(self.heap.len() - 1);
    }

    fn pop(&mut self, version: &[u32]) -> Option<(u32, u32)> {
        let current =
            |e: &Entry| version[e.a() as usize].wrapping_add(version[e.b as usize]) == e.stamp;
        if self.heap.len() > self.sweep_at.max(1024) {
            self.heap.retain(current);
            for i in (0..self.heap.len() / ARITY + 1).rev() {
                if i < self.heap.len() {
                    self.sift_down(i);
                }
            }
            self.sweep_at = 2 * self.heap.len();
        }
        while !self.heap.is_empty() {
            let top = self.heap.swap_remove(0);
            if !self.heap.is_empty() {
                self.sift_down(0);
            }
            if current(&top) {
                return Some((top.a(), top.b));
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
        // Vertex 5 changes: its edge (5, 1005) is stale now.
        version[5] = 1;
        let popped: Vec<(u32, u32)> = std::iter::from_fn(|| heap.pop(&version)).collect();
        assert_eq!(popped.len(), 1999);
        assert!(!popped.contains(&(5, 1005)));
        let cost = |&(i, _): &(u32, u32)| (i * 7919) % 97;
        assert!(popped
            .windows(2)
            .all(|w| (cost(&w[0]), w[0]) < (cost(&w[1]), w[1])));
    }
}
