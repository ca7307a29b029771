//! curvlod-curvature (work in progress).
