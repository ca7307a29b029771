//! Normal deviation: the angle between the original surface's normal at a sample and the
//! simplified surface's normal at the sample's nearest point.

use serde::Serialize;

/// Statistics of the normal deviation over the original's face samples, in degrees. The
/// samples are area-weighted, so their plain mean is the area-weighted mean over the surface.
/// Both normals are face normals (the meshes are taken as the flat-shaded surfaces they are);
/// where the nearest point lies on an edge or a vertex, the simplified side's normal is that of
/// the triangle the query reported there.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct NormalDeviation {
    /// The number of samples (vertex samples are left out: a vertex has no single face normal).
    pub samples: usize,
    /// The area-weighted mean angle.
    pub mean_degrees: f64,
    /// Which percentile `percentile_degrees` is (0 to 100).
    pub percentile: f64,
    /// The angle that this percentile of the surface stays within (nearest-rank).
    pub percentile_degrees: f64,
    /// The largest angle (180 where a face is flipped).
    pub max_degrees: f64,
}

impl NormalDeviation {
    /// The statistics of `angles` (degrees) at `percentile` (clamped to 0..=100).
    pub(crate) fn from_angles(mut angles: Vec<f64>, percentile: f64) -> NormalDeviation {
        let percentile = percentile.clamp(0.0, 100.0);
        if angles.is_empty() {
            return NormalDeviation {
                samples: 0,
                mean_degrees: 0.0,
                percentile,
                percentile_degrees: 0.0,
                max_degrees: 0.0,
            };
        }
        let mean = angles.iter().sum::<f64>() / angles.len() as f64;
        angles.sort_by(f64::total_cmp);
        let rank =
            ((percentile / 100.0 * angles.len() as f64).ceil() as usize).clamp(1, angles.len());
        NormalDeviation {
            samples: angles.len(),
            mean_degrees: mean,
            percentile,
            percentile_degrees: angles[rank - 1],
            max_degrees: angles[angles.len() - 1],
        }
    }
}

/// The angle between two unit vectors in degrees, accurate near 0 and 180 (atan2 of the cross
/// and dot products rather than acos of the dot).
pub(crate) fn angle_degrees(a: glam::DVec3, b: glam::DVec3) -> f64 {
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentile_of_one_to_hundred() {
        let d = NormalDeviation::from_angles((1..=100).rev().map(f64::from).collect(), 95.0);
        assert_eq!(
            (d.percentile_degrees, d.max_degrees, d.mean_degrees),
            (95.0, 100.0, 50.5)
        );
    }

    #[test]
    fn angle_between_axes() {
        assert!((angle_degrees(glam::DVec3::X, glam::DVec3::Y) - 90.0).abs() < 1e-12);
        assert_eq!(angle_degrees(glam::DVec3::X, -glam::DVec3::X), 180.0);
    }
}
