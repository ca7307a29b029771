//! Vertex kinds and the collapse rules between them, as data.
//!
//! The idea follows meshoptimizer's simplifier (Kapoulkine): classify every position once, then
//! let a small table say which collapses may happen, instead of scattering conditions. A
//! collapse `from → to` removes `from` and keeps `to`; the kept vertex keeps its kind, so every
//! rule below preserves the kind of the surviving vertex.

/// What a position is, topologically and with respect to attribute seams.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub(crate) enum VertexKind {
    /// One closed fan of triangles, one wedge: collapses anywhere.
    Manifold = 0,
    /// One open fan with exactly two boundary edges, one wedge: moves only along its boundary.
    Border = 1,
    /// One closed fan split by an attribute (or material) seam into exactly two wedges, the
    /// seam passing through two of its edges: moves only along the seam.
    Seam = 2,
    /// Anything else: several fans, non-manifold edges, more than two boundary edges, a border
    /// that is also a seam, seam junctions. Stays where it is; others may collapse onto it when
    /// the link condition allows.
    Complex = 3,
    /// Locked by the caller (a border under `lock_border`, or a listed vertex): never moves.
    Locked = 4,
    /// Under permissive seams ([`crate::Seams::Permissive`]): one closed fan with several
    /// wedges (a seam vertex or a seam junction, off any border). Moves along any edge onto
    /// another crossing, complex or locked vertex, every wedge merging into a wedge of the
    /// kept vertex, when the attribute quadrics price the distortion low enough.
    Crossing = 5,
    /// Under [`crate::Stage::Rims`]: one open fan with exactly two boundary edges and several
    /// wedges (a seam or material border ending on the mesh's border). Moves only along its
    /// border (as a border vertex) onto another rim, complex or locked vertex, every wedge
    /// merging into a wedge of the kept vertex as a crossing vertex's do.
    Rim = 6,
    /// On a non-manifold curve: exactly two edges of three or
    /// more triangles, every other edge with two, each sheet's fan at it running from one of
    /// the two to the other (a half-disc on the curve), one wedge per sheet. Moves only along
    /// its curve (as a border vertex along its border) onto another curve, complex or locked
    /// vertex, each sheet's wedge merging into the kept vertex's wedge in that sheet.
    Curve = 7,
}

/// `CAN_COLLAPSE[from][to]`: whether a `from` vertex may be merged into a `to` vertex.
/// Rows: the vertex that disappears. A manifold vertex may go anywhere; a border or seam vertex
/// only onto a vertex that is on the same kind of curve (or pinned on it); complex and locked
/// vertices never go.
/// A crossing vertex (permissive seams only) goes onto crossing, complex or locked vertices, so
/// that the kept vertex stays a multi-wedge vertex.
/// A rim vertex (under [`crate::Stage::Rims`] only) is a complex vertex that may move: whatever
/// could land on it as a complex vertex still may, and it goes onto rim, complex or locked
/// vertices only, so that the kept vertex stays a multi-wedge border vertex.
/// A curve vertex is likewise a complex vertex that may
/// move: whatever could land on it as a complex vertex still may, and it goes onto curve,
/// complex or locked vertices only, so that the kept vertex stays on the curve (and, as
/// anything that goes onto complex vertices, onto rim vertices, which no non-manifold edge
/// reaches).
pub(crate) const CAN_COLLAPSE: [[bool; 8]; 8] = {
    const T: bool = true;
    const F: bool = false;
    [
        // to: Manifold Border Seam Complex Locked Crossing Rim Curve
        [T, T, T, T, T, T, T, T], // Manifold
        [F, T, F, T, T, F, T, T], // Border
        [F, F, T, T, T, F, T, T], // Seam
        [F, F, F, F, F, F, F, F], // Complex
        [F, F, F, F, F, F, F, F], // Locked
        [F, F, F, T, T, T, T, T], // Crossing
        [F, F, F, T, T, F, T, T], // Rim
        [F, F, F, T, T, F, T, T], // Curve
    ]
};

