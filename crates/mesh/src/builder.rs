//! Building a [`Mesh`] from a file's own vertices: welding positions, keeping wedges.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hash, Hasher};

use glam::{Vec2, Vec3, Vec4};

use crate::{Attributes, Mesh, MeshError, MeshParts, VertexScalar};

/// How vertices are welded into positions.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Weld {
    /// Vertices with bit-identical positions become one (`-0.0` and `0.0` are one too).
    #[default]
    Exact,
    /// Vertices closer than this distance (per axis, on a grid of this cell size, to the first
    /// vertex of a cell or its neighbours) become one.
    Epsilon(f32),
    /// No welding: every file vertex is its own position.
    None,
}

/// Collects a file's vertices (positions with optional attributes) and triangles over them,
/// then welds them into a [`Mesh`]. Each file vertex becomes one wedge, in order, so that
/// attributes and seams write back unchanged.
#[derive(Clone, Debug, Default)]
pub struct MeshBuilder {
    weld: Weld,
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    uvs: Vec<Vec<Vec2>>,
    colors: Vec<Vec4>,
    triangles: Vec<[u32; 3]>,
    materials: Vec<u32>,
    scalars: Vec<VertexScalar>,
}

impl MeshBuilder {
    /// An empty builder that welds bit-identical positions.
    pub fn new() -> MeshBuilder {
        MeshBuilder::default()
    }

    /// Sets the welding rule.
    pub fn weld(mut self, weld: Weld) -> MeshBuilder {
        self.weld = weld;
        self
    }

    /// Reserves room for `vertices` vertices and `triangles` triangles.
    pub fn reserve(&mut self, vertices: usize, triangles: usize) {
        self.positions.reserve(vertices);
        self.triangles.reserve(triangles);
    }

    /// Adds a vertex and returns its index (the wedge index it will have in the mesh).
    pub fn add_vertex(&mut self, position: Vec3) -> u32 {
        self.positions.push(position);
        (self.positions.len() - 1) as u32
    }

    /// Adds many vertices at once.
    pub fn add_vertices(&mut self, positions: &[Vec3]) {
        self.positions.extend_from_slice(positions);
    }

    /// Number of vertices added so far.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Sets one normal per vertex (call after adding every vertex, or keep it in step).
    pub fn set_normals(&mut self, normals: Vec<Vec3>) {
        self.normals = normals;
    }

    /// Adds a texture-coordinate set with one UV per vertex.
    pub fn add_uv_set(&mut self, uvs: Vec<Vec2>) {
        self.uvs.push(uvs);
    }

    /// Sets one colour per vertex.
    pub fn set_colors(&mut self, colors: Vec<Vec4>) {
        self.colors = colors;
    }

    /// Adds a per-vertex scalar property (one value per vertex).
    pub fn add_scalar(&mut self, name: &str, values: Vec<f32>) {
        self.scalars.push(VertexScalar {
            name: name.to_string(),
            values,
        });
    }

    /// Adds a triangle over vertex indices, with material 0.
    pub fn add_triangle(&mut self, t: [u32; 3]) {
        self.triangles.push(t);
    }

    /// Adds many triangles at once, with material 0. Takes `triangles` as it is when the
    /// builder has none yet, so that a reader hands over its list without a copy.
    pub fn add_triangles(&mut self, triangles: Vec<[u32; 3]>) {
        if self.triangles.is_empty() {
            self.triangles = triangles;
        } else {
            self.triangles.extend_from_slice(&triangles);
        }
    }

    /// Adds a triangle with a material (or group) index.
    pub fn add_triangle_with_material(&mut self, t: [u32; 3], material: u32) {
        if self.materials.len() < self.triangles.len() {
            self.materials.resize(self.triangles.len(), 0);
        }
        self.triangles.push(t);
        self.materials.push(material);
    }

