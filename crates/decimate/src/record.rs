//! The collapse record: every collapse of a run, in order, so that any intermediate level can
//! be rebuilt from the input without simplifying again.
//!
//! Replaying is a union-find over positions and wedges: collapse `i` sends position `removed`
//! to `kept` (and each of its wedges to the kept vertex's matching wedge), moves `kept` and
//! rewrites the kept wedges' attributes. A level is the input's triangles seen through those
//! maps, minus the ones that became degenerate. Replaying `k` collapses costs `O(k + T)`; many
//! levels in one pass ([`CollapseRecord::levels`]) cost `O(collapses + levels·T)`.
//!
//! Edge swaps ([`crate::Stage::Swap`]) are listed apart, each before the collapse it made way
//! for: a swap re-points one corner of each of its two triangles, so a replay keeps its own
//! copy of the input's triangles and rewrites those corners when it reaches that collapse.
//!
//! A removal of bubbles ([`crate::Stage::Bubbles`]) is an entry of its own among the collapses
//! ([`Collapse::bubble`]): it merges nothing, and the input triangles it removes are listed
//! apart; a replay that reaches the entry drops them from then on.
//!
//! A cut handle ([`crate::Stage::Handles`]) splits positions in two: an entry of its own
//! ([`Collapse::split`]) makes a new position (and, with attributes, a new wedge) where an
//! old one is, and the corners that move to it are listed with the edge swaps' re-pointed
//! corners, before that entry.

use curvlod_mesh::{Attributes, Mesh, MeshError, Vec3};

use crate::attributes::{assemble, Grown, Layout};

/// One edge collapse, one position of a pruned component ([`crate::Stage::Prune`]), one
/// removal of bubbles ([`crate::Stage::Bubbles`]), or one split of a position where a handle
/// was cut ([`crate::Stage::Handles`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Collapse {
    /// The position that disappears.
    pub removed: u32,
    /// The position it merges into.
    pub kept: u32,
    /// Where the kept position ends up.
    pub position: Vec3,
    /// Triangles left after this collapse.
    pub triangles_after: u32,
    /// The collapse error, as a fraction of the bounding-box diagonal.
    pub error: f32,
    /// Whether this entry belongs to a pruned component rather than an edge collapse: a
    /// pruned component appears as every one of its positions merged into its first, so that
    /// all its triangles degenerate and drop out; its entries are consecutive and share
    /// `triangles_after` (the count once it is gone) and `error` (its error, see
    /// [`crate::Stage::Prune`]), so that a replay takes all of them or none.
    pub pruned: bool,
    /// Whether this entry removes triangles rather than collapsing an edge: the bubbles of
    /// one cluster ([`crate::Stage::Bubbles`]). It merges nothing (`removed` is `kept`, a
    /// position of the removed triangles, and `position` is where it is), `triangles_after` is
    /// the count once they are gone and `error` their width; the record lists the input
    /// triangles it removes ([`CollapseRecord::removed_faces`]).
    pub bubble: bool,
    /// Whether this entry splits a position rather than collapsing an edge: a cut handle
    /// ([`crate::Stage::Handles`]). `kept` is a new position (the next index after the input's
    /// and the earlier splits'), made where `removed` is (`position`); `removed` stays. The
    /// corners that move to the new position are re-pointed just before the entry, and the
    /// entry shares `triangles_after` with the collapse before it (the cut is the collapse and
    /// its splits, and the pruning of the piece it cuts off if any, so that a replay takes all
    /// or none); `error` is the collapse's.
    pub split: bool,
    /// End of this collapse's wedge pairs in the record's pair list.
    pairs_end: u32,
}

/// The sequence of collapses of one run (see the module doc).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CollapseRecord {
    input_triangles: usize,
    attributes: bool,
    channels: usize,
    collapses: Vec<Collapse>,
    /// `(removed wedge, kept wedge)` per pair.
    pairs: Vec<[u32; 2]>,
    /// The kept wedge's new attribute channels, `channels` per pair.
    values: Vec<f32>,
    /// The corners re-pointed by edge swaps, in order.
    swaps: Vec<Repoint>,
    /// The input triangles removed by bubble entries, in order: `(entry, face)`.
    removals: Vec<(u32, u32)>,
}

