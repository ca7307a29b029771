//! The queue of candidate edge collapses, cheapest first.
//!
//! Two implementations were measured (see BENCHMARKS.md): the `priority-queue` crate's indexed
//! heap, which updates and removes entries in place, and a lazily invalidated binary heap,
//! which only pushes and recognizes stale entries by a version stamp when they surface.

/// A queue of edges `(a, b)`, `a < b`, keyed by cost; ties go to the smaller pair, so that the
/// order is the same on every run.
pub(crate) trait CollapseQueue: Default {
    /// Sets the cost of edge `(a, b)`; `stamp` is the sum of the two vertices' versions now.
    fn set(&mut self, a: u32, b: u32, cost: f32, stamp: u32);
    /// Drops edge `(a, b)` if present.
    fn forget(&mut self, a: u32, b: u32);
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

    fn forget(&mut self, _a: u32, _b: u32) {}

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

/// The `priority-queue` crate's indexed heap: one entry per edge, updated in place.
#[derive(Default)]
pub(crate) struct Indexed {
    queue: priority_queue::PriorityQueue<(u32, u32), std::cmp::Reverse<(u32, u32, u32)>>,
}

impl CollapseQueue for Indexed {
    fn set(&mut self, a: u32, b: u32, cost: f32, _stamp: u32) {
        self.queue
            .push((a, b), std::cmp::Reverse((key(cost), a, b)));
    }

    fn forget(&mut self, a: u32, b: u32) {
        self.queue.remove(&(a, b));
    }

    fn pop(&mut self, _version: &[u32]) -> Option<(u32, u32)> {
        self.queue.pop().map(|(k, _)| k)
    }

    fn clear(&mut self) {
        self.queue.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn drain<Q: CollapseQueue>(q: &mut Q, version: &[u32]) -> Vec<(u32, u32)> {
        std::iter::from_fn(|| q.pop(version)).collect()
    }

    #[test]
    fn both_queues_pop_cheapest_first_with_ties_by_edge_and_skip_stale_edges() {
        let mut version = vec![0u32; 3000];
        let (mut lazy, mut indexed) = (LazyHeap::default(), Indexed::default());
        for i in 0..2000u32 {
            // Costs repeat (ties) and arrive out of order.
            let cost = ((i * 7919) % 97) as f32;
            lazy.set(i, i + 1000, cost, 0);
            indexed.set(i, i + 1000, cost, 0);
        }
        // Vertex 5 changes: its edge (5, 1005) is stale in the lazy heap, forgotten in the other.
        version[5] = 1;
        indexed.forget(5, 1005);
        let a = drain(&mut lazy, &version);
        assert_eq!(a, drain(&mut indexed, &version));
        assert_eq!(a.len(), 1999);
        let cost = |&(i, _): &(u32, u32)| (i * 7919) % 97;
        assert!(a.windows(2).all(|w| (cost(&w[0]), w[0]) < (cost(&w[1]), w[1])));
    }
}
