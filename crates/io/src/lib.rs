//! curvlod-io (work in progress).