/// The kind of edge a moving vertex of each kind must travel along, if any: a border vertex
/// only along a boundary edge (else it would cut across the hole or pull the outline inwards),
/// a seam vertex only along a seam edge (else the seam would tear).
/// A rim vertex, like a border vertex, only along a boundary edge; a curve vertex only along
/// one of its two non-manifold edges.
pub(crate) const REQUIRED_EDGE: [Option<EdgeKind>; 8] = [
    None,
    Some(EdgeKind::Boundary),
    Some(EdgeKind::Seam),
    None,
    None,
    None,
    Some(EdgeKind::Boundary),
    Some(EdgeKind::NonManifold),
];

/// The kinds of edge the rules care about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum EdgeKind {
    /// Exactly one triangle.
    Boundary,
    /// Two triangles whose corners at the moving vertex have different wedges or materials.
    Seam,
    /// Three or more triangles.
    NonManifold,
}

impl VertexKind {
    /// Index into the rule tables.
    pub(crate) fn index(self) -> usize {
        self as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pinned_vertices_never_move_and_everything_may_land_on_them() {
        for pinned in [VertexKind::Locked, VertexKind::Complex] {
            assert!(CAN_COLLAPSE[pinned.index()].iter().all(|&can| !can));
        }
        for from in [
            VertexKind::Manifold,
            VertexKind::Border,
            VertexKind::Seam,
            VertexKind::Crossing,
        ] {
            assert!(CAN_COLLAPSE[from.index()][VertexKind::Locked.index()]);
            assert!(CAN_COLLAPSE[from.index()][from.index()]);
        }
    }

    #[test]
    fn curve_vertices_stay_on_their_curve() {
        let (b, s) = (VertexKind::Border.index(), VertexKind::Seam.index());
        assert!(!CAN_COLLAPSE[b][VertexKind::Manifold.index()]);
        assert!(!CAN_COLLAPSE[b][s] && !CAN_COLLAPSE[s][b]);
        assert_eq!(REQUIRED_EDGE[b], Some(EdgeKind::Boundary));
        assert_eq!(REQUIRED_EDGE[s], Some(EdgeKind::Seam));
    }

    #[test]
    fn crossing_vertices_keep_the_kept_vertex_multi_wedged() {
        let c = VertexKind::Crossing.index();
        for to in [VertexKind::Manifold, VertexKind::Border, VertexKind::Seam] {
            assert!(!CAN_COLLAPSE[c][to.index()]);
        }
        assert!(CAN_COLLAPSE[c][c] && CAN_COLLAPSE[VertexKind::Manifold.index()][c]);
        assert!(!CAN_COLLAPSE[VertexKind::Border.index()][c]);
    }

    #[test]
    fn rim_vertices_land_where_complex_ones_did_and_stay_on_their_border() {
        let (rim, complex) = (VertexKind::Rim.index(), VertexKind::Complex.index());
        for (from, row) in CAN_COLLAPSE.iter().enumerate() {
            assert_eq!(row[rim], row[complex] || from == rim);
        }
        for to in [
            VertexKind::Manifold,
            VertexKind::Border,
            VertexKind::Seam,
            VertexKind::Crossing,
        ] {
            assert!(!CAN_COLLAPSE[rim][to.index()]);
        }
        assert_eq!(REQUIRED_EDGE[rim], Some(EdgeKind::Boundary));
    }

    #[test]
    fn curve_vertices_land_where_complex_ones_did_and_stay_on_their_curve() {
        let (curve, complex) = (VertexKind::Curve.index(), VertexKind::Complex.index());
        for (from, row) in CAN_COLLAPSE.iter().enumerate() {
            assert_eq!(row[curve], row[complex] || from == curve);
        }
        for to in [
            VertexKind::Manifold,
            VertexKind::Border,
            VertexKind::Seam,
            VertexKind::Crossing,
        ] {
            assert!(!CAN_COLLAPSE[curve][to.index()]);
        }
        assert_eq!(REQUIRED_EDGE[curve], Some(EdgeKind::NonManifold));
    }
}
