//! Quadric error metrics in f64.
//!
//! * Geometry: Garland and Heckbert, *Surface Simplification Using Quadric Error Metrics*,
//!   SIGGRAPH 1997. Each triangle contributes the squared distance to its plane, weighted by
//!   [`triangle_weight`]: the square root of its area, where the paper weights by the area
//!   itself (its section 5); see that function for why.
//! * Attributes: Hoppe, *New Quadric Metric for Simplifying Meshes with Appearance Attributes*,
//!   IEEE Visualization 1999. An attribute `s` over a triangle is the linear field
//!   `s(p) = g·p + d` in the triangle's plane; the quadric measures `w · (s − g·p − d)²`, `w` the
//!   triangle's [`triangle_weight`] (Hoppe weights by the area). For a
//!   fixed position the best attribute value has a closed form, and eliminating it (a Schur
//!   complement) leaves an ordinary 3×3 quadric in the position, so one 3×3 solve places the
//!   vertex with its attributes taken into account.

use glam::{DMat3, DVec3};

/// The weight of a triangle's plane (and of its attribute quadrics) in the quadrics of its
/// corners: `√area`, in the unit-diagonal frame.
///
/// Garland and Heckbert weight by area, which makes the error an integral over the surface,
/// independent of the tessellation. Scans are tessellated densely where they have detail, and
/// area weighting lets a small feature (a thin rim, a lip, a spike) go cheaply, because its
/// triangles are small: the error sum stays low while the worst point, the Hausdorff distance,
/// grows. Unweighted planes (weight 1) overcorrect and let large flat regions drift. `√area`,
/// a length, is between the two, and won the most cases on scans against area, area^0.25 and
/// area^0.75 (BENCHMARKS.md "Plane weights" has the measurements).
pub(crate) fn triangle_weight(area: f64) -> f64 {
    area.sqrt()
}

/// The weight of a boundary edge's constraint plane per unit of
/// [`crate::SimplifyOptions::boundary_weight`]: the edge's length, the same dimension as
/// [`triangle_weight`], so that their ratio does not depend on the mesh's resolution.
pub(crate) fn boundary_edge_weight(length: f64) -> f64 {
    length
}

/// `Q(p) = pᵀ A p + 2 bᵀ p + c`, with `A` symmetric (stored as its upper triangle), plus the
/// total weight `w` that went into it (see [`triangle_weight`]), so that `Q(p) / w` is a mean
/// squared distance.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Quadric {
    /// `[xx, xy, xz, yy, yz, zz]`.
    a: [f64; 6],
    b: [f64; 3],
    c: f64,
    w: f64,
}

/// A 3×3 solve is trusted when `det(A) > CONDITION · trace(A)³`. For a positive semi-definite
/// `A` with eigenvalues `λ1 ≥ λ2 ≥ λ3`, this ratio is about `λ2·λ3 / (27·λ1²)`: 1e-12 accepts
/// gently curved patches (normals spread over a few degrees) and rejects flat and cylindrical
/// ones, whose minimizer is a line or a plane and would land anywhere along it.
const CONDITION: f64 = 1e-12;

impl Quadric {
    /// The squared distance to the plane `n·p + d = 0` (`n` unit), times `weight`.
    pub(crate) fn from_plane(n: DVec3, d: f64, weight: f64) -> Quadric {
        Quadric {
            a: [
                n.x * n.x * weight,
                n.x * n.y * weight,
                n.x * n.z * weight,
                n.y * n.y * weight,
                n.y * n.z * weight,
                n.z * n.z * weight,
            ],
            b: [n.x * d * weight, n.y * d * weight, n.z * d * weight],
            c: d * d * weight,
            w: weight,
        }
    }

    /// Adds `o` into `self`.
    pub(crate) fn add(&mut self, o: &Quadric) {
        for i in 0..6 {
            self.a[i] += o.a[i];
        }
        for i in 0..3 {
            self.b[i] += o.b[i];
        }
        self.c += o.c;
        self.w += o.w;
    }

    /// `self` times `s` (its weight included, so that `Q(p) / w` stays a mean squared
    /// distance).
    pub(crate) fn scaled(mut self, s: f64) -> Quadric {
        for a in &mut self.a {
            *a *= s;
        }
        for b in &mut self.b {
            *b *= s;
        }
        self.c *= s;
        self.w *= s;
        self
    }

    /// `self + o`.
    pub(crate) fn sum(mut self, o: &Quadric) -> Quadric {
        self.add(o);
        self
    }

    /// The total weight accumulated (see [`triangle_weight`]).
    pub(crate) fn weight(&self) -> f64 {
        self.w
    }

