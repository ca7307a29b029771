//! Back-to-back sheets and duplicate triangles: triangles over the same three positions.
//!
//! Double-sided furniture, foliage and cloth often hold every triangle twice, once per side
//! with opposite winding. Every edge of such a sheet then has four triangles, every vertex is
//! non-manifold, and nothing collapses. Here the first triangle (by index) of every group over
//! the same three positions is the *primary*; the others are its *twins* (back sides with the
//! opposite winding, or plain duplicates with the same one). Only the primaries are simplified;
//! each primary counts for itself and its twins, so the triangle counts (target, report,
//! record) are those of the whole mesh. Every twin of a surviving primary is written back over
//! the primary's current positions, each corner following the primary's corner at the same
//! position, so that the winding relative to the primary (and so both sides) is kept.
//!
//! A twin's own wedges (the back side's normals, say) follow the primary's: when a primary
//! wedge merges into another, the twin wedges at the same corners merge into the twin wedges of
//! the kept one (or, where it has none, into the kept primary wedge itself), and take the kept
//! wedge's new attributes, the normal negated where the twin's normal pointed away from the
//! primary's in the input. A twin wedge that a primary also uses is already the primary's.

use crate::adjacency::{FaceLists, DEAD};
use crate::state::State;

/// One twin triangle: its index, its primary, and for each of its slots the primary's slot over
/// the same position.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Twin {
    pub(crate) face: u32,
    pub(crate) primary: u32,
    pub(crate) map: [u8; 3],
}

/// A twin wedge that mirrors a primary wedge (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) struct Mirror {
    pub(crate) primary: u32,
    pub(crate) twin: u32,
    /// Whether the twin's normal pointed away from the primary's (it takes the negated one).
    pub(crate) negate: bool,
}

/// The twins of a mesh (see the module doc); all empty when it has none.
#[derive(Debug, Default)]
pub(crate) struct Twins {
    /// In increasing face order.
    pub(crate) twins: Vec<Twin>,
    /// Per triangle: how many output triangles it stands for (1 + its twins); empty when there
    /// are no twins.
    pub(crate) weight: Vec<u32>,
    /// Sorted by primary wedge.
    pub(crate) mirrors: Vec<Mirror>,
    /// Per wedge: the wedge it merged into (itself while it stands), as a replay of the record
    /// follows them; empty without twins or attributes.
    pub(crate) parent: Vec<u32>,
    /// Twins with the opposite winding (back sides).
    pub(crate) double_sided: usize,
    /// Twins with the same winding (duplicates).
    pub(crate) duplicates: usize,
}

/// Whether `b` runs the other way round than `a` over the same positions.
fn reversed(a: [u32; 3], b: [u32; 3]) -> bool {
    let s = (0..3).find(|&i| b[i] == a[0]).unwrap_or(0);
    b[(s + 1) % 3] != a[1]
}

impl Twins {
    /// Finds the twins among the live triangles of `tris` (dead ones are `[DEAD; 3]`, `lists`
    /// their per-position lists) and marks them dead there. `corners` are the triangles' wedges
    /// (empty without attributes), `normals` the wedges' normals if the mesh has them.
    pub(crate) fn find(
        tris: &mut [[u32; 3]],
        lists: &FaceLists,
        corners: &[[u32; 3]],
        normals: Option<&[curvlod_mesh::Vec3]>,
        wedge_count: usize,
    ) -> Twins {
        let same = |a: &[u32; 3], b: &[u32; 3]| a.iter().all(|v| b.contains(v));
        let mut twins = Vec::new();
        for (f, t) in tris.iter().enumerate() {
            if t[0] == DEAD {
                continue;
            }
            // The lists are in increasing triangle order: the first match is the primary.
            let Some(&p) = lists
                .faces(t[0])
                .iter()
                .take_while(|&&g| (g as usize) < f)
                .find(|&&g| same(&tris[g as usize], t))
            else {
                continue;
            };
            let pt = tris[p as usize];
            let map = t.map(|v| (0..3).find(|&i| pt[i] == v).unwrap_or(0) as u8);
            twins.push(Twin {
                face: f as u32,
                primary: p,
                map,
            });
        }
        if twins.is_empty() {
            return Twins::default();
        }
        let mut out = Twins {
            weight: vec![1; tris.len()],
            ..Twins::default()
        };
        for tw in &twins {
            out.weight[tw.primary as usize] += 1;
            out.weight[tw.face as usize] = 0;
            if reversed(tris[tw.primary as usize], tris[tw.face as usize]) {
                out.double_sided += 1;
            } else {
                out.duplicates += 1;
            }
        }
        for tw in &twins {
            tris[tw.face as usize] = [DEAD; 3];
        }
        if !corners.is_empty() {
            // Wedges a primary (or any single triangle) uses are tracked by the simplifier.
            let mut tracked = vec![false; wedge_count];
            for (t, c) in tris.iter().zip(corners) {
                if t[0] != DEAD {
                    for &w in c {
                        tracked[w as usize] = true;
                    }
                }
            }
            for tw in &twins {
                let (c, pc) = (corners[tw.face as usize], corners[tw.primary as usize]);
                for j in 0..3 {
                    let (w, pw) = (c[j], pc[tw.map[j] as usize]);
                    if tracked[w as usize] {
                        continue;
                    }
                    let negate = normals.is_some_and(|n| n[w as usize].dot(n[pw as usize]) < 0.0);
                    out.mirrors.push(Mirror {
                        primary: pw,
                        twin: w,
                        negate,
                    });
                }
            }
            // A twin wedge mirrors one primary wedge: the smallest it sits against.
            out.mirrors.sort_unstable_by_key(|m| (m.twin, m.primary));
            out.mirrors.dedup_by_key(|m| m.twin);
            out.mirrors.sort_unstable();
            out.parent = (0..wedge_count as u32).collect();
        }
        out.twins = twins;
        out
    }

