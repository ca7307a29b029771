//! Bounding boxes, the unit-cube normalization, normals, and the nearest point of a triangle.

use glam::{DVec3, Vec3};

use crate::Mesh;

/// An axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// The smallest corner.
    pub min: Vec3,
    /// The largest corner.
    pub max: Vec3,
}

impl Aabb {
    /// The box around `points`, or `None` when there are none.
    pub fn from_points(points: &[Vec3]) -> Option<Aabb> {
        let first = *points.first()?;
        let (min, max) = points
            .iter()
            .fold((first, first), |(lo, hi), &p| (lo.min(p), hi.max(p)));
        Some(Aabb { min, max })
    }

    /// Side lengths.
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }

    /// Length of the diagonal.
    pub fn diagonal(&self) -> f32 {
        self.size().length()
    }

    /// The longest side.
    pub fn longest_side(&self) -> f32 {
        self.size().max_element()
    }

    /// The centre.
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }
}

/// The map from model space to the unit cube: `p' = (p - offset) * scale`, so that the bounding
/// box's smallest corner goes to the origin and its longest side to length 1 (the model
/// "bounded by a unit cube" of "Analysis of surface curvature for polygonal models").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Normalization {
    /// Subtracted first (the bounding box's smallest corner).
    pub offset: Vec3,
    /// Then multiplied (1 / the longest side; 1 for a mesh with no extent).
    pub scale: f32,
}

impl Normalization {
    /// Model space to the unit cube.
    pub fn apply(&self, p: Vec3) -> Vec3 {
        (p - self.offset) * self.scale
    }

    /// The unit cube back to model space.
    pub fn invert(&self, p: Vec3) -> Vec3 {
        p / self.scale + self.offset
    }
}

impl Mesh {
    /// The bounding box of the positions referenced or not, or `None` for a mesh without any.
    pub fn bounding_box(&self) -> Option<Aabb> {
        Aabb::from_points(self.positions())
    }

    /// The normalization that maps this mesh into the unit cube (longest side 1).
    pub fn normalization(&self) -> Normalization {
        match self.bounding_box() {
            Some(b) if b.longest_side() > 0.0 => Normalization {
                offset: b.min,
                scale: 1.0 / b.longest_side(),
            },
            Some(b) => Normalization {
                offset: b.min,
                scale: 1.0,
            },
            None => Normalization {
                offset: Vec3::ZERO,
                scale: 1.0,
            },
        }
    }

    /// A copy of this mesh scaled into the unit cube, with the normalization used.
    pub fn normalized(&self) -> (Mesh, Normalization) {
        let n = self.normalization();
        let mut m = self.clone();
        m.transform(|p| n.apply(p), |v| v);
        (m, n)
    }

    /// The (unnormalized) cross product of triangle `t`'s edges, in f64: its direction is the
    /// face normal and its length twice the area.
    pub fn face_cross(&self, t: usize) -> DVec3 {
        let [a, b, c] = self.triangle_positions(t).map(|p| p.as_dvec3());
        (b - a).cross(c - a)
    }

    /// Area of triangle `t`.
    pub fn face_area(&self, t: usize) -> f64 {
        0.5 * self.face_cross(t).length()
    }

    /// Total surface area.
    pub fn area(&self) -> f64 {
        (0..self.triangle_count()).map(|t| self.face_area(t)).sum()
    }

    /// Unit face normals (zero for zero-area triangles).
    pub fn face_normals(&self) -> Vec<Vec3> {
        (0..self.triangle_count())
            .map(|t| self.face_cross(t).normalize_or_zero().as_vec3())
            .collect()
    }

    /// Area-weighted unit vertex normals over the welded positions (zero where no triangle
    /// with area touches the vertex).
    pub fn vertex_normals(&self) -> Vec<Vec3> {
        let mut acc = vec![DVec3::ZERO; self.vertex_count()];
        for (t, tri) in self.triangles().iter().enumerate() {
            let n = self.face_cross(t);
            for &i in tri {
                acc[i as usize] += n;
            }
        }
        acc.into_iter()
            .map(|n| n.normalize_or_zero().as_vec3())
            .collect()
    }
}

/// The point of triangle `abc` nearest to `p`, with its barycentric coordinates: the
/// Voronoi-region walk of Ericson, "Real-Time Collision Detection" (2005), §5.1.5 (vertex
/// regions, then edge regions, then the face), in f64.
pub fn closest_on_triangle(p: DVec3, [a, b, c]: &[DVec3; 3]) -> (DVec3, [f64; 3]) {
    let (a, b, c) = (*a, *b, *c);
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, [1.0, 0.0, 0.0]);
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return (b, [0.0, 1.0, 0.0]);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + ab * v, [1.0 - v, v, 0.0]);
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return (c, [0.0, 0.0, 1.0]);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + ac * w, [1.0 - w, 0.0, w]);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * w, [0.0, 1.0 - w, w]);
    }
    let sum = va + vb + vc;
    if sum.is_nan() || sum <= 0.0 {
        // A sliver whose area rounds away: the nearest of its edges' points.
        return [(a, b, 0, 1), (b, c, 1, 2), (a, c, 0, 2)]
            .into_iter()
            .map(|(s, e, i, j)| {
                let d = e - s;
                let t = if d.length_squared() > 0.0 {
                    ((p - s).dot(d) / d.length_squared()).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let mut barycentric = [0.0; 3];
                barycentric[i] = 1.0 - t;
                barycentric[j] = t;
                (s + d * t, barycentric)
            })
            .min_by(|x, y| {
                (p - x.0)
                    .length_squared()
                    .total_cmp(&(p - y.0).length_squared())
            })
            .expect("three edges");
    }
    let (v, w) = (vb / sum, vc / sum);
    (a + ab * v + ac * w, [1.0 - v - w, v, w])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn triangle() -> Mesh {
        Mesh::from_triangles(
            vec![
                Vec3::new(1.0, 1.0, 1.0),
                Vec3::new(3.0, 1.0, 1.0),
                Vec3::new(1.0, 2.0, 1.0),
            ],
            vec![[0, 1, 2]],
        )
        .unwrap()
    }

    #[test]
    fn normalization_maps_longest_side_to_one() {
        let (m, n) = triangle().normalized();
        let b = m.bounding_box().unwrap();
        assert_eq!(b.min, Vec3::ZERO);
        assert_eq!(b.longest_side(), 1.0);
        assert_eq!(n.invert(Vec3::new(1.0, 0.5, 0.0)), Vec3::new(3.0, 2.0, 1.0));
    }

    #[test]
    fn area_and_normal_of_a_right_triangle() {
        let m = triangle();
        assert_eq!(m.face_area(0), 1.0);
        assert_eq!(m.face_normals()[0], Vec3::Z);
        assert!(m.vertex_normals().iter().all(|&n| n == Vec3::Z));
    }

    #[test]
    fn nearest_points_on_a_triangle() {
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        let near = |p: DVec3| closest_on_triangle(p, &[a, b, c]).0;
        assert_eq!(
            near(DVec3::new(0.25, 0.25, 1.0)),
            DVec3::new(0.25, 0.25, 0.0)
        );
        assert_eq!(near(DVec3::new(-1.0, -1.0, 0.0)), a);
        assert_eq!(near(DVec3::new(2.0, -0.5, 0.0)), b);
        assert_eq!(near(DVec3::new(0.5, -1.0, 3.0)), DVec3::new(0.5, 0.0, 0.0));
        assert_eq!(near(DVec3::new(1.0, 1.0, 0.0)), DVec3::new(0.5, 0.5, 0.0));
    }
}
