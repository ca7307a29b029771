//! curvlod-decimate (work in progress).
