//! The one progress shape of every curvlod crate: long computations take a
//! `&(dyn Fn(Progress) + Sync)` and call it with how far they are. `Sync`, because the
//! curvature and the metrics report from several threads; calls may then come out of order.

/// How far a long computation is: `done` of `total` units of its `stage` (triangles removed,
/// vertex-scales measured, …; the computation's docs say which), and for work over several
/// items (the meshes of a scene, the runs of a comparison) which `item` it is on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct Progress {
    /// What is being done: `"simplify"`, `"curvature"`, … (the computation's docs list them).
    pub stage: &'static str,
    /// Units done.
    pub done: u64,
    /// Units in all; it may grow as the work finds out about more.
    pub total: u64,
    /// The item the work is on, 0 when there is one.
    pub item: usize,
}

impl Progress {
    /// `done` of `total` units of `stage`, on item 0.
    pub fn new(stage: &'static str, done: u64, total: u64) -> Progress {
        Progress {
            stage,
            done,
            total,
            item: 0,
        }
    }

    /// The same progress on `item`.
    pub fn on_item(self, item: usize) -> Progress {
        Progress { item, ..self }
    }
}