    /// `value` (a `Q(p)` of this quadric) per unit of weight: the squared distance a plan
    /// reports as its error. 0 for a quadric without weight.
    pub(crate) fn per_weight(&self, value: f64) -> f64 {
        if self.w > 0.0 {
            value / self.w
        } else {
            0.0
        }
    }

    /// `Q(p)`, clamped at 0 (round-off can make a positive semi-definite form slightly negative).
    pub(crate) fn eval(&self, p: DVec3) -> f64 {
        let [xx, xy, xz, yy, yz, zz] = self.a;
        let ax = xx * p.x + xy * p.y + xz * p.z;
        let ay = xy * p.x + yy * p.y + yz * p.z;
        let az = xz * p.x + yz * p.y + zz * p.z;
        let r = p.x * (ax + 2.0 * self.b[0])
            + p.y * (ay + 2.0 * self.b[1])
            + p.z * (az + 2.0 * self.b[2])
            + self.c;
        r.max(0.0)
    }

    /// The point minimizing `Q`, when `A` is well conditioned (see [`CONDITION`]).
    pub(crate) fn minimizer(&self) -> Option<DVec3> {
        let [xx, xy, xz, yy, yz, zz] = self.a;
        let m = DMat3::from_cols(
            DVec3::new(xx, xy, xz),
            DVec3::new(xy, yy, yz),
            DVec3::new(xz, yz, zz),
        );
        let det = m.determinant();
        let trace = xx + yy + zz;
        if det.is_nan() || det <= CONDITION * trace * trace * trace {
            return None;
        }
        let p = m.inverse() * -DVec3::from_array(self.b);
        p.is_finite().then_some(p)
    }
}

/// Layout of one wedge's attribute quadric in a flat `f64` slice of length
/// [`attribute_stride`]`(n)`: a [`Quadric`]-like block `[a(6), b(3), c]` holding
/// `Σ w·(g·p + d)²`, then the weight `α = Σ w`, then for each of the `n` attribute channels its
/// `Σ w·g` (3) and `Σ w·d` (1), `w` each triangle's [`triangle_weight`].
pub(crate) const fn attribute_stride(n: usize) -> usize {
    11 + 4 * n
}

/// Adds one triangle's attribute quadric to `q` (a wedge's slice): the triangle weighs `area`
/// (its [`triangle_weight`], not its area itself), and
/// channel `j` is the linear field `g[j]·p + d[j]`, weighted by `weights[j]` in the error (the
/// gradient sums stay unweighted, so that optimal values come out in the channel's own units).
pub(crate) fn add_attribute_plane(
    q: &mut [f64],
    area: f64,
    g: &[DVec3],
    d: &[f64],
    weights: &[f64],
) {
    for (j, ((&gj, &dj), &wj)) in g.iter().zip(d).zip(weights).enumerate() {
        let aw = area * wj * wj;
        q[0] += aw * gj.x * gj.x;
        q[1] += aw * gj.x * gj.y;
        q[2] += aw * gj.x * gj.z;
        q[3] += aw * gj.y * gj.y;
        q[4] += aw * gj.y * gj.z;
        q[5] += aw * gj.z * gj.z;
        q[6] += aw * gj.x * dj;
        q[7] += aw * gj.y * dj;
        q[8] += aw * gj.z * dj;
        q[9] += aw * dj * dj;
        let o = 11 + 4 * j;
        q[o] += area * gj.x;
        q[o + 1] += area * gj.y;
        q[o + 2] += area * gj.z;
        q[o + 3] += area * dj;
    }
    q[10] += area;
}

/// The attribute quadric with the attribute values eliminated: for every position `p`,
/// `reduced(p) = min over s of Σ_j weights[j]²·Σ area·(s_j − g_j·p − d_j)²`. Its weight is 0,
/// so adding it to a geometric quadric leaves the geometric mean-distance normalization alone.
pub(crate) fn reduced_attribute_quadric(q: &[f64], weights: &[f64]) -> Quadric {
    let mut r = Quadric {
        a: [q[0], q[1], q[2], q[3], q[4], q[5]],
        b: [q[6], q[7], q[8]],
        c: q[9],
        w: 0.0,
    };
    let alpha = q[10];
    if alpha <= 0.0 {
        return Quadric::default();
    }
    for (j, &wj) in weights.iter().enumerate() {
        let o = 11 + 4 * j;
        let (g, d) = (DVec3::new(q[o], q[o + 1], q[o + 2]), q[o + 3]);
        let s = wj * wj / alpha;
        r.a[0] -= s * g.x * g.x;
        r.a[1] -= s * g.x * g.y;
        r.a[2] -= s * g.x * g.z;
        r.a[3] -= s * g.y * g.y;
        r.a[4] -= s * g.y * g.z;
        r.a[5] -= s * g.z * g.z;
        r.b[0] -= s * g.x * d;
        r.b[1] -= s * g.y * d;
        r.b[2] -= s * g.z * d;
        r.c -= s * d * d;
    }
    r
}

