//! Distance statistics between two surfaces: one-sided both ways, and their symmetric union.

use serde::Serialize;

use crate::SampleKind;

/// Statistics of the distances from one surface's samples to the other surface.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct DistanceStats {
    /// The largest distance (the one-sided Hausdorff distance, as far as the samples see it).
    pub max: f64,
    /// The mean distance over the samples.
    pub mean: f64,
    /// The root mean square distance over the samples.
    pub rms: f64,
    /// The number of samples behind mean and RMS (edge samples, which only search for the
    /// max, are not counted).
    pub samples: usize,
}

impl DistanceStats {
    /// The statistics of `distances` (all zero for none). Summed in order, so the result does
    /// not depend on how the distances were computed in parallel.
    pub fn from_distances(distances: &[f64]) -> DistanceStats {
        if distances.is_empty() {
            return DistanceStats::default();
        }
        let (mut max, mut sum, mut sum_sq) = (0.0f64, 0.0, 0.0);
        for &d in distances {
            max = max.max(d);
            sum += d;
            sum_sq += d * d;
        }
        let n = distances.len() as f64;
        DistanceStats {
            max,
            mean: sum / n,
            rms: (sum_sq / n).sqrt(),
            samples: distances.len(),
        }
    }

    /// The statistics of samples' distances: the max over all of them, mean and RMS over the
    /// vertex and face samples only (edge samples would weight short edges' surroundings).
    pub(crate) fn from_samples(samples: &[(SampleKind, f64)]) -> DistanceStats {
        let weighted: Vec<f64> = samples
            .iter()
            .filter(|(kind, _)| *kind != SampleKind::Edge)
            .map(|&(_, d)| d)
            .collect();
        let max = samples.iter().fold(0.0f64, |m, &(_, d)| m.max(d));
        DistanceStats {
            max,
            ..DistanceStats::from_distances(&weighted)
        }
    }

    /// Every distance multiplied by `factor` (e.g. 1 / diagonal for relative values).
    pub fn scaled(self, factor: f64) -> DistanceStats {
        DistanceStats {
            max: self.max * factor,
            mean: self.mean * factor,
            rms: self.rms * factor,
            samples: self.samples,
        }
    }
}

/// The distances between an original mesh and a simplified one, in model units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Distances {
    /// The original's bounding-box diagonal, the unit of the relative values.
    pub diagonal: f64,
    /// From the original's samples to the simplified surface.
    pub original_to_simplified: DistanceStats,
    /// From the simplified mesh's samples to the original surface.
    pub simplified_to_original: DistanceStats,
}

impl Distances {
    /// The symmetric statistics: each the larger of the two one-sided values (as Metro reports
    /// them). `max` is the symmetric Hausdorff distance; `samples` counts both sides.
    pub fn symmetric(&self) -> DistanceStats {
        let (a, b) = (self.original_to_simplified, self.simplified_to_original);
        DistanceStats {
            max: a.max.max(b.max),
            mean: a.mean.max(b.mean),
            rms: a.rms.max(b.rms),
            samples: a.samples + b.samples,
        }
    }

    /// [`Distances::symmetric`] divided by the original's bounding-box diagonal.
    pub fn symmetric_relative(&self) -> DistanceStats {
        self.symmetric().scaled(1.0 / self.diagonal)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_of_three_to_four() {
        let s = DistanceStats::from_distances(&[3.0, 4.0]);
        assert_eq!(
            (s.max, s.mean, s.rms, s.samples),
            (4.0, 3.5, 12.5f64.sqrt(), 2)
        );
    }

    #[test]
    fn edge_samples_raise_the_max_only() {
        let s = DistanceStats::from_samples(&[
            (SampleKind::Vertex, 1.0),
            (SampleKind::Edge, 5.0),
            (SampleKind::Face, 3.0),
        ]);
        assert_eq!((s.max, s.mean, s.samples), (5.0, 2.0, 2));
    }

    #[test]
    fn symmetric_takes_the_larger_side_of_each() {
        let d = Distances {
            diagonal: 2.0,
            original_to_simplified: DistanceStats {
                max: 1.0,
                mean: 0.5,
                rms: 0.2,
                samples: 3,
            },
            simplified_to_original: DistanceStats {
                max: 0.8,
                mean: 0.6,
                rms: 0.3,
                samples: 4,
            },
        };
        let s = d.symmetric_relative();
        assert_eq!((s.max, s.mean, s.rms, s.samples), (0.5, 0.3, 0.15, 7));
    }
}
