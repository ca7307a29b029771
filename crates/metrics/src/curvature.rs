//! Curvature preservation: how well a simplified mesh's per-vertex field (curvature, or any
//! scalar) matches the original's at corresponding surface points.

use serde::Serialize;

/// The agreement of two per-vertex fields, compared at the original's samples: the original's
/// value interpolated at each sample against the simplified mesh's value interpolated at the
/// sample's nearest point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CurvaturePreservation {
    /// The number of samples compared.
    pub samples: usize,
    /// The mean absolute difference.
    pub mean_abs_difference: f64,
    /// The root mean square difference.
    pub rms_difference: f64,
    /// The RMS difference over the RMS of the original's values (`None` when those are all 0).
    pub relative_rms_difference: Option<f64>,
    /// Pearson's correlation of the two (`None` when either side is constant).
    pub correlation: Option<f64>,
}

impl CurvaturePreservation {
    /// Compares paired values `(original, simplified)`, summed in order.
    pub(crate) fn from_pairs(pairs: &[(f64, f64)]) -> CurvaturePreservation {
        let n = pairs.len() as f64;
        let (mut abs, mut sq, mut sum_a, mut sum_b, mut sq_a) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for &(a, b) in pairs {
            abs += (a - b).abs();
            sq += (a - b) * (a - b);
            sum_a += a;
            sum_b += b;
            sq_a += a * a;
        }
        if pairs.is_empty() {
            return CurvaturePreservation {
                samples: 0,
                mean_abs_difference: 0.0,
                rms_difference: 0.0,
                relative_rms_difference: None,
                correlation: None,
            };
        }
        // Centred second moments in a second pass: the one-pass formula cancels badly when the
        // field has a large mean and a small spread.
        let (mean_a, mean_b) = (sum_a / n, sum_b / n);
        let (mut cov, mut var_a, mut var_b) = (0.0, 0.0, 0.0);
        for &(a, b) in pairs {
            cov += (a - mean_a) * (b - mean_b);
            var_a += (a - mean_a) * (a - mean_a);
            var_b += (b - mean_b) * (b - mean_b);
        }
        let rms_difference = (sq / n).sqrt();
        CurvaturePreservation {
            samples: pairs.len(),
            mean_abs_difference: abs / n,
            rms_difference,
            relative_rms_difference: (sq_a > 0.0).then(|| rms_difference / (sq_a / n).sqrt()),
            correlation: (var_a > 0.0 && var_b > 0.0).then(|| cov / (var_a * var_b).sqrt()),
        }
    }
}

/// The value of a per-vertex field at barycentric coordinates in a triangle.
pub(crate) fn interpolate(values: &[f32], triangle: [u32; 3], barycentric: [f64; 3]) -> f64 {
    triangle
        .iter()
        .zip(barycentric)
        .map(|(&v, b)| values[v as usize] as f64 * b)
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_affine_copy_is_fully_correlated_and_its_difference_measured() {
        let pairs: Vec<(f64, f64)> = (0..10).map(|i| (i as f64, 2.0 * i as f64 + 1.0)).collect();
        let c = CurvaturePreservation::from_pairs(&pairs);
        assert!((c.correlation.unwrap() - 1.0).abs() < 1e-12);
        // Differences are i + 1 for i = 0..9: mean 5.5.
        assert!((c.mean_abs_difference - 5.5).abs() < 1e-12);
    }

    #[test]
    fn a_constant_side_has_no_correlation() {
        let c = CurvaturePreservation::from_pairs(&[(1.0, 0.0), (2.0, 0.0)]);
        assert_eq!(c.correlation, None);
        // Differences 1 and 2 against values 1 and 2: the RMS difference equals the RMS value.
        assert_eq!(c.relative_rms_difference, Some(1.0));
    }
}