/// One corner re-pointed by an edge swap ([`crate::Stage::Swap`]): in input triangle `face`,
/// the corner at position `from` goes to position `to` and wedge `wedge`, just before collapse
/// `before` (the index in the record's collapses).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Repoint {
    before: u32,
    face: u32,
    from: u32,
    to: u32,
    wedge: u32,
}

impl CollapseRecord {
    pub(crate) fn new(input_triangles: usize, attributes: bool, channels: usize) -> Self {
        CollapseRecord {
            input_triangles,
            attributes,
            channels,
            ..Default::default()
        }
    }

    /// Appends a collapse whose wedge pairs and values were pushed with [`Self::push_pair`].
    pub(crate) fn push(
        &mut self,
        removed: u32,
        kept: u32,
        position: Vec3,
        triangles_after: usize,
        error: f32,
    ) {
        self.collapses.push(Collapse {
            removed,
            kept,
            position,
            triangles_after: triangles_after as u32,
            error,
            pruned: false,
            bubble: false,
            split: false,
            pairs_end: self.pairs.len() as u32,
        });
    }

    /// Appends position `removed` of a pruned component whose first position is `kept` (see
    /// [`Collapse::pruned`]).
    pub(crate) fn push_pruned(
        &mut self,
        removed: u32,
        kept: u32,
        position: Vec3,
        triangles_after: usize,
        error: f32,
    ) {
        self.push(removed, kept, position, triangles_after, error);
        if let Some(c) = self.collapses.last_mut() {
            c.pruned = true;
        }
    }

    /// Appends a removal of bubbles: input triangles `faces` go (see [`Collapse::bubble`]);
    /// `at` is a live position of theirs, `position` where it is.
    pub(crate) fn push_bubble(
        &mut self,
        faces: &[u32],
        at: u32,
        position: Vec3,
        triangles_after: usize,
        error: f32,
    ) {
        let entry = self.collapses.len() as u32;
        self.removals.extend(faces.iter().map(|&f| (entry, f)));
        self.push(at, at, position, triangles_after, error);
        if let Some(c) = self.collapses.last_mut() {
            c.bubble = true;
        }
    }

    /// Appends a split of position `from` into itself and the new position `to` at
    /// `position` (see [`Collapse::split`]); `wedge` is `(old wedge, new wedge, its
    /// attributes)` with attributes. The corners that move were pushed with
    /// [`Self::push_swap`].
    pub(crate) fn push_split(
        &mut self,
        from: u32,
        to: u32,
        position: Vec3,
        wedge: Option<(u32, u32, &[f32])>,
        triangles_after: usize,
        error: f32,
    ) {
        if let Some((old, new, values)) = wedge {
            self.push_pair(old, new, values);
        }
        self.push(from, to, position, triangles_after, error);
        if let Some(c) = self.collapses.last_mut() {
            c.split = true;
        }
    }

    /// Makes the entries from `from` on one step: each takes `triangles_after`, the count once
    /// the last of them is done, so that a replay takes all of them or none (a cut that cuts
    /// off a piece, and the pruning of that piece, [`crate::Stage::Handles`]).
    pub(crate) fn one_step_from(&mut self, from: usize, triangles_after: usize) {
        for c in &mut self.collapses[from..] {
            c.triangles_after = triangles_after as u32;
        }
    }

    /// The input triangles entry `i` removes: none unless it is a removal of bubbles
    /// ([`Collapse::bubble`]).
    pub fn removed_faces(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        let start = self.removals.partition_point(|r| (r.0 as usize) < i);
        self.removals[start..]
            .iter()
            .take_while(move |r| r.0 as usize == i)
            .map(|r| r.1 as usize)
    }

