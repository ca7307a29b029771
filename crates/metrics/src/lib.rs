//! curvlod-metrics (work in progress).