/// The attribute values minimizing the wedge quadric `q` at position `p`:
/// `s_j = (Σ area·g_j · p + Σ area·d_j) / α`, written to `out`. False (and `out` untouched)
/// when the wedge has no area.
pub(crate) fn optimal_attributes(q: &[f64], p: DVec3, out: &mut [f64]) -> bool {
    let alpha = q[10];
    if alpha <= 0.0 {
        return false;
    }
    for (j, s) in out.iter_mut().enumerate() {
        let o = 11 + 4 * j;
        *s = (q[o] * p.x + q[o + 1] * p.y + q[o + 2] * p.z + q[o + 3]) / alpha;
    }
    true
}

/// The linear fields of a triangle's attributes: for corners `p[k]` with values
/// `s[k][j]`, finds `g_j` in the triangle's plane and `d_j` with `g_j·p[k] + d_j = s[k][j]`.
/// Returns false for a triangle without area.
pub(crate) fn attribute_gradients(
    p: [DVec3; 3],
    s: [&[f64]; 3],
    g: &mut [DVec3],
    d: &mut [f64],
) -> bool {
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let n = e1.cross(e2);
    // Rows e1, e2, n: g·e1 = Δs1, g·e2 = Δs2, g·n = 0 (the gradient lies in the plane).
    let m = DMat3::from_cols(e1, e2, n).transpose();
    if m.determinant().abs() <= f64::MIN_POSITIVE {
        return false;
    }
    let inv = m.inverse();
    for j in 0..g.len() {
        let rhs = DVec3::new(s[1][j] - s[0][j], s[2][j] - s[0][j], 0.0);
        g[j] = inv * rhs;
        d[j] = s[0][j] - g[j].dot(p[0]);
    }
    g.iter().all(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_quadric_measures_squared_distance_times_weight() {
        let q = Quadric::from_plane(DVec3::Z, -1.0, 2.0);
        assert!((q.eval(DVec3::new(5.0, -3.0, 4.0)) - 2.0 * 9.0).abs() < 1e-12);
        assert_eq!(q.weight(), 2.0);
    }

    #[test]
    fn three_planes_meet_at_their_corner() {
        let q = Quadric::from_plane(DVec3::X, -1.0, 1.0)
            .sum(&Quadric::from_plane(DVec3::Y, -2.0, 1.0))
            .sum(&Quadric::from_plane(DVec3::Z, -3.0, 1.0));
        let p = q.minimizer().unwrap();
        assert!((p - DVec3::new(1.0, 2.0, 3.0)).length() < 1e-12);
        assert!(q.eval(p) < 1e-12);
    }

    #[test]
    fn a_single_plane_has_no_trusted_minimizer() {
        assert!(Quadric::from_plane(DVec3::Z, 0.0, 1.0)
            .minimizer()
            .is_none());
    }

    #[test]
    fn gradients_reproduce_corner_values_and_the_reduced_quadric_vanishes_on_them() {
        let p = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let s: [&[f64]; 3] = [&[1.0, 0.0], &[3.0, 1.0], &[2.0, -1.0]];
        let (mut g, mut d) = ([DVec3::ZERO; 2], [0.0; 2]);
        assert!(attribute_gradients(p, s, &mut g, &mut d));
        for k in 0..3 {
            for j in 0..2 {
                assert!((g[j].dot(p[k]) + d[j] - s[k][j]).abs() < 1e-12);
            }
        }
        let mut q = vec![0.0; attribute_stride(2)];
        add_attribute_plane(&mut q, 0.5, &g, &d, &[1.0, 2.0]);
        // One linear field per channel fits exactly: no error anywhere, and the optimal values
        // at a corner are the corner's own.
        let reduced = reduced_attribute_quadric(&q, &[1.0, 2.0]);
        assert!(reduced.eval(DVec3::new(0.3, 0.2, 0.0)) < 1e-12);
        let mut out = [0.0; 2];
        assert!(optimal_attributes(&q, p[1], &mut out));
        assert!((out[0] - 3.0).abs() < 1e-12 && (out[1] - 1.0).abs() < 1e-12);
    }
}
