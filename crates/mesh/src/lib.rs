//! The shared mesh type of curvlod.
//!
//! A [`Mesh`] keeps two views of one surface:
//!
//! * **welded positions** and **triangles** over them, for topology and geometry: two corners
//!   that sit at the same place are the same vertex, whatever their normals or UVs say;
//! * **wedges** (attribute vertices): every corner of every triangle points at a wedge, and each
//!   wedge carries one position index plus its own normal, UV sets and colour. A UV seam is two
//!   wedges over one position. Wedges are the file's own vertices, in the file's order, so a
//!   mesh read from OBJ or glTF writes back unchanged.
//!
//! Without attributes the wedges are the positions themselves (wedge `i` is position `i`).
//!
//! What this crate is not for: reading or writing files (`curvlod-io`), or any algorithm beyond
//! the topology and geometry queries every other crate needs.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod builder;
mod geometry;
mod progress;
pub mod shapes;
mod topology;

pub use builder::{MeshBuilder, Weld};
pub use geometry::{closest_on_triangle, Aabb, Normalization};
pub use glam::{Vec2, Vec3, Vec4};
pub use progress::Progress;
pub use topology::{component_floor, Edge, Topology, TopologyReport, TriangleFloor};

use thiserror::Error;

/// Per-wedge attributes. Every present array has one entry per wedge.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Attributes {
    /// Normals, one per wedge, as the file stores them: usually unit length, but not always
    /// (some scans store unnormalized ones), so algorithms normalize before they compare.
    pub normals: Option<Vec<Vec3>>,
    /// Texture coordinate sets (TEXCOORD_0, TEXCOORD_1, ...), each one per wedge.
    pub uvs: Vec<Vec<Vec2>>,
    /// Linear RGBA colours, one per wedge.
    pub colors: Option<Vec<Vec4>>,
}

impl Attributes {
    /// True when no attribute is present.
    pub fn is_empty(&self) -> bool {
        self.normals.is_none() && self.uvs.is_empty() && self.colors.is_none()
    }

    /// The number of wedges the present arrays describe, or `None` without attributes.
    pub fn len(&self) -> Option<usize> {
        self.normals
            .as_ref()
            .map(Vec::len)
            .or_else(|| self.uvs.first().map(Vec::len))
            .or_else(|| self.colors.as_ref().map(Vec::len))
    }

    fn check_lengths(&self, wedges: usize) -> Result<(), MeshError> {
        let bad = |what: &'static str, len: usize| {
            if len == wedges {
                Ok(())
            } else {
                Err(MeshError::AttributeLength { what, len, wedges })
            }
        };
        if let Some(n) = &self.normals {
            bad("normals", n.len())?;
        }
        for uv in &self.uvs {
            bad("uvs", uv.len())?;
        }
        if let Some(c) = &self.colors {
            bad("colors", c.len())?;
        }
        Ok(())
    }

    /// Appends a copy of wedge `w`'s attributes (a new wedge, the last); returns its index.
    pub fn push_copy(&mut self, w: usize) -> usize {
        if let Some(n) = &mut self.normals {
            n.push(n[w]);
        }
        for uv in &mut self.uvs {
            uv.push(uv[w]);
        }
        if let Some(c) = &mut self.colors {
            c.push(c[w]);
        }
        self.len().unwrap_or(0) - 1
    }

    /// The attributes of the wedges listed in `keep`, in that order.
    pub fn select(&self, keep: &[u32]) -> Attributes {
        fn pick<T: Copy>(v: &[T], keep: &[u32]) -> Vec<T> {
            keep.iter().map(|&i| v[i as usize]).collect()
        }
        Attributes {
            normals: self.normals.as_ref().map(|n| pick(n, keep)),
            uvs: self.uvs.iter().map(|uv| pick(uv, keep)).collect(),
            colors: self.colors.as_ref().map(|c| pick(c, keep)),
        }
    }
}

/// A named per-position scalar (a PLY vertex property such as `confidence`, or a curvature).
#[derive(Clone, Debug, PartialEq)]
pub struct VertexScalar {
    /// The property name, as read or as it will be written.
    pub name: String,
    /// One value per position.
    pub values: Vec<f32>,
}