    /// Number of triangles added so far.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Welds and checks. Errors name the first bad element (a non-finite vertex, an index out of
    /// range, an attribute array of the wrong length).
    pub fn build(self) -> Result<Mesh, MeshError> {
        let MeshBuilder {
            weld,
            positions,
            normals,
            uvs,
            colors,
            triangles,
            mut materials,
            scalars,
        } = self;
        let n = positions.len();
        for (index, p) in positions.iter().enumerate() {
            if !p.is_finite() {
                return Err(MeshError::NonFinite {
                    index,
                    value: p.to_array(),
                });
            }
        }
        // The largest index first (a loop the compiler vectorizes): only a bad file pays for
        // the search of the first bad triangle.
        let max_index = triangles.iter().flatten().fold(0, |m, &i| m.max(i));
        if !triangles.is_empty() && max_index as usize >= n {
            for (t, tri) in triangles.iter().enumerate() {
                if let Some(&i) = tri.iter().find(|&&i| i as usize >= n) {
                    return Err(MeshError::PositionOutOfRange {
                        triangle: t,
                        index: i,
                        len: n,
                    });
                }
            }
        }
        let attributes = Attributes {
            normals: (!normals.is_empty()).then_some(normals),
            uvs,
            colors: (!colors.is_empty()).then_some(colors),
        };
        attributes.check_lengths(n)?;
        if materials.iter().all(|&m| m == 0) {
            materials.clear();
        } else {
            materials.resize(triangles.len(), 0);
        }
        let (welded, remap) = weld_positions(&positions, weld);
        let has_attributes = !attributes.is_empty();
        let welded_triangles: Vec<[u32; 3]> = triangles
            .iter()
            .map(|t| t.map(|i| remap[i as usize]))
            .collect();
        let scalars = scalars
            .into_iter()
            .map(|s| {
                if s.values.len() != n {
                    return Err(MeshError::Length {
                        what: format!("scalar {}", s.name),
                        len: s.values.len(),
                        expected: n,
                    });
                }
                let mut values = vec![0.0; welded.len()];
                for (v, &r) in s.values.iter().zip(&remap) {
                    values[r as usize] = *v;
                }
                Ok(VertexScalar {
                    name: s.name,
                    values,
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let parts = if has_attributes {
            MeshParts {
                positions: welded,
                triangles: welded_triangles,
                wedge_positions: remap,
                corners: triangles,
                attributes,
                materials,
                scalars,
            }
        } else {
            MeshParts {
                positions: welded,
                triangles: welded_triangles,
                materials,
                scalars,
                ..MeshParts::default()
            }
        };
        // Every invariant of `Mesh` holds by construction: indices were checked above, the
        // weld maps every wedge to a welded position, and corners are the wedges.
        Ok(Mesh::from_trusted_parts(parts))
    }
}

/// The bit pattern of a position, the exact weld's key (`-0.0` made `+0.0` first).
#[derive(Clone, Copy, PartialEq, Eq)]
struct PositionBits([u32; 3]);

impl PositionBits {
    fn of(p: Vec3) -> PositionBits {
        // Adding 0.0 turns -0.0 into +0.0, so the two zeros hash and compare alike.
        PositionBits([
            (p.x + 0.0).to_bits(),
            (p.y + 0.0).to_bits(),
            (p.z + 0.0).to_bits(),
        ])
    }
}

impl Hash for PositionBits {
    /// One folded 64×64→128-bit multiply of the 96 bits (the wyhash/foldhash mix), whose high
    /// and low bits both depend on every input bit, as hashbrown's bucket index (low bits) and
    /// tag (high bits) need. Hashing `[u32; 3]` as a slice through a byte hasher took three
    /// rounds and a length prefix; SipHash took a third of the weld's time. Keys are
    /// coordinates, not attacker-chosen strings worth the DoS protection of SipHash.
    fn hash<H: Hasher>(&self, state: &mut H) {
        const K0: u64 = 0x243f_6a88_85a3_08d3;
        const K1: u64 = 0x1319_8a2e_0370_7344;
        let [x, y, z] = self.0.map(u64::from);
        let product = u128::from((x | y << 32) ^ K0) * u128::from(z ^ K1);
        state.write_u64(product as u64 ^ (product >> 64) as u64);
    }
}

/// Passes on the one word that [`PositionBits`] hashes to.
#[derive(Default)]
struct PassThroughHasher(u64);

impl Hasher for PassThroughHasher {
    fn write(&mut self, _: &[u8]) {
        unreachable!("PositionBits hashes one u64")
    }

    fn write_u64(&mut self, x: u64) {
        self.0 = x;
    }

    fn finish(&self) -> u64 {
        self.0
    }
}

/// Welds `positions` by `weld`, returning the unique positions (in order of first appearance)
/// and, for every input position, its index among them.
pub(crate) fn weld_positions(positions: &[Vec3], weld: Weld) -> (Vec<Vec3>, Vec<u32>) {
    match weld {
        Weld::None => (positions.to_vec(), (0..positions.len() as u32).collect()),
        Weld::Exact => {
            let mut map: HashMap<PositionBits, u32, BuildHasherDefault<PassThroughHasher>> =
                HashMap::with_capacity_and_hasher(positions.len(), Default::default());
            let mut unique = Vec::with_capacity(positions.len());
            let remap = positions
                .iter()
                .map(|&p| {
                    *map.entry(PositionBits::of(p)).or_insert_with(|| {
                        unique.push(p);
                        (unique.len() - 1) as u32
                    })
                })
                .collect();
            (unique, remap)
        }
        Weld::Epsilon(eps) => {
            let eps = eps.max(f32::MIN_POSITIVE);
            // Far from the origin (or for a tiny eps) cells saturate at the i32 range; they
            // stay correct, since a match is decided by the distance, and the neighbours of
            // a saturated cell wrap instead of overflowing.
            let cell = |p: Vec3| (p / eps).floor().as_ivec3();
            let mut grid: HashMap<glam::IVec3, Vec<u32>> = HashMap::new();
            let mut unique: Vec<Vec3> = Vec::new();
            let remap = positions
                .iter()
                .map(|&p| {
                    let c = cell(p);
                    let mut found = None;
                    'search: for dz in -1..=1 {
                        for dy in -1..=1 {
                            for dx in -1..=1 {
                                if let Some(list) =
                                    grid.get(&c.wrapping_add(glam::IVec3::new(dx, dy, dz)))
                                {
                                    for &u in list {
                                        if (unique[u as usize] - p).abs().max_element() <= eps {
                                            found = Some(u);
                                            break 'search;
                                        }
                                    }
                                }
                            }
                        }
                    }
                    found.unwrap_or_else(|| {
                        unique.push(p);
                        let u = (unique.len() - 1) as u32;
                        grid.entry(c).or_default().push(u);
                        u
                    })
                })
                .collect();
            (unique, remap)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad_with_seam() -> MeshBuilder {
        // Two triangles sharing an edge, but with their own copies of the shared corners.
        let mut b = MeshBuilder::new();
        for p in [
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            Vec3::X,
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::Y,
        ] {
            b.add_vertex(p);
        }
        b.add_triangle([0, 1, 2]);
        b.add_triangle([3, 4, 5]);
        b
    }

    #[test]
    fn exact_weld_merges_bit_identical_positions_and_keeps_wedges() {
        let mut b = quad_with_seam();
        b.add_uv_set((0..6).map(|i| Vec2::splat(i as f32)).collect());
        let m = b.build().unwrap();
        assert_eq!(m.vertex_count(), 4);
        assert_eq!(m.wedge_count(), 6);
        assert_eq!(m.triangles(), &[[0, 1, 2], [1, 3, 2]]);
        assert_eq!(m.corners(), &[[0, 1, 2], [3, 4, 5]]);
        assert_eq!(m.attributes().uvs[0][4], Vec2::splat(4.0));
    }

    #[test]
    fn without_attributes_wedges_are_positions() {
        let m = quad_with_seam().build().unwrap();
        assert!(m.wedges_are_positions());
        assert_eq!(m.corners(), m.triangles());
    }

    #[test]
    fn negative_zero_welds_with_zero() {
        let mut b = MeshBuilder::new();
        b.add_vertex(Vec3::new(0.0, 0.0, 0.0));
        b.add_vertex(Vec3::new(-0.0, 0.0, 0.0));
        assert_eq!(b.build().unwrap().vertex_count(), 1);
    }

    #[test]
    fn epsilon_weld_merges_close_positions_only() {
        let mut b = MeshBuilder::new().weld(Weld::Epsilon(1e-3));
        b.add_vertex(Vec3::new(0.0, 0.0, 0.0));
        b.add_vertex(Vec3::new(0.0005, 0.0, 0.0));
        b.add_vertex(Vec3::new(0.01, 0.0, 0.0));
        assert_eq!(b.build().unwrap().vertex_count(), 2);
    }

    #[test]
    fn epsilon_weld_far_from_the_origin_does_not_overflow() {
        // Found by fuzzing (fuzz/regressions/simplify): p / eps saturated at i32::MAX and
        // the neighbour cell's index overflowed.
        let mut b = MeshBuilder::new().weld(Weld::Epsilon(1e-30));
        b.add_vertex(Vec3::new(3e38, -3e38, 0.0));
        b.add_vertex(Vec3::new(3e38, -3e38, 0.0));
        b.add_vertex(Vec3::new(-3e38, 3e38, 1.0));
        assert_eq!(b.build().unwrap().vertex_count(), 2);
    }

    #[test]
    fn non_finite_vertex_is_reported_by_index() {
        let mut b = MeshBuilder::new();
        b.add_vertex(Vec3::ZERO);
        b.add_vertex(Vec3::new(f32::NAN, 0.0, 0.0));
        assert!(matches!(
            b.build(),
            Err(MeshError::NonFinite { index: 1, .. })
        ));
    }

    #[test]
    fn index_out_of_range_is_reported_by_triangle() {
        let mut b = MeshBuilder::new();
        b.add_vertex(Vec3::ZERO);
        b.add_triangle([0, 0, 5]);
        assert_eq!(
            b.build(),
            Err(MeshError::PositionOutOfRange {
                triangle: 0,
                index: 5,
                len: 1
            })
        );
    }

    #[test]
    fn scalars_follow_the_weld() {
        let mut b = quad_with_seam();
        b.add_scalar("q", vec![0.0, 1.0, 2.0, 1.0, 4.0, 2.0]);
        let m = b.build().unwrap();
        assert_eq!(m.scalars()[0].values, vec![0.0, 1.0, 2.0, 4.0]);
    }
}