    /// Re-points, before the collapse about to be pushed, the corner of triangle `face` at
    /// position `from` to position `to` and wedge `wedge` (one half of an edge swap).
    pub(crate) fn push_swap(&mut self, face: u32, from: u32, to: u32, wedge: u32) {
        self.swaps.push(Repoint {
            before: self.collapses.len() as u32,
            face,
            from,
            to,
            wedge,
        });
    }

    /// How many edge swaps the record holds ([`crate::Stage::Swap`]).
    pub fn swaps(&self) -> usize {
        self.swaps.len() / 2
    }

    /// Adds a wedge pair of the collapse about to be pushed.
    pub(crate) fn push_pair(&mut self, removed: u32, kept: u32, values: &[f32]) {
        self.pairs.push([removed, kept]);
        self.values.extend_from_slice(values);
    }

    /// The collapses, in order.
    pub fn collapses(&self) -> &[Collapse] {
        &self.collapses
    }

    /// Triangles of the input the record was made from.
    pub fn input_triangles(&self) -> usize {
        self.input_triangles
    }

    /// The mesh after the longest prefix of collapses that leaves at least `triangles`
    /// triangles. `mesh` must be the input of the run that made this record.
    pub fn replay(&self, mesh: &Mesh, triangles: usize) -> Result<Mesh, MeshError> {
        Ok(self.levels(mesh, &[triangles])?.remove(0))
    }

    /// Which input triangles the level [`Self::replay`] gives for `triangles` keeps, in its
    /// order: its triangle `t` is input triangle `faces[t]` (with its corners as collapses and
    /// edge swaps left them).
    pub fn input_faces(&self, mesh: &Mesh, triangles: usize) -> Vec<usize> {
        let mut state = Replay::new(mesh, self.attributes);
        for i in 0..self.collapses.len() {
            if (self.collapses[i].triangles_after as usize) < triangles {
                break;
            }
            state.apply(self, i);
        }
        state.live_faces().map(|(f, _)| f).collect()
    }

    /// [`Self::replay`] at several targets in one pass over the record; the meshes come back in
    /// the order of `targets`.
    pub fn levels(&self, mesh: &Mesh, targets: &[usize]) -> Result<Vec<Mesh>, MeshError> {
        let mut order: Vec<usize> = (0..targets.len()).collect();
        order.sort_by(|&a, &b| targets[b].cmp(&targets[a]));
        let mut state = Replay::new(mesh, self.attributes);
        let mut out: Vec<Option<Mesh>> = vec![None; targets.len()];
        let mut next = 0;
        for i in order {
            while next < self.collapses.len()
                && self.collapses[next].triangles_after as usize >= targets[i]
            {
                state.apply(self, next);
                next += 1;
            }
            out[i] = Some(state.snapshot(mesh)?);
        }
        Ok(out.into_iter().flatten().collect())
    }
}

/// Replay state: position and wedge parents, current positions and attributes, and the
/// input's triangles and corners as edge swaps left them.
struct Replay {
    parent: Vec<u32>,
    wedge_parent: Vec<u32>,
    positions: Vec<Vec3>,
    attributes: Option<(Attributes, Layout)>,
    triangles: Vec<[u32; 3]>,
    corners: Vec<[u32; 3]>,
    /// The next edge swap to replay.
    next_swap: usize,
    /// Per input triangle: whether a removal of bubbles took it.
    gone: Vec<bool>,
    /// The positions and wedges splits made.
    grown: Grown,
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let up = parent[parent[x as usize] as usize];
        parent[x as usize] = up;
        x = up;
    }
    x
}

impl Replay {
    fn new(mesh: &Mesh, attributes: bool) -> Replay {
        let attributes = (attributes && !mesh.attributes().is_empty())
            .then(|| (mesh.attributes().clone(), Layout::of(mesh.attributes())));
        Replay {
            parent: (0..mesh.vertex_count() as u32).collect(),
            wedge_parent: if attributes.is_some() {
                (0..mesh.wedge_count() as u32).collect()
            } else {
                Vec::new()
            },
            positions: mesh.positions().to_vec(),
            attributes,
            triangles: mesh.triangles().to_vec(),
            corners: mesh.corners().to_vec(),
            next_swap: 0,
            gone: vec![false; mesh.triangle_count()],
            grown: Grown::default(),
        }
    }