/// What is wrong with the parts handed to [`Mesh::from_parts`].
#[derive(Debug, Error, PartialEq)]
pub enum MeshError {
    /// A triangle names a position that does not exist.
    #[error("triangle {triangle} refers to position {index}, but there are only {len} positions")]
    PositionOutOfRange {
        /// The triangle.
        triangle: usize,
        /// The index it holds.
        index: u32,
        /// How many positions exist.
        len: usize,
    },
    /// A corner names a wedge that does not exist.
    #[error("triangle {triangle} refers to wedge {index}, but there are only {len} wedges")]
    WedgeOutOfRange {
        /// The triangle.
        triangle: usize,
        /// The index it holds.
        index: u32,
        /// How many wedges exist.
        len: usize,
    },
    /// A wedge names a position that does not exist.
    #[error("wedge {wedge} refers to position {index}, but there are only {len} positions")]
    WedgePositionOutOfRange {
        /// The wedge.
        wedge: usize,
        /// The index it holds.
        index: u32,
        /// How many positions exist.
        len: usize,
    },
    /// A corner's wedge sits at another position than the triangle's corner.
    #[error("triangle {triangle} corner {corner}: wedge sits at position {wedge_position}, the triangle at {position}")]
    CornerMismatch {
        /// The triangle.
        triangle: usize,
        /// The corner (0, 1 or 2).
        corner: usize,
        /// The position the wedge names.
        wedge_position: u32,
        /// The position the triangle names.
        position: u32,
    },
    /// An attribute array does not have one entry per wedge.
    #[error("{what} has {len} entries for {wedges} wedges")]
    AttributeLength {
        /// Which attribute.
        what: &'static str,
        /// Its length.
        len: usize,
        /// The number of wedges.
        wedges: usize,
    },
    /// A per-triangle or per-position array has the wrong length.
    #[error("{what} has {len} entries, expected {expected}")]
    Length {
        /// Which array.
        what: String,
        /// Its length.
        len: usize,
        /// The expected length.
        expected: usize,
    },
    /// A position is NaN or infinite.
    #[error("position {index} is not finite: {value:?}")]
    NonFinite {
        /// The position.
        index: usize,
        /// Its value.
        value: [f32; 3],
    },
}

/// A triangle mesh: welded positions, triangles over them, and attribute wedges with seams.
///
/// Invariants (checked by [`Mesh::from_parts`]): every index is in range, every corner's wedge
/// sits at the triangle's position for that corner, every attribute array has one entry per
/// wedge, `materials` is empty or has one entry per triangle, every scalar has one value per
/// position, and every position is finite.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    wedge_positions: Vec<u32>,
    corners: Vec<[u32; 3]>,
    attributes: Attributes,
    materials: Vec<u32>,
    scalars: Vec<VertexScalar>,
}

/// The parts a [`Mesh`] is made of, for building one by hand or taking one apart.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshParts {
    /// Welded positions.
    pub positions: Vec<Vec3>,
    /// Triangles over `positions`.
    pub triangles: Vec<[u32; 3]>,
    /// For each wedge, its position. Empty means "one wedge per position".
    pub wedge_positions: Vec<u32>,
    /// For each triangle, its three wedges. Empty means "the wedges are the positions".
    pub corners: Vec<[u32; 3]>,
    /// Per-wedge attributes.
    pub attributes: Attributes,
    /// Per-triangle material (or group) index; empty means all 0.
    pub materials: Vec<u32>,
    /// Per-position named scalars.
    pub scalars: Vec<VertexScalar>,
}

impl MeshParts {
    /// Fills empty `wedge_positions` and `corners` with "one wedge per position".
    fn with_default_wedges(mut self) -> MeshParts {
        if self.wedge_positions.is_empty() && self.corners.is_empty() {
            self.wedge_positions = (0..self.positions.len() as u32).collect();
            self.corners = self.triangles.clone();
        }
        self
    }

