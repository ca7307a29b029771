//! Exact mode: the h → 0 limit of the voxel measure, with no voxels.
//!
//! A surface piece with unit normal m marks ‖m‖₁/h² cells per unit area, each with one point
//! on the piece. As h shrinks, the sums over the points of a ball therefore become integrals
//! over the triangles clipped to the ball with the density w = ‖m‖₁ (the h² cancels):
//!
//! * N → ∫w dA, Σq → ∫w q dA, Σqqᵀ → ∫w qqᵀ dA (the plane fit is unchanged);
//! * Σ|d|/(N·R) → ∫w |n·q − c| dA / (R ∫w dA), integrated exactly by splitting each triangle
//!   along the fitted plane, where the distance keeps one sign;
//! * N/OptPlane → ∫w dA / (πR²‖n‖₁).
//!
//! The density is what voxels do, not a choice: where the normal turns within the ball (large
//! R on a sphere) the limit differs from a plain area integral by a few per cent.
//!
//! A triangle's plane meets the ball in a disc; every integral over (polygon ∩ disc) is a
//! signed sum, over the polygon's edges, of triangles from the disc centre (where the edge is
//! inside) and circular sectors (where it is outside), each integrated in closed form.

use glam::DVec3;

use crate::fit::{fit_plane, Moments, PlaneFit};
use crate::measure::Sample;

/// Triangles per BVH leaf: small enough that a ball query tests few extra triangles.
const LEAF_SIZE: usize = 4;

struct Node {
    min: DVec3,
    max: DVec3,
    /// Leaf: first triangle in `order`; inner: index of the second child (the first follows).
    index: u32,
    /// Leaf: number of triangles; inner: 0.
    count: u32,
}

/// The triangles of the normalized model with a bounding-volume hierarchy for ball queries.
pub(crate) struct ExactSurface {
    triangles: Vec<[DVec3; 3]>,
    order: Vec<u32>,
    nodes: Vec<Node>,
}

fn bounds(tris: &[[DVec3; 3]], ids: &[u32]) -> (DVec3, DVec3) {
    ids.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &t| {
            let [a, b, c] = tris[t as usize];
            (lo.min(a).min(b).min(c), hi.max(a).max(b).max(c))
        },
    )
}

impl ExactSurface {
    /// The hierarchy over `triangles` (normalized model coordinates).
    pub fn new(triangles: Vec<[DVec3; 3]>) -> ExactSurface {
        let mut order: Vec<u32> = (0..triangles.len() as u32).collect();
        let mut nodes = Vec::new();
        build(&triangles, &mut order, 0, &mut nodes);
        ExactSurface {
            triangles,
            order,
            nodes,
        }
    }

    fn for_each_near(&self, v: DVec3, r: f64, mut f: impl FnMut(&[DVec3; 3])) {
        let mut stack = vec![0u32];
        while let Some(i) = stack.pop() {
            let node = &self.nodes[i as usize];
            let gap = (node.min - v).max(v - node.max).max(DVec3::ZERO);
            if gap.length_squared() > r * r {
                continue;
            }
            if node.count > 0 {
                let s = node.index as usize;
                for &t in &self.order[s..s + node.count as usize] {
                    f(&self.triangles[t as usize]);
                }
            } else {
                stack.push(i + 1);
                stack.push(node.index);
            }
        }
    }

    /// The measure at `v` (normalized coordinates) for a ball of radius `r`.
    pub fn sample(&self, v: DVec3, r: f64, fit: PlaneFit) -> Sample {
        let mut m = Moments::default();
        let mut count = 0u32;
        self.for_each_near(v, r, |tri| {
            let rel = [tri[0] - v, tri[1] - v, tri[2] - v];
            let piece = polygon_ball_moments(&rel, r);
            if piece.n > 0.0 {
                count += 1;
                let w = density(&rel);
                m.n += w * piece.n;
                m.s1 += w * piece.s1;
                for k in 0..6 {
                    m.s2[k] += w * piece.s2[k];
                }
            }
        });
        let Some(plane) = fit_plane(&m, fit, v) else {
            return Sample::undefined(count);
        };
        let mut abs_sum = 0.0;
        let mut above = Vec::with_capacity(4);
        let mut below = Vec::with_capacity(4);
        self.for_each_near(v, r, |tri| {
            let rel = [tri[0] - v, tri[1] - v, tri[2] - v];
            split(&rel, plane.normal, plane.offset, &mut above, &mut below);
            let w = density(&rel);
            for piece in [&above, &below] {
                if piece.len() >= 3 {
                    let pm = polygon_ball_moments(piece, r);
                    abs_sum += w * (plane.normal.dot(pm.s1) - plane.offset * pm.n).abs();
                }
            }
        });
        Sample::measured(count, plane, m.n, abs_sum, r, r)
    }
}

