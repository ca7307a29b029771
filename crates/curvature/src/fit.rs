//! The best-fit plane (section 3.2.1 of "Analysis of surface curvature for polygonal models") from
//! the moments of a point set or a surface piece.
//!
//! Total least squares (docs/curvature.md, "The fit"): the plane through the centroid whose normal is
//! the eigenvector of the smallest eigenvalue of the 3×3 covariance. The eigen problem is
//! solved in closed form (trigonometric eigenvalues, the eigenvector as the longest cross
//! product of two rows of `C − λI`) because every operation in it commutes with flipping an
//! axis: a mirrored point set gives the mirrored normal bit for bit, which is what makes a
//! cube's 8 corners agree exactly. A unit test checks it against nalgebra's `SymmetricEigen`.

use glam::DVec3;

/// How the plane through the points of a ball is chosen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PlaneFit {
    /// Total least squares through the centroid: a plane scores exactly 0.
    #[default]
    Centroid,
    /// Total least squares forced through the vertex (the sphere centre); the error doubles
    /// on a sphere (R/(4r)).
    ThroughVertex,
    /// The paper's normal equations `PᵀP x = Pᵀb`, made solvable by fixing the constant term
    /// to 1 (`a·p + 1 = 0`) in the normalized model's coordinates. Not translation-invariant:
    /// kept for comparison only.
    NormalEquations,
}

/// Sums over a point set (or integrals over a surface piece), relative to the vertex.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Moments {
    /// Count (or area).
    pub n: f64,
    /// Σ q.
    pub s1: DVec3,
    /// Σ q qᵀ as xx, xy, xz, yy, yz, zz.
    pub s2: [f64; 6],
}

/// A fitted plane: the points `q` (relative to the vertex) with `normal · q = offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct FittedPlane {
    pub normal: DVec3,
    pub offset: f64,
}

/// Two eigenvalues closer than this (relative to the largest) are one: the points lie on a
/// line (rank < 2) and no plane is defined. Quantized voxel points on a line spread about
/// 1e-12 of the largest eigenvalue; any surface patch spreads orders of magnitude more.
const RANK_TOLERANCE: f64 = 1e-8;

/// The eigenvalues (largest first) and the unit eigenvector of the smallest eigenvalue of
/// the symmetric matrix `c` (xx, xy, xz, yy, yz, zz), or `None` when the smallest eigenvalue
/// is not separated from the middle one or the matrix is isotropic.
pub(crate) fn smallest_eigenvector(c: [f64; 6]) -> Option<([f64; 3], DVec3)> {
    let scale = c.iter().fold(0.0f64, |m, &x| m.max(x.abs()));
    if !(scale.is_finite() && scale > 0.0) {
        return None;
    }
    let [a00, a01, a02, a11, a12, a22] = c.map(|x| x / scale);
    let q = (a00 + a11 + a22) / 3.0;
    let p1 = a01 * a01 + a02 * a02 + a12 * a12;
    let (b00, b11, b22) = (a00 - q, a11 - q, a22 - q);
    let p2 = b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    if p == 0.0 {
        return None;
    }
    let det = b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02)
        + a02 * (a01 * a12 - b11 * a02);
    let r = (det / (2.0 * p * p * p)).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let l1 = q + 2.0 * p * phi.cos();
    let l3 = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
    let l2 = 3.0 * q - l1 - l3;
    if l2 - l3 <= RANK_TOLERANCE * l1.abs() {
        return None;
    }
    let r0 = DVec3::new(a00 - l3, a01, a02);
    let r1 = DVec3::new(a01, a11 - l3, a12);
    let r2 = DVec3::new(a02, a12, a22 - l3);
    let candidates = [r0.cross(r1), r0.cross(r2), r1.cross(r2)];
    let mut best = candidates[0];
    for v in &candidates[1..] {
        if v.length_squared() > best.length_squared() {
            best = *v;
        }
    }
    let len = best.length();
    if !(len.is_finite() && len > 0.0) {
        return None;
    }
    Some(([l1 * scale, l2 * scale, l3 * scale], best / len))
}

