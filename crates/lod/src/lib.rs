//! curvlod-lod (work in progress).
