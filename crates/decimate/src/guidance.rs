//! Where a per-position importance enters the collapses ([`GuidanceForm`]), and two ways of
//! preparing an importance that the guidance study measured: rank normalization
//! ([`rank_normalized`]) and locking the most important positions ([`most_important`]).
//! BENCHMARKS.md "Curvature-guided vs plain" has what each form does to the image-space and
//! geometric errors.

/// Where the importance `w` and the weight λ of a [`crate::Guidance`] enter the decimation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum GuidanceForm {
    /// Every collapse costs `cost · (1 + λ·w)`, `w` the larger importance of the edge's two
    /// ends (the kept vertex inherits the larger one).
    #[default]
    Cost,
    /// Each vertex's initial geometric quadric is scaled by `1 + λ·w` before any collapse:
    /// the importance then travels with the quadrics as they are summed, and a merged vertex
    /// weighs its important planes more when it is placed. Attribute quadrics are not
    /// scaled, so with attributes the importance also shifts the balance towards geometry.
    Quadric,
    /// [`GuidanceForm::Cost`], and an edge whose ends differ in importance by at least
    /// [`PLACEMENT_MARGIN`] keeps the more important end where it is instead of moving it to
    /// the optimal position (when the kind rules let either end go).
    Placement,
}

impl GuidanceForm {
    /// The form's name: `cost`, `quadric` or `placement`.
    pub fn name(self) -> &'static str {
        match self {
            GuidanceForm::Cost => "cost",
            GuidanceForm::Quadric => "quadric",
            GuidanceForm::Placement => "placement",
        }
    }
}

/// The importance difference from which [`GuidanceForm::Placement`] keeps the more important end
/// in place: a quarter of the importance's range, so that only clearly more curved ends stay.
pub const PLACEMENT_MARGIN: f32 = 0.25;

/// Rank normalization: each value replaced by the number of values strictly below it over
/// `n − 1`, in `[0, 1]` (a unique largest value gets 1); equal values get equal ranks. The
/// distribution of the result is uniform whatever the distribution of the input (a field where
/// a few spikes hold the maximum and everything else sits near 0 becomes a field that spreads
/// over `[0, 1]`). Deterministic.
pub fn rank_normalized(importance: &[f32]) -> Vec<f32> {
    let n = importance.len();
    let mut order: Vec<u32> = (0..n as u32).collect();
    order.sort_unstable_by(|&a, &b| {
        importance[a as usize]
            .total_cmp(&importance[b as usize])
            .then(a.cmp(&b))
    });
    let mut out = vec![0.0f32; n];
    let scale = if n > 1 { 1.0 / (n - 1) as f64 } else { 0.0 };
    let mut below = 0;
    for (i, &v) in order.iter().enumerate() {
        if i > 0 && importance[order[i - 1] as usize] != importance[v as usize] {
            below = i;
        }
        out[v as usize] = (below as f64 * scale) as f32;
    }
    out
}

/// The positions to lock for "lock the most curved `fraction`": the `⌈fraction · n⌉`
/// positions of largest importance (ties to the smaller index), leaving out those of
/// importance 0; sorted. `fraction` is clamped to `[0, 1]`.
pub fn most_important(importance: &[f32], fraction: f32) -> Vec<u32> {
    let n = importance.len();
    let k = ((fraction.clamp(0.0, 1.0) as f64) * n as f64).ceil() as usize;
    let mut order: Vec<u32> = (0..n as u32)
        .filter(|&v| importance[v as usize] > 0.0)
        .collect();
    order.sort_unstable_by(|&a, &b| {
        importance[b as usize]
            .total_cmp(&importance[a as usize])
            .then(a.cmp(&b))
    });
    order.truncate(k);
    order.sort_unstable();
    order
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranks_are_uniform_and_ties_share_a_rank() {
        let r = rank_normalized(&[0.5, 0.0, 0.9, 0.0, 0.1]);
        // Below 0.5: two zeros and 0.1; below 0.9: four values; zeros: none.
        assert_eq!(r, vec![0.75, 0.0, 1.0, 0.0, 0.5]);
        assert!(rank_normalized(&[]).is_empty());
        assert_eq!(rank_normalized(&[3.0]), vec![0.0]);
    }

    #[test]
    fn ranks_keep_the_order() {
        let w: Vec<f32> = (0..100).map(|i| ((i * 37) % 101) as f32 / 100.0).collect();
        let r = rank_normalized(&w);
        for i in 0..w.len() {
            for j in 0..w.len() {
                assert_eq!(w[i] < w[j], r[i] < r[j], "{i} {j}");
            }
        }
    }

    #[test]
    fn most_important_takes_the_largest_and_skips_zeros() {
        let w = [0.2, 0.9, 0.0, 0.9, 0.5, 0.0];
        assert_eq!(most_important(&w, 0.33), vec![1, 3]);
        assert_eq!(most_important(&w, 0.5), vec![1, 3, 4]);
        // Only four are above 0, however large the fraction.
        assert_eq!(most_important(&w, 1.0), vec![0, 1, 3, 4]);
        assert!(most_important(&w, 0.0).is_empty());
    }
}
