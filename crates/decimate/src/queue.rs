//! The queue of candidate edge collapses, cheapest first.
//!
//! Two implementations were measured (see BENCHMARKS.md): the `priority-queue` crate's indexed
//! heap, which updates and removes entries in place, and a lazily invalidated binary heap,
//! which only pushes and recognizes stale entries by a version stamp when they surface.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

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

#[derive(Clone, Copy, PartialEq, Eq)]
struct Entry {
    cost: u32,
    a: u32,
    b: u32,
    stamp: u32,
}

impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        // Reversed: `BinaryHeap` pops the largest.
        (o.cost, o.a, o.b).cmp(&(self.cost, self.a, self.b))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// A binary heap whose entries go stale when either vertex's version moves on. Stale entries
/// are skipped when popped, and swept out whenever the heap has doubled since the last sweep,
/// so that it holds at most about twice the live edges.
#[derive(Default)]
pub(crate) struct LazyHeap {
    heap: BinaryHeap<Entry>,
    sweep_at: usize,
}

impl CollapseQueue for LazyHeap {
    fn set(&mut self, a: u32, b: u32, cost: f32, stamp: u32) {
        self.heap.push(Entry {
            cost: key(cost),
            a,
            b,
            stamp,
        });
    }

    fn forget(&mut self, _a: u32, _b: u32) {}

    fn pop(&mut self, version: &[u32]) -> Option<(u32, u32)> {
        let current =
            |e: &Entry| version[e.a as usize].wrapping_add(version[e.b as usize]) == e.stamp;
        if self.heap.len() > self.sweep_at.max(1024) {
            let mut entries = std::mem::take(&mut self.heap).into_vec();
            entries.retain(current);
            self.heap = BinaryHeap::from(entries);
            self.sweep_at = 2 * self.heap.len();
        }
        while let Some(e) = self.heap.pop() {
            if current(&e) {
                return Some((e.a, e.b));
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
