//! Consistent orientation for the simplification of inconsistently wound input.
//!
//! Scanned and converted meshes (STL exports above all) often wind neighbouring triangles the
//! opposite ways. Every vertex on such an edge counts as non-manifold for the kind rules, so
//! nearly everything is pinned. Here each connected component (over edges with exactly two
//! triangles) is walked breadth first from its smallest triangle, and every triangle reached
//! over an edge it runs the same way as its neighbour is turned over, so that the component is
//! consistently wound if it can be (it cannot be when it is non-orientable: the edges where
//! the walk meets itself the wrong way stay inconsistent, and their vertices stay pinned).
//! A component already consistent is left exactly as it is, so consistently wound input goes
//! through bit for bit as before.
//!
//! The simplification sees the turned triangles; every surviving triangle is written back with
//! its input winding ([`unturn`]), as a replay of the collapse record writes it too.

use std::collections::VecDeque;

use rayon::prelude::*;

use crate::adjacency::{FaceLists, DEAD};

/// Turns triangle `f` over: its slots 1 and 2 swap, in `tris` and (if present) `corners`.
fn turn(tris: &mut [[u32; 3]], corners: &mut [[u32; 3]], f: usize) {
    tris[f].swap(1, 2);
    if !corners.is_empty() {
        corners[f].swap(1, 2);
    }
}

/// Undoes [`orient`] on one triangle's positions or wedges.
pub(crate) fn unturn(t: [u32; 3], turned: bool) -> [u32; 3] {
    if turned {
        [t[0], t[2], t[1]]
    } else {
        t
    }
}

/// Whether the triangles' edge `(a, b)` runs `a → b` in `t`.
fn runs(t: &[u32; 3], a: u32, b: u32) -> bool {
    (0..3).any(|i| t[i] == a && t[(i + 1) % 3] == b)
}

/// Winds every component of the live triangles of `tris` consistently where it can (see the
/// module doc), turning `corners` along. Returns which triangles were turned: empty when none
/// was.
pub(crate) fn orient(
    tris: &mut [[u32; 3]],
    corners: &mut [[u32; 3]],
    lists: &FaceLists,
) -> Vec<bool> {
    // The other triangle on `f`'s edge from slot `i`, when the edge has exactly two.
    let neighbour = |tris: &[[u32; 3]], f: usize, i: usize| -> Option<usize> {
        let t = tris[f];
        let (a, b) = (t[i], t[(i + 1) % 3]);
        let mut other = None;
        for &g in lists.faces(a) {
            let g = g as usize;
            if g != f && tris[g].contains(&b) {
                if other.is_some() {
                    return None;
                }
                other = Some(g);
            }
        }
        other
    };
    // Nothing to do unless some two-triangle edge is wound the same way by both. Every
    // triangle is looked at (a consistent mesh, the common case, has no early exit), so in
    // parallel: only a yes or no comes out, the same at any thread count.
    let inconsistent = {
        let tris: &[[u32; 3]] = tris;
        (0..tris.len()).into_par_iter().any(|f| {
            tris[f][0] != DEAD
                && (0..3).any(|i| {
                    let t = tris[f];
                    neighbour(tris, f, i).is_some_and(|g| runs(&tris[g], t[i], t[(i + 1) % 3]))
                })
        })
    };
    if !inconsistent {
        return Vec::new();
    }
    let mut turned = vec![false; tris.len()];
    let mut seen = vec![false; tris.len()];
    let mut queue = VecDeque::new();
    for seed in 0..tris.len() {
        if seen[seed] || tris[seed][0] == DEAD {
            continue;
        }
        seen[seed] = true;
        queue.push_back(seed);
        while let Some(f) = queue.pop_front() {
            for i in 0..3 {
                let Some(g) = neighbour(tris, f, i) else {
                    continue;
                };
                if seen[g] {
                    continue;
                }
                seen[g] = true;
                let t = tris[f];
                if runs(&tris[g], t[i], t[(i + 1) % 3]) {
                    turn(tris, corners, g);
                    turned[g] = true;
                }
                queue.push_back(g);
            }
        }
    }
    turned
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_strip_with_every_other_triangle_turned_comes_out_consistent() {
        // A 2x1 quad strip: four triangles, the second and fourth wound backwards.
        let mut tris = vec![[0, 1, 4], [1, 4, 5], [1, 2, 5], [2, 5, 6]];
        let lists = FaceLists::build(7, &tris);
        let turned = orient(&mut tris, &mut [], &lists);
        assert_eq!(turned, vec![false, true, false, true]);
        // Every inner edge now runs both ways.
        for (f, g, a, b) in [(0, 1, 1, 4), (1, 2, 1, 5), (2, 3, 2, 5)] {
            assert_ne!(runs(&tris[f], a, b), runs(&tris[g], a, b));
        }
        assert_eq!(unturn(tris[1], turned[1]), [1, 4, 5]);
    }

    #[test]
    fn consistent_input_is_left_alone() {
        let mut tris = vec![[0, 1, 2], [0, 2, 3]];
        let lists = FaceLists::build(4, &tris);
        assert!(orient(&mut tris, &mut [], &lists).is_empty());
        assert_eq!(tris, vec![[0, 1, 2], [0, 2, 3]]);
    }
}
