//! Screen-coverage hints from measured errors.

use serde::Serialize;

/// The model behind `MSFT_screencoverage`: when may a coarser level replace a finer one?
///
/// Screen coverage is the share of the screen's area the object covers (Babylon.js, the
/// reference implementation of `MSFT_lod`, defines it so). Take a square viewport of
/// `resolution` pixels on a side and the object's bounding sphere, whose diameter is about its
/// bounding-box diagonal `D`. At coverage `c` the sphere's disc has area `c·resolution²`, so
/// its diameter spans `d = resolution·√(4c/π)` pixels. A level whose error is `e` (relative to
/// `D`) is then off by `e·d` pixels, and it is good enough while that stays under
/// `pixel_error`:
///
/// ```text
/// e · resolution · √(4c/π) ≤ pixel_error   ⇔   c ≤ (π/4) · (pixel_error / (e · resolution))²
/// ```
///
/// Level `k` is shown from the previous threshold down to the coverage at which level `k + 1`
/// becomes good enough; the last level is shown down to the coverage at which the whole
/// object is one pixel across, below which nothing is drawn (the spec's "nothing rendered").
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[non_exhaustive]
pub struct Coverage {
    /// Viewport size in pixels (the shorter side). Default 1080.
    pub resolution: f32,
    /// The error, in pixels, a level may show. Default 1.
    pub pixel_error: f32,
}

impl Coverage {
    /// This value with [`Coverage::resolution`] set to `resolution`.
    pub fn with_resolution(mut self, resolution: f32) -> Self {
        self.resolution = resolution;
        self
    }

    /// This value with [`Coverage::pixel_error`] set to `pixel_error`.
    pub fn with_pixel_error(mut self, pixel_error: f32) -> Self {
        self.pixel_error = pixel_error;
        self
    }
}

impl Default for Coverage {
    fn default() -> Coverage {
        Coverage {
            resolution: 1080.0,
            pixel_error: 1.0,
        }
    }
}

/// Coverage values are kept this far apart (and above zero) so that the list is strictly
/// decreasing even when two levels measure the same error: loaders sort levels by it.
const MIN_STEP: f32 = 1e-7;

impl Coverage {
    /// The largest coverage at which a level with relative error `error` is good enough
    /// (1 for an exact level).
    pub fn max_coverage(&self, error: f64) -> f32 {
        if error <= 0.0 {
            return 1.0;
        }
        let pixels = self.pixel_error as f64 / (error * self.resolution as f64);
        (std::f64::consts::FRAC_PI_4 * pixels * pixels).min(1.0) as f32
    }

    /// The coverage at which the object's bounding sphere is `pixel_error` pixels across.
    pub fn vanishing(&self) -> f32 {
        let pixels = self.pixel_error as f64 / self.resolution as f64;
        (std::f64::consts::FRAC_PI_4 * pixels * pixels) as f32
    }

    /// `MSFT_screencoverage` for levels with these relative errors, finest first: entry `k` is
    /// the coverage below which level `k` gives way to level `k + 1` (or, for the last level,
    /// to nothing). Strictly decreasing.
    pub fn thresholds(&self, errors: &[f64]) -> Vec<f32> {
        let vanishing = self.vanishing();
        let mut out: Vec<f32> = (0..errors.len())
            .map(|k| match errors.get(k + 1) {
                Some(&next) => self.max_coverage(next).max(vanishing),
                None => vanishing,
            })
            .collect();
        // Loaders sort levels by these values: keep them strictly decreasing and in (0, 1],
        // even where two levels measure the same error or both are good enough at full screen.
        for k in 1..out.len() {
            out[k] = out[k].min(out[k - 1] - MIN_STEP).max(MIN_STEP);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_one_pixel_error_at_full_height_needs_full_coverage() {
        let c = Coverage::default();
        // e·resolution = 1 pixel when the diameter spans the whole viewport (c = π/4).
        let e = 1.0 / 1080.0;
        assert!((c.max_coverage(e) - std::f32::consts::FRAC_PI_4).abs() < 1e-6);
        // Ten times the error: a tenth of the diameter, a hundredth of the area.
        assert!((c.max_coverage(10.0 * e) - std::f32::consts::FRAC_PI_4 / 100.0).abs() < 1e-7);
        assert_eq!(c.max_coverage(0.0), 1.0);
    }

    #[test]
    fn thresholds_decrease_strictly_and_end_at_the_vanishing_size() {
        let c = Coverage::default();
        let t = c.thresholds(&[0.0, 0.001, 0.004, 0.004, 0.02]);
        assert_eq!(t.len(), 5);
        assert!(t.windows(2).all(|w| w[0] > w[1]), "{t:?}");
        assert_eq!(*t.last().unwrap(), c.vanishing());
        assert!((t[0] - c.max_coverage(0.001)).abs() < 1e-6);
    }

    #[test]
    fn levels_good_enough_at_full_screen_stay_within_one() {
        // Errors far under a pixel: every threshold would be 1 or more.
        let t = Coverage::default().thresholds(&[0.0, 1e-5, 2e-5, 3e-5]);
        assert!(t.iter().all(|&c| c > 0.0 && c <= 1.0), "{t:?}");
        assert!(t.windows(2).all(|w| w[0] > w[1]), "{t:?}");
    }
}