/// Voxel points per unit area, times h²: ‖m‖₁ of the unit normal.
fn density(tri: &[DVec3; 3]) -> f64 {
    (tri[1] - tri[0])
        .cross(tri[2] - tri[0])
        .normalize_or_zero()
        .abs()
        .element_sum()
}

fn build(tris: &[[DVec3; 3]], ids: &mut [u32], offset: u32, nodes: &mut Vec<Node>) {
    let (min, max) = bounds(tris, ids);
    let me = nodes.len();
    nodes.push(Node {
        min,
        max,
        index: offset,
        count: ids.len() as u32,
    });
    if ids.len() <= LEAF_SIZE {
        return;
    }
    let centroid = |t: u32| {
        let [a, b, c] = tris[t as usize];
        a + b + c
    };
    let axis = (max - min).max_position();
    let mid = ids.len() / 2;
    ids.select_nth_unstable_by(mid, |&a, &b| {
        centroid(a)[axis].total_cmp(&centroid(b)[axis])
    });
    let (left, right) = ids.split_at_mut(mid);
    build(tris, left, offset, nodes);
    let second = nodes.len() as u32;
    build(tris, right, offset + mid as u32, nodes);
    nodes[me].index = second;
    nodes[me].count = 0;
}

/// Splits a triangle by the plane `n·q = c` into the parts above and below it.
fn split(tri: &[DVec3; 3], n: DVec3, c: f64, above: &mut Vec<DVec3>, below: &mut Vec<DVec3>) {
    above.clear();
    below.clear();
    for i in 0..3 {
        let (a, b) = (tri[i], tri[(i + 1) % 3]);
        let (da, db) = (n.dot(a) - c, n.dot(b) - c);
        if da >= 0.0 {
            above.push(a);
        }
        if da <= 0.0 {
            below.push(a);
        }
        if (da > 0.0 && db < 0.0) || (da < 0.0 && db > 0.0) {
            let p = a + (b - a) * (da / (da - db));
            above.push(p);
            below.push(p);
        }
    }
}

/// Area, first and second moments of the convex planar polygon `poly` (relative to the ball
/// centre) intersected with the ball of radius `r`.
fn polygon_ball_moments(poly: &[DVec3], r: f64) -> Moments {
    // Newell's normal: the polygon is ordered here, unlike voxel points.
    let mut normal = DVec3::ZERO;
    for i in 0..poly.len() {
        normal += poly[i].cross(poly[(i + 1) % poly.len()]);
    }
    let len = normal.length();
    if !(len.is_finite() && len > 0.0) {
        return Moments::default();
    }
    let m = normal / len;
    let delta = m.dot(poly[0]);
    if delta.abs() >= r {
        return Moments::default();
    }
    let centre = m * delta;
    let rho = (r * r - delta * delta).sqrt();
    let e1 = m.any_orthonormal_vector();
    let e2 = m.cross(e1);
    let flat: Vec<[f64; 2]> = poly
        .iter()
        .map(|&p| [(p - centre).dot(e1), (p - centre).dot(e2)])
        .collect();
    let [a, su, sw, suu, suw, sww] = disc_polygon_moments(&flat, rho);
    if !(a.is_finite() && a > 0.0) {
        return Moments::default();
    }
    let first = e1 * su + e2 * sw;
    let s1 = centre * a + first;
    let outer = |x: DVec3, y: DVec3| {
        [
            x.x * y.x,
            x.x * y.y,
            x.x * y.z,
            x.y * y.y,
            x.y * y.z,
            x.z * y.z,
        ]
    };
    let cc = outer(centre, centre);
    let cf = outer(centre, first);
    let fc = outer(first, centre);
    let e11 = outer(e1, e1);
    let e12 = outer(e1, e2);
    let e21 = outer(e2, e1);
    let e22 = outer(e2, e2);
    let mut s2 = [0.0; 6];
    for k in 0..6 {
        s2[k] = a * cc[k] + cf[k] + fc[k] + suu * e11[k] + suw * (e12[k] + e21[k]) + sww * e22[k];
    }
    Moments { n: a, s1, s2 }
}