    /// Makes the new position (and wedge) of split entry `c` (see [`Collapse::split`]).
    fn grow(&mut self, record: &CollapseRecord, c: &Collapse, pairs: std::ops::Range<usize>) {
        let source = self.grown.source_of(self.parent.len() as u32, c.removed);
        debug_assert_eq!(c.kept as usize, self.parent.len());
        self.parent.push(c.kept);
        self.positions.push(c.position);
        self.grown.vertex_source.push(source);
        if let Some((attrs, layout)) = &mut self.attributes {
            for p in pairs {
                let [old, new] = record.pairs[p];
                debug_assert_eq!(new as usize, self.wedge_parent.len());
                self.wedge_parent.push(new);
                attrs.push_copy(old as usize);
                self.grown.wedge_position.push(c.kept);
                let v = &record.values[p * record.channels..(p + 1) * record.channels];
                layout.put(attrs, new as usize, v);
            }
        }
    }

    fn apply(&mut self, record: &CollapseRecord, i: usize) {
        let c = &record.collapses[i];
        let start = if i == 0 {
            0
        } else {
            record.collapses[i - 1].pairs_end as usize
        };
        // The new position first: the corners re-pointed before the entry go to it.
        if c.split {
            self.grow(record, c, start..c.pairs_end as usize);
        }
        while let Some(w) = record
            .swaps
            .get(self.next_swap)
            .filter(|w| w.before as usize == i)
        {
            let f = w.face as usize;
            let s = (0..3)
                .find(|&s| find(&mut self.parent, self.triangles[f][s]) == w.from)
                .expect("a swapped triangle holds the corner it re-points");
            self.triangles[f][s] = w.to;
            self.corners[f][s] = w.wedge;
            self.next_swap += 1;
        }
        if c.bubble {
            for f in record.removed_faces(i) {
                self.gone[f] = true;
            }
            return;
        }
        if c.split {
            return;
        }
        self.parent[c.removed as usize] = c.kept;
        self.positions[c.kept as usize] = c.position;
        if let Some((attrs, layout)) = &mut self.attributes {
            for p in start..c.pairs_end as usize {
                let [from, to] = record.pairs[p];
                if from != to {
                    self.wedge_parent[from as usize] = to;
                }
                let v = &record.values[p * record.channels..(p + 1) * record.channels];
                // What the run stored, as it stored it (`Layout::put`, no second rounding).
                layout.put(attrs, to as usize, v);
            }
        }
    }

    /// The input triangles still alive, with their current positions.
    fn live_faces(&mut self) -> impl Iterator<Item = (usize, [u32; 3])> + '_ {
        let (parent, gone) = (&mut self.parent, &self.gone);
        self.triangles.iter().enumerate().filter_map(move |(f, t)| {
            let t = t.map(|v| find(parent, v));
            (!gone[f] && t[0] != t[1] && t[1] != t[2] && t[0] != t[2]).then_some((f, t))
        })
    }

    fn snapshot(&mut self, mesh: &Mesh) -> Result<Mesh, MeshError> {
        let live: Vec<(usize, [u32; 3])> = self.live_faces().collect();
        let mut faces = Vec::with_capacity(live.len());
        for (f, t) in live {
            let c = self.corners[f];
            let c = if self.attributes.is_some() {
                c.map(|w| find(&mut self.wedge_parent, w))
            } else {
                c
            };
            faces.push((f, t, c));
        }
        assemble(
            mesh,
            &self.positions,
            self.attributes.as_ref().map(|(a, _)| a),
            &self.grown,
            faces.into_iter(),
        )
    }
}
