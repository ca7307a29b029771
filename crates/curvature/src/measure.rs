//! The two terms of GF at one vertex, from a fitted plane: one home for the voxel mode
//! (`grid.rs`, points counting cells) and the exact mode (`exact.rs`, areas).

use crate::fit::FittedPlane;

/// The measure at one vertex before weighting.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sample {
    /// Points in the ball.
    pub count: u32,
    /// The plane (relative to the vertex), `None` when undefined.
    pub plane: Option<FittedPlane>,
    /// Σ|d| / (N·R), the paper's normalized error.
    pub error: f64,
    /// min(N / OptPlane, OptPlane / N).
    pub count_ratio: f64,
}

impl Sample {
    /// A vertex whose ball has no plane (fewer than 3 points, or points on a line).
    pub fn undefined(count: u32) -> Sample {
        Sample {
            count,
            plane: None,
            error: f64::NAN,
            count_ratio: f64::NAN,
        }
    }

    /// The terms of a ball of radius `radius` holding mass `n` (points, or area) whose
    /// distances to `plane` sum to `abs_sum`: the normalized error Σ|d| / (N·R), and the count
    /// ratio against OptPlane = π R² ‖n‖₁, the mass a plane through the centre would have.
    /// `area_radius` is R in the unit `n` is counted in, `error_radius` in the unit of the
    /// distances (the voxel mode counts cells but measures in lattice steps).
    pub fn measured(
        count: u32,
        plane: FittedPlane,
        n: f64,
        abs_sum: f64,
        area_radius: f64,
        error_radius: f64,
    ) -> Sample {
        let opt_plane =
            std::f64::consts::PI * area_radius * area_radius * plane.normal.abs().element_sum();
        let ratio = n / opt_plane;
        Sample {
            count,
            plane: Some(plane),
            error: abs_sum / (n * error_radius),
            count_ratio: ratio.min(1.0 / ratio),
        }
    }
}