/// The plane through the points whose moments are `m`, or `None` when it is undefined (fewer
/// than 3 points, rank < 2, or a singular normal-equation system). `vertex` is the vertex in
/// the coordinates of the normal-equation form (only that form uses it).
pub(crate) fn fit_plane(m: &Moments, fit: PlaneFit, vertex: DVec3) -> Option<FittedPlane> {
    if !(m.n.is_finite() && m.n > 0.0) {
        return None;
    }
    let mu = m.s1 / m.n;
    let [xx, xy, xz, yy, yz, zz] = m.s2.map(|s| s / m.n);
    let centred = [
        xx - mu.x * mu.x,
        xy - mu.x * mu.y,
        xz - mu.x * mu.z,
        yy - mu.y * mu.y,
        yz - mu.y * mu.z,
        zz - mu.z * mu.z,
    ];
    match fit {
        PlaneFit::Centroid => {
            let (_, normal) = smallest_eigenvector(centred)?;
            Some(FittedPlane {
                normal,
                offset: normal.dot(mu),
            })
        }
        PlaneFit::ThroughVertex => {
            // Undefined exactly when the free fit is: the same rank test on the centred
            // spread; the plane itself uses the second moments about the vertex.
            smallest_eigenvector(centred)?;
            let (_, normal) = smallest_eigenvector([xx, xy, xz, yy, yz, zz])?;
            Some(FittedPlane {
                normal,
                offset: 0.0,
            })
        }
        PlaneFit::NormalEquations => {
            smallest_eigenvector(centred)?;
            // Σ p pᵀ a = −Σ p with p = vertex + q.
            let v = vertex;
            let s = mu + v;
            let mat = nalgebra::Matrix3::new(
                xx + 2.0 * v.x * mu.x + v.x * v.x,
                xy + v.x * mu.y + mu.x * v.y + v.x * v.y,
                xz + v.x * mu.z + mu.x * v.z + v.x * v.z,
                xy + v.x * mu.y + mu.x * v.y + v.x * v.y,
                yy + 2.0 * v.y * mu.y + v.y * v.y,
                yz + v.y * mu.z + mu.y * v.z + v.y * v.z,
                xz + v.x * mu.z + mu.x * v.z + v.x * v.z,
                yz + v.y * mu.z + mu.y * v.z + v.y * v.z,
                zz + 2.0 * v.z * mu.z + v.z * v.z,
            );
            let a = mat.lu().solve(&nalgebra::Vector3::new(-s.x, -s.y, -s.z))?;
            let a = DVec3::new(a.x, a.y, a.z);
            let len = a.length();
            if !(len.is_finite() && len > 0.0) {
                return None;
            }
            // a·(v + q) + 1 = 0  ⇔  n·q = −(a·v + 1)/|a|.
            Some(FittedPlane {
                normal: a / len,
                offset: -(a.dot(v) + 1.0) / len,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_matches_nalgebra_symmetric_eigen() {
        let mut s = 99u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..500 {
            // A random symmetric positive semi-definite matrix M Mᵀ plus a thin direction.
            let m = nalgebra::Matrix3::from_fn(|_, _| rnd());
            let c = m * m.transpose();
            let arr = [
                c[(0, 0)],
                c[(0, 1)],
                c[(0, 2)],
                c[(1, 1)],
                c[(1, 2)],
                c[(2, 2)],
            ];
            let eig = nalgebra::SymmetricEigen::new(c);
            let (i_min, _) = eig
                .eigenvalues
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(b.1))
                .unwrap();
            let mut sorted: Vec<f64> = eig.eigenvalues.iter().copied().collect();
            sorted.sort_by(|a, b| b.total_cmp(a));
            let Some((l, n)) = smallest_eigenvector(arr) else {
                assert!(sorted[1] - sorted[2] <= 1e-6 * sorted[0]);
                continue;
            };
            for k in 0..3 {
                assert!(
                    (l[k] - sorted[k]).abs() < 1e-9 * sorted[0],
                    "{l:?} vs {sorted:?}"
                );
            }
            let v = eig.eigenvectors.column(i_min);
            let dot = (n.x * v[0] + n.y * v[1] + n.z * v[2]).abs();
            let gap = (sorted[1] - sorted[2]) / sorted[0];
            if gap > 1e-3 {
                assert!((dot - 1.0).abs() < 1e-8, "normal {n:?} vs {v:?}");
            }
        }
    }

    #[test]
    fn collinear_and_isotropic_points_have_no_plane() {
        // Points on the x axis: rank 1.
        assert!(smallest_eigenvector([2.0, 0.0, 0.0, 0.0, 0.0, 0.0]).is_none());
        // Equal spread in every direction: no preferred plane.
        assert!(smallest_eigenvector([1.0, 0.0, 0.0, 1.0, 0.0, 1.0]).is_none());
        // A flat disc: the normal is z.
        let (_, n) = smallest_eigenvector([1.0, 0.0, 0.0, 1.0, 0.0, 0.0]).unwrap();
        assert_eq!(n.abs(), DVec3::Z);
    }

    #[test]
    fn the_normal_equation_form_depends_on_the_origin() {
        // Four points on the plane z = 1 (relative to a vertex at the origin of the model):
        // the normal-equation form finds it; shifting the vertex so that the plane passes
        // through the model origin makes the system singular (the documented flaw).
        let pts = [
            DVec3::new(-1.0, -1.0, 0.0),
            DVec3::new(1.0, -1.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(-1.0, 1.0, 0.0),
            DVec3::new(0.0, 0.0, 0.0),
        ];
        let mut m = Moments::default();
        for p in pts {
            m.n += 1.0;
            m.s1 += p;
            m.s2[0] += p.x * p.x;
            m.s2[1] += p.x * p.y;
            m.s2[2] += p.x * p.z;
            m.s2[3] += p.y * p.y;
            m.s2[4] += p.y * p.z;
            m.s2[5] += p.z * p.z;
        }
        let plane = fit_plane(&m, PlaneFit::NormalEquations, DVec3::new(0.0, 0.0, 1.0)).unwrap();
        assert!((plane.normal.abs() - DVec3::Z).length() < 1e-12);
        assert!(plane.offset.abs() < 1e-12);
        assert!(fit_plane(&m, PlaneFit::NormalEquations, DVec3::ZERO).is_none());
        let tls = fit_plane(&m, PlaneFit::Centroid, DVec3::ZERO).unwrap();
        assert_eq!(tls.normal.abs(), DVec3::Z);
    }
}
