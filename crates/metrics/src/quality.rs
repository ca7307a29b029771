//! Triangle quality: the smallest angles, and how many triangles are slivers.

use curvlod_mesh::Mesh;
use serde::Serialize;

/// A triangle whose smallest angle is under this many degrees is a sliver. Five degrees is
/// where a triangle's aspect ratio passes about 11:1, the point at which interpolated normals
/// and rasterization visibly break down.
pub const SLIVER_DEGREES: f64 = 5.0;

/// The angle quality of a mesh's triangles.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TriangleQuality {
    /// Number of triangles measured.
    pub triangles: usize,
    /// The smallest angle of any triangle, in degrees (0 for a degenerate one, 60 at best;
    /// 0 for a mesh without triangles).
    pub min_angle_degrees: f64,
    /// The mean over triangles of each one's smallest angle, in degrees.
    pub mean_min_angle_degrees: f64,
    /// Share of triangles (0 to 1) whose smallest angle is under [`SLIVER_DEGREES`]; degenerate
    /// triangles count as slivers.
    pub sliver_share: f64,
}

/// The smallest interior angle of the triangle `a, b, c`, in degrees; 0 when it is degenerate.
pub fn min_angle_degrees(a: glam::DVec3, b: glam::DVec3, c: glam::DVec3) -> f64 {
    let angle = |p: glam::DVec3, q: glam::DVec3, r: glam::DVec3| {
        let (u, v) = (q - p, r - p);
        // atan2(|u × v|, u · v) stays accurate near 0° and 180°, where acos of a cosine does not.
        u.cross(v).length().atan2(u.dot(v))
    };
    if (b - a).cross(c - a) == glam::DVec3::ZERO {
        return 0.0;
    }
    angle(a, b, c)
        .min(angle(b, c, a))
        .min(angle(c, a, b))
        .to_degrees()
}

/// Measures the smallest angle of every triangle of `mesh`.
pub fn triangle_quality(mesh: &Mesh) -> TriangleQuality {
    let n = mesh.triangle_count();
    let (mut min, mut sum, mut slivers) = (f64::INFINITY, 0.0, 0usize);
    for t in 0..n {
        let [a, b, c] = mesh.triangle_positions(t).map(|p| p.as_dvec3());
        let angle = min_angle_degrees(a, b, c);
        min = min.min(angle);
        sum += angle;
        slivers += usize::from(angle < SLIVER_DEGREES);
    }
    if n == 0 {
        return TriangleQuality {
            triangles: 0,
            min_angle_degrees: 0.0,
            mean_min_angle_degrees: 0.0,
            sliver_share: 0.0,
        };
    }
    TriangleQuality {
        triangles: n,
        min_angle_degrees: min,
        mean_min_angle_degrees: sum / n as f64,
        sliver_share: slivers as f64 / n as f64,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DVec3, Vec3};

    #[test]
    fn an_equilateral_triangle_has_a_minimum_angle_of_sixty_degrees() {
        let h = 3f32.sqrt() / 2.0;
        let m = Mesh::from_triangles(
            vec![Vec3::ZERO, Vec3::X, Vec3::new(0.5, h, 0.0)],
            vec![[0, 1, 2]],
        )
        .unwrap();
        let q = triangle_quality(&m);
        assert!((q.min_angle_degrees - 60.0).abs() < 1e-5, "{q:?}");
        assert_eq!(q.sliver_share, 0.0);
    }

    #[test]
    fn a_right_isosceles_triangle_has_forty_five_degrees() {
        assert!((min_angle_degrees(DVec3::ZERO, DVec3::X, DVec3::Y) - 45.0).abs() < 1e-12);
    }

    #[test]
    fn thin_and_degenerate_triangles_are_slivers() {
        let m = Mesh::from_triangles(
            vec![
                Vec3::ZERO,
                Vec3::X,
                Vec3::new(0.5, 0.02, 0.0), // about 2.3° at the base corners
                Vec3::new(2.0, 0.0, 0.0),  // collinear with 0 and 1
                Vec3::new(0.0, 1.0, 0.0),
            ],
            vec![[0, 1, 2], [0, 1, 3], [0, 1, 4]],
        )
        .unwrap();
        let q = triangle_quality(&m);
        assert_eq!(q.min_angle_degrees, 0.0);
        assert!((q.sliver_share - 2.0 / 3.0).abs() < 1e-12);
        let thin = 0.04f64.atan().to_degrees();
        assert!(
            (min_angle_degrees(DVec3::ZERO, DVec3::X, DVec3::new(0.5, 0.02, 0.0)) - thin).abs()
                < 1e-9
        );
    }
}
