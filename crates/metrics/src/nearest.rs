//! Nearest-point-on-mesh queries, through parry's `TriMesh` and its BVH.

use curvlod_mesh::Mesh;
use glam::DVec3;
use parry3d::math::Vector;
use parry3d::query::PointQueryWithLocation;
use parry3d::shape::TriMesh;

use crate::MetricsError;

/// The point of a surface nearest to a query point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nearest {
    /// The nearest point.
    pub point: DVec3,
    /// The triangle of the indexed mesh that holds it (on an edge or a vertex: one of the
    /// triangles there, the one the BVH query reported).
    pub triangle: u32,
    /// Its barycentric coordinates in that triangle.
    pub barycentric: [f64; 3],
    /// The distance from the query point.
    pub distance: f64,
}

/// A mesh's surface, indexed for nearest-point queries (a bounding-volume hierarchy over its
/// triangles). Triangles of zero area are left out: they add no surface, only a line or a
/// point their neighbours already hold, and their normal is undefined.
pub struct SurfaceIndex {
    trimesh: TriMesh,
    /// For each triangle of `trimesh`, its index in the mesh.
    triangles: Vec<u32>,
}

impl SurfaceIndex {
    /// Indexes `mesh`. Fails when no triangle has area.
    pub fn new(mesh: &Mesh) -> Result<SurfaceIndex, MetricsError> {
        let kept: Vec<u32> = (0..mesh.triangle_count())
            .filter(|&t| mesh.face_cross(t) != DVec3::ZERO)
            .map(|t| t as u32)
            .collect();
        if kept.is_empty() {
            return Err(MetricsError::NoSurface {
                mesh: "the indexed mesh",
            });
        }
        let vertices = mesh
            .positions()
            .iter()
            .map(|p| Vector::new(p.x, p.y, p.z))
            .collect();
        let indices = kept.iter().map(|&t| mesh.triangles()[t as usize]).collect();
        // TriMesh::new refuses only an empty index buffer, ruled out above.
        let trimesh = TriMesh::new(vertices, indices).expect("a non-empty index buffer");
        Ok(SurfaceIndex {
            trimesh,
            triangles: kept,
        })
    }

    /// The point of the surface nearest to `p`. The query runs in f32 (parry's precision and the
    /// meshes' own), so distances carry an error of about 1e-7 of the coordinates' magnitude;
    /// the distance itself is taken in f64 from `p`.
    pub fn nearest(&self, p: DVec3) -> Nearest {
        let q = Vector::new(p.x as f32, p.y as f32, p.z as f32);
        let (projection, (part, location)) =
            self.trimesh.project_local_point_and_get_location(q, false);
        let point = DVec3::new(
            projection.point.x as f64,
            projection.point.y as f64,
            projection.point.z as f64,
        );
        // `solid = false` never reports `OnSolid`, the one location without coordinates.
        let barycentric = location
            .barycentric_coordinates()
            .map_or([1.0 / 3.0; 3], |b| b.map(f64::from));
        Nearest {
            point,
            triangle: self.triangles[part as usize],
            barycentric,
            distance: (p - point).length(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use curvlod_mesh::shapes;
    use glam::Vec3;

    #[test]
    fn a_point_above_a_grid_projects_straight_down() {
        let index = SurfaceIndex::new(&shapes::grid(4, 4)).unwrap();
        let n = index.nearest(DVec3::new(0.3, 0.6, 0.25));
        assert!((n.point - DVec3::new(0.3, 0.6, 0.0)).length() < 1e-6);
        assert!((n.distance - 0.25).abs() < 1e-6);
    }

    #[test]
    fn barycentric_coordinates_rebuild_the_point_in_the_mesh_triangle() {
        let mesh = shapes::icosphere(1.0, 1);
        let index = SurfaceIndex::new(&mesh).unwrap();
        let n = index.nearest(DVec3::new(0.9, -0.4, 1.3));
        let [a, b, c] = mesh
            .triangle_positions(n.triangle as usize)
            .map(|p| p.as_dvec3());
        let rebuilt = a * n.barycentric[0] + b * n.barycentric[1] + c * n.barycentric[2];
        assert!((rebuilt - n.point).length() < 1e-6);
    }

    #[test]
    fn zero_area_triangles_are_skipped_and_a_mesh_of_them_is_refused() {
        let flat = Mesh::from_triangles(vec![Vec3::ZERO, Vec3::X, Vec3::X * 2.0], vec![[0, 1, 2]])
            .unwrap();
        assert!(matches!(
            SurfaceIndex::new(&flat),
            Err(MetricsError::NoSurface { .. })
        ));
        let mixed = Mesh::from_triangles(
            vec![Vec3::ZERO, Vec3::X, Vec3::X * 2.0, Vec3::Y],
            vec![[0, 1, 2], [0, 1, 3]],
        )
        .unwrap();
        let n = SurfaceIndex::new(&mixed)
            .unwrap()
            .nearest(DVec3::new(0.2, 0.2, 1.0));
        assert_eq!(n.triangle, 1);
    }
}