    /// Checks every invariant listed on [`Mesh`], naming the first element that breaks one.
    fn check(&self) -> Result<(), MeshError> {
        let MeshParts {
            positions,
            triangles,
            wedge_positions,
            corners,
            attributes,
            materials,
            scalars,
        } = self;
        for (index, p) in positions.iter().enumerate() {
            if !p.is_finite() {
                return Err(MeshError::NonFinite {
                    index,
                    value: p.to_array(),
                });
            }
        }
        let np = positions.len();
        for (t, tri) in triangles.iter().enumerate() {
            for &i in tri {
                if i as usize >= np {
                    return Err(MeshError::PositionOutOfRange {
                        triangle: t,
                        index: i,
                        len: np,
                    });
                }
            }
        }
        if corners.len() != triangles.len() {
            return Err(MeshError::Length {
                what: "corners".into(),
                len: corners.len(),
                expected: triangles.len(),
            });
        }
        for (w, &p) in wedge_positions.iter().enumerate() {
            if p as usize >= np {
                return Err(MeshError::WedgePositionOutOfRange {
                    wedge: w,
                    index: p,
                    len: np,
                });
            }
        }
        let nw = wedge_positions.len();
        for (t, (c, tri)) in corners.iter().zip(triangles).enumerate() {
            for k in 0..3 {
                let w = c[k];
                if w as usize >= nw {
                    return Err(MeshError::WedgeOutOfRange {
                        triangle: t,
                        index: w,
                        len: nw,
                    });
                }
                if wedge_positions[w as usize] != tri[k] {
                    return Err(MeshError::CornerMismatch {
                        triangle: t,
                        corner: k,
                        wedge_position: wedge_positions[w as usize],
                        position: tri[k],
                    });
                }
            }
        }
        attributes.check_lengths(nw)?;
        if !materials.is_empty() && materials.len() != triangles.len() {
            return Err(MeshError::Length {
                what: "materials".into(),
                len: materials.len(),
                expected: triangles.len(),
            });
        }
        for s in scalars {
            if s.values.len() != np {
                return Err(MeshError::Length {
                    what: format!("scalar {}", s.name),
                    len: s.values.len(),
                    expected: np,
                });
            }
        }
        Ok(())
    }
}

impl Mesh {
    /// A mesh from positions and triangles alone, without attributes.
    pub fn from_triangles(
        positions: Vec<Vec3>,
        triangles: Vec<[u32; 3]>,
    ) -> Result<Mesh, MeshError> {
        Mesh::from_parts(MeshParts {
            positions,
            triangles,
            ..MeshParts::default()
        })
    }

    /// A mesh from its parts, checking every invariant listed on [`Mesh`].
    pub fn from_parts(parts: MeshParts) -> Result<Mesh, MeshError> {
        let parts = parts.with_default_wedges();
        parts.check()?;
        Ok(Mesh::from_checked_parts(parts))
    }

    /// A mesh from parts whose invariants the caller has established, as [`MeshBuilder`] does
    /// while it welds: checking them again measured a sixth of reading a binary PLY (the
    /// 199k-triangle turbine blade). Debug builds check anyway.
    pub(crate) fn from_trusted_parts(parts: MeshParts) -> Mesh {
        let parts = parts.with_default_wedges();
        debug_assert_eq!(parts.check(), Ok(()));
        Mesh::from_checked_parts(parts)
    }

    fn from_checked_parts(parts: MeshParts) -> Mesh {
        let MeshParts {
            positions,
            triangles,
            wedge_positions,
            corners,
            attributes,
            materials,
            scalars,
        } = parts;
        Mesh {
            positions,
            triangles,
            wedge_positions,
            corners,
            attributes,
            materials,
            scalars,
        }
    }

    /// Takes the mesh apart (the inverse of [`Mesh::from_parts`]).
    pub fn into_parts(self) -> MeshParts {
        MeshParts {
            positions: self.positions,
            triangles: self.triangles,
            wedge_positions: self.wedge_positions,
            corners: self.corners,
            attributes: self.attributes,
            materials: self.materials,
            scalars: self.scalars,
        }
    }