/// ∫ (1, u, w, u², uw, w²) over the counter-clockwise convex polygon `pts` intersected with
/// the disc of radius `rho` around the origin.
fn disc_polygon_moments(pts: &[[f64; 2]], rho: f64) -> [f64; 6] {
    let mut acc = [0.0; 6];
    let add = |acc: &mut [f64; 6], m: [f64; 6]| {
        for k in 0..6 {
            acc[k] += m[k];
        }
    };
    for i in 0..pts.len() {
        let p = pts[i];
        let q = pts[(i + 1) % pts.len()];
        let d = [q[0] - p[0], q[1] - p[1]];
        let a = d[0] * d[0] + d[1] * d[1];
        if a == 0.0 {
            continue;
        }
        let b = 2.0 * (p[0] * d[0] + p[1] * d[1]);
        let c = p[0] * p[0] + p[1] * p[1] - rho * rho;
        let disc = b * b - 4.0 * a * c;
        let (s0, s1) = if disc > 0.0 {
            let sq = disc.sqrt();
            (
                ((-b - sq) / (2.0 * a)).clamp(0.0, 1.0),
                ((-b + sq) / (2.0 * a)).clamp(0.0, 1.0),
            )
        } else {
            (1.0, 0.0)
        };
        if s0 >= s1 {
            add(&mut acc, sector(p, q, rho));
            continue;
        }
        let at = |t: f64| [p[0] + t * d[0], p[1] + t * d[1]];
        let (p0, p1) = (at(s0), at(s1));
        if s0 > 0.0 {
            add(&mut acc, sector(p, p0, rho));
        }
        add(&mut acc, fan_triangle(p0, p1));
        if s1 < 1.0 {
            add(&mut acc, sector(p1, q, rho));
        }
    }
    acc
}

/// Moments of the signed triangle (origin, p, q).
fn fan_triangle(p: [f64; 2], q: [f64; 2]) -> [f64; 6] {
    let a = 0.5 * (p[0] * q[1] - p[1] * q[0]);
    let (sx, sy) = (p[0] + q[0], p[1] + q[1]);
    [
        a,
        a * sx / 3.0,
        a * sy / 3.0,
        a / 12.0 * (p[0] * p[0] + q[0] * q[0] + sx * sx),
        a / 12.0 * (p[0] * p[1] + q[0] * q[1] + sx * sy),
        a / 12.0 * (p[1] * p[1] + q[1] * q[1] + sy * sy),
    ]
}

/// Moments of the signed circular sector of radius `rho` from the direction of `p` to that of
/// `q` (the shorter way round).
fn sector(p: [f64; 2], q: [f64; 2], rho: f64) -> [f64; 6] {
    let alpha = p[1].atan2(p[0]);
    let theta = (p[0] * q[1] - p[1] * q[0]).atan2(p[0] * q[0] + p[1] * q[1]);
    let beta = alpha + theta;
    let (r2, r3, r4) = (rho * rho, rho * rho * rho, rho * rho * rho * rho);
    let (sa, ca, sb, cb) = (alpha.sin(), alpha.cos(), beta.sin(), beta.cos());
    let s2 = (2.0 * beta).sin() - (2.0 * alpha).sin();
    [
        0.5 * r2 * theta,
        r3 / 3.0 * (sb - sa),
        r3 / 3.0 * (ca - cb),
        r4 / 4.0 * (theta / 2.0 + s2 / 4.0),
        r4 / 4.0 * (sb * sb - sa * sa) / 2.0,
        r4 / 4.0 * (theta / 2.0 - s2 / 4.0),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_disc_inside_a_big_square_has_the_disc_moments() {
        let square = [[-2.0, -2.0], [2.0, -2.0], [2.0, 2.0], [-2.0, 2.0]];
        let [a, su, sw, suu, suw, sww] = disc_polygon_moments(&square, 0.5);
        let pi = std::f64::consts::PI;
        assert!((a - pi * 0.25).abs() < 1e-14);
        assert!(su.abs() < 1e-14 && sw.abs() < 1e-14 && suw.abs() < 1e-14);
        // ∫x² over a disc = π ρ⁴ / 4.
        assert!((suu - pi * 0.0625 / 4.0).abs() < 1e-14);
        assert!((sww - suu).abs() < 1e-14);
    }

    #[test]
    fn a_small_triangle_inside_the_disc_keeps_its_own_moments() {
        let tri = [[0.1, 0.0], [0.3, 0.05], [0.0, 0.2]];
        let m = disc_polygon_moments(&tri, 1.0);
        let exact = {
            let mut s = [0.0; 6];
            for k in 0..3 {
                let f = fan_triangle(tri[k], tri[(k + 1) % 3]);
                for j in 0..6 {
                    s[j] += f[j];
                }
            }
            s
        };
        for j in 0..6 {
            assert!((m[j] - exact[j]).abs() < 1e-15, "{m:?} vs {exact:?}");
        }
    }

    #[test]
    fn a_half_plane_cut_of_the_disc_has_half_the_area_and_the_known_centroid() {
        // The half-disc u ≥ 0: area πρ²/2, centroid 4ρ/(3π).
        let half = [[0.0, -3.0], [3.0, -3.0], [3.0, 3.0], [0.0, 3.0]];
        let [a, su, ..] = disc_polygon_moments(&half, 1.0);
        let pi = std::f64::consts::PI;
        assert!((a - pi / 2.0).abs() < 1e-14);
        assert!((su / a - 4.0 / (3.0 * pi)).abs() < 1e-14);
    }
}