    /// The twin wedges that mirror primary wedge `w`.
    pub(crate) fn mirrors_of(&self, w: u32) -> &[Mirror] {
        let a = self.mirrors.partition_point(|m| m.primary < w);
        let b = self.mirrors.partition_point(|m| m.primary <= w);
        &self.mirrors[a..b]
    }

    /// The wedge that wedge `w` of the input is now.
    pub(crate) fn find_wedge(&self, mut w: u32) -> u32 {
        if self.parent.is_empty() {
            return w;
        }
        while self.parent[w as usize] != w {
            w = self.parent[w as usize];
        }
        w
    }
}

impl State<'_> {
    /// After primary wedge `wr` merged into `wk` (whose new attributes are `values`, as the
    /// record holds them): the merge is followed, and the twin wedges mirroring `wr` merge into
    /// those mirroring `wk` (or into `wk`), every one of them taking `wk`'s new attributes (the
    /// normal negated where it faces the other way), each pair recorded.
    pub(crate) fn merge_twin_wedges(
        &mut self,
        wr: u32,
        wk: u32,
        values: &[f32],
        buf: &mut Vec<f32>,
    ) {
        let twins = &mut self.twins;
        if twins.parent.is_empty() {
            return;
        }
        let Some(attr) = &mut self.attr else {
            return;
        };
        if wr != wk {
            twins.parent[wr as usize] = wk;
        }
        let normals = attr.out.normals.is_some();
        let mirrored = |negate: bool, buf: &mut Vec<f32>| {
            buf.clear();
            buf.extend_from_slice(values);
            if negate && normals {
                for x in &mut buf[..3] {
                    *x = -*x;
                }
            }
        };
        let (a, b) = (
            twins.mirrors.partition_point(|m| m.primary < wr),
            twins.mirrors.partition_point(|m| m.primary <= wr),
        );
        let kept = twins.mirrors_of(wk).first().copied();
        for i in a..b {
            let m = twins.mirrors[i];
            let (to, negate) = kept.map_or((wk, false), |k| (k.twin, k.negate));
            twins.parent[m.twin as usize] = to;
            mirrored(negate, buf);
            attr.layout.scatter_stored(&mut attr.out, to as usize, buf);
            self.record.push_pair(m.twin, to, buf);
        }
        for m in twins.mirrors_of(wk) {
            mirrored(m.negate, buf);
            attr.layout
                .scatter_stored(&mut attr.out, m.twin as usize, buf);
            self.record.push_pair(m.twin, m.twin, buf);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn back_sides_and_duplicates_are_told_apart_and_counted_on_their_primary() {
        let mut tris = vec![[0, 1, 2], [2, 1, 0], [1, 2, 0], [1, 2, 3], [DEAD; 3]];
        let lists = FaceLists::build(4, &tris);
        let t = Twins::find(&mut tris, &lists, &[], None, 4);
        assert_eq!((t.double_sided, t.duplicates), (1, 1));
        assert_eq!(t.weight, vec![3, 0, 0, 1, 1]);
        assert_eq!(tris[1], [DEAD; 3]);
        assert_eq!(tris[2], [DEAD; 3]);
        assert_eq!(tris[3], [1, 2, 3]);
        // [2, 1, 0]: slot 0 holds 2, which is the primary's slot 2.
        assert_eq!(t.twins[0].map, [2, 1, 0]);
        assert_eq!(t.twins[1].map, [1, 2, 0]);
    }

    #[test]
    fn no_twins_no_state() {
        let mut tris = vec![[0, 1, 2], [0, 2, 3]];
        let lists = FaceLists::build(4, &tris);
        let t = Twins::find(&mut tris, &lists, &[], None, 4);
        assert!(t.twins.is_empty() && t.weight.is_empty());
    }
}