    /// This mesh with one colour per position (`colors[p]` for position `p`) as its wedges'
    /// colours: every wedge takes its position's, replacing any colours it had. For a field
    /// computed per position, such as curvature, drawn on the surface.
    pub fn with_position_colors(mut self, colors: &[Vec4]) -> Result<Mesh, MeshError> {
        if colors.len() != self.positions.len() {
            return Err(MeshError::Length {
                what: "per-position colors".into(),
                len: colors.len(),
                expected: self.positions.len(),
            });
        }
        self.attributes.colors = Some(
            self.wedge_positions
                .iter()
                .map(|&p| colors[p as usize])
                .collect(),
        );
        Ok(self)
    }

    /// Welded positions.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Triangles over [`Mesh::positions`].
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// For each wedge, the position it sits at.
    pub fn wedge_positions(&self) -> &[u32] {
        &self.wedge_positions
    }

    /// For each triangle, its three wedges (same corner order as [`Mesh::triangles`]).
    pub fn corners(&self) -> &[[u32; 3]] {
        &self.corners
    }

    /// Per-wedge attributes.
    pub fn attributes(&self) -> &Attributes {
        &self.attributes
    }

    /// Per-triangle material index (0 for every triangle when the mesh has none).
    pub fn material(&self, triangle: usize) -> u32 {
        self.materials.get(triangle).copied().unwrap_or(0)
    }

    /// Per-triangle material indices; empty when the mesh has none.
    pub fn materials(&self) -> &[u32] {
        &self.materials
    }

    /// Named per-position scalars.
    pub fn scalars(&self) -> &[VertexScalar] {
        &self.scalars
    }

    /// Adds (or replaces) a named per-position scalar.
    pub fn set_scalar(&mut self, name: &str, values: Vec<f32>) -> Result<(), MeshError> {
        if values.len() != self.positions.len() {
            return Err(MeshError::Length {
                what: format!("scalar {name}"),
                len: values.len(),
                expected: self.positions.len(),
            });
        }
        match self.scalars.iter_mut().find(|s| s.name == name) {
            Some(s) => s.values = values,
            None => self.scalars.push(VertexScalar {
                name: name.to_string(),
                values,
            }),
        }
        Ok(())
    }

    /// Number of welded positions.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Number of wedges (attribute vertices).
    pub fn wedge_count(&self) -> usize {
        self.wedge_positions.len()
    }

    /// True when the wedges are the positions (no seams, wedge `i` is position `i`).
    pub fn wedges_are_positions(&self) -> bool {
        self.wedge_positions.len() == self.positions.len()
            && self
                .wedge_positions
                .iter()
                .enumerate()
                .all(|(i, &p)| p as usize == i)
    }

    /// The three corner positions of triangle `t`.
    pub fn triangle_positions(&self, t: usize) -> [Vec3; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// Applies `f` to every position (for example a node transform or a normalization).
    /// Normals are transformed with `normal_f` and renormalized.
    pub fn transform(&mut self, f: impl Fn(Vec3) -> Vec3, normal_f: impl Fn(Vec3) -> Vec3) {
        for p in &mut self.positions {
            *p = f(*p);
        }
        if let Some(n) = &mut self.attributes.normals {
            for v in n {
                *v = normal_f(*v).normalize_or_zero();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn position_colors_reach_every_wedge_of_their_position() {
        // Two triangles sharing the edge 1–2, each with its own three wedges: positions 1 and
        // 2 have two wedges each.
        let mesh = Mesh::from_parts(MeshParts {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::ONE],
            triangles: vec![[0, 1, 2], [2, 1, 3]],
            wedge_positions: vec![0, 1, 2, 2, 1, 3],
            corners: vec![[0, 1, 2], [3, 4, 5]],
            ..MeshParts::default()
        })
        .unwrap();
        let colors: Vec<Vec4> = (0..4).map(|i| Vec4::splat(i as f32)).collect();
        let colored = mesh.clone().with_position_colors(&colors).unwrap();
        let wedge_colors = colored.attributes().colors.as_ref().unwrap();
        assert_eq!(wedge_colors.len(), 6);
        for (w, &p) in colored.wedge_positions().iter().enumerate() {
            assert_eq!(wedge_colors[w], colors[p as usize]);
        }
        assert_eq!(colored.positions(), mesh.positions());
        assert!(matches!(
            mesh.with_position_colors(&colors[..3]),
            Err(MeshError::Length {
                len: 3,
                expected: 4,
                ..
            })
        ));
    }
}
