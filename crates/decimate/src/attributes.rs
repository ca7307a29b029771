//! Per-wedge attributes as flat channels, and assembling the output mesh.

use curvlod_mesh::{Attributes, Mesh, MeshError, MeshParts, Vec2, Vec3, Vec4, VertexScalar};

use crate::AttributeWeights;

/// Which attribute arrays a mesh has, flattened into channels in this order: normal (3), each
/// UV set (2), colour (4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Layout {
    normals: bool,
    uv_sets: usize,
    colors: bool,
}

impl Layout {
    pub(crate) fn of(attributes: &Attributes) -> Layout {
        Layout {
            normals: attributes.normals.is_some(),
            uv_sets: attributes.uvs.len(),
            colors: attributes.colors.is_some(),
        }
    }

    /// The first channel of the first UV set, if there is one.
    pub(crate) fn uv_offset(&self) -> Option<usize> {
        (self.uv_sets > 0).then_some(3 * self.normals as usize)
    }

    /// Number of channels.
    pub(crate) fn channels(&self) -> usize {
        3 * self.normals as usize + 2 * self.uv_sets + 4 * self.colors as usize
    }

    /// The weight of every channel.
    pub(crate) fn weights(&self, w: &AttributeWeights) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.channels());
        if self.normals {
            out.extend([w.normal as f64; 3]);
        }
        for _ in 0..self.uv_sets {
            out.extend([w.uv as f64; 2]);
        }
        if self.colors {
            out.extend([w.color as f64; 4]);
        }
        out
    }

    /// Wedge `w`'s channels. Normals are normalized: the attribute weights and the quadrics
    /// assume unit normals, and files do not always hold them (the horse's PLY normals run
    /// from 0.05 to 13 in length). Left as they are, the lengths make a field that varies
    /// across the surface for no geometric reason, the attribute quadrics then outweigh the
    /// geometric ones, and the placement follows the lengths off the surface.
    pub(crate) fn gather(&self, a: &Attributes, w: usize, out: &mut [f64]) {
        let mut i = 0;
        if let Some(n) = &a.normals {
            let unit = n[w].as_dvec3().normalize_or_zero();
            out[i..i + 3].copy_from_slice(&unit.to_array());
            i += 3;
        }
        for uv in &a.uvs {
            out[i..i + 2].copy_from_slice(&uv[w].as_dvec2().to_array());
            i += 2;
        }
        if let Some(c) = &a.colors {
            out[i..i + 4].copy_from_slice(&c[w].as_dvec4().to_array());
        }
    }

    /// Sets wedge `w`'s channels from `v` (normals are renormalized).
    pub(crate) fn scatter(&self, a: &mut Attributes, w: usize, v: &[f32]) {
        let old = a.normals.as_ref().map(|n| n[w]);
        self.put(a, w, v);
        if let (Some(n), Some(old)) = (&mut a.normals, old) {
            n[w] = n[w].normalize_or(old);
        }
    }

    /// Wedge `w`'s channels as they are stored, bit for bit (what [`Layout::put`] writes back).
    pub(crate) fn stored(&self, a: &Attributes, w: usize, out: &mut [f32]) {
        let mut i = 0;
        if let Some(n) = &a.normals {
            out[i..i + 3].copy_from_slice(&n[w].to_array());
            i += 3;
        }
        for uv in &a.uvs {
            out[i..i + 2].copy_from_slice(&uv[w].to_array());
            i += 2;
        }
        if let Some(c) = &a.colors {
            out[i..i + 4].copy_from_slice(&c[w].to_array());
        }
    }

    /// [`Layout::scatter`], then `v` becomes what was stored (its normal renormalized), for
    /// the record.
    pub(crate) fn scatter_stored(&self, a: &mut Attributes, w: usize, v: &mut [f32]) {
        self.scatter(a, w, v);
        if let Some(n) = &a.normals {
            v[..3].copy_from_slice(&n[w].to_array());
        }
    }

    /// Sets wedge `w`'s channels to `v` as they are: a replay writes what the run stored
    /// ([`crate::CollapseRecord`]), which renormalizing again could move by a rounding.
    pub(crate) fn put(&self, a: &mut Attributes, w: usize, v: &[f32]) {
        let mut i = 0;
        if let Some(n) = &mut a.normals {
            n[w] = Vec3::new(v[0], v[1], v[2]);
            i += 3;
        }
        for uv in &mut a.uvs {
            uv[w] = Vec2::new(v[i], v[i + 1]);
            i += 2;
        }
        if let Some(c) = &mut a.colors {
            c[w] = Vec4::new(v[i], v[i + 1], v[i + 2], v[i + 3]);
        }
    }
}

/// The positions and wedges made during a run, past the input's: a cut handle
/// ([`crate::Stage::Handles`]) splits a position in two, and with attributes each of its
/// wedges on the side that moves.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Grown {
    /// Per new position: the input position it was split from (for its scalars).
    pub(crate) vertex_source: Vec<u32>,
    /// Per new wedge: its position.
    pub(crate) wedge_position: Vec<u32>,
}

impl Grown {
    /// The input position that position `v` is, or was split from.
    pub(crate) fn input_position(&self, mesh: &Mesh, v: u32) -> u32 {
        let n = mesh.vertex_count();
        if (v as usize) < n {
            v
        } else {
            self.vertex_source[v as usize - n]
        }
    }

    /// The position of wedge `w`.
    pub(crate) fn wedge_position_of(&self, mesh: &Mesh, w: u32) -> u32 {
        let n = mesh.wedge_count();
        if (w as usize) < n {
            mesh.wedge_positions()[w as usize]
        } else {
            self.wedge_position[w as usize - n]
        }
    }

    /// The input position a new position `new` split from `from` goes back to (`from`'s own,
    /// when `from` is new too); `new` must be the next position.
    pub(crate) fn source_of(&self, new: u32, from: u32) -> u32 {
        let n = new as usize - self.vertex_source.len();
        if (from as usize) < n {
            from
        } else {
            self.vertex_source[from as usize - n]
        }
    }
}

/// Builds the output mesh from the input and the surviving triangles: `faces` yields, for each
/// kept input triangle, its index, its positions and its wedges (wedge indices are only read
/// when `attributes` is given). Positions and wedges are renumbered in order of first use, so
/// the output has nothing unreferenced; materials and per-position scalars follow. Positions
/// and wedges past the input's are the ones splits made (`grown`).
pub(crate) fn assemble(
    mesh: &Mesh,
    positions: &[Vec3],
    attributes: Option<&Attributes>,
    grown: &Grown,
    faces: impl Iterator<Item = (usize, [u32; 3], [u32; 3])>,
) -> Result<Mesh, MeshError> {
    const NONE: u32 = u32::MAX;
    let mut pos_map = vec![NONE; positions.len()];
    let mut wedge_map = vec![
        NONE;
        if attributes.is_some() {
            mesh.wedge_count() + grown.wedge_position.len()
        } else {
            0
        }
    ];
    let mut kept_pos: Vec<u32> = Vec::new();
    let mut kept_wedges: Vec<u32> = Vec::new();
    let mut triangles = Vec::new();
    let mut corners = Vec::new();
    let mut materials = Vec::new();
    for (f, t, c) in faces {
        let t = t.map(|v| {
            if pos_map[v as usize] == NONE {
                pos_map[v as usize] = kept_pos.len() as u32;
                kept_pos.push(v);
            }
            pos_map[v as usize]
        });
        triangles.push(t);
        if attributes.is_some() {
            corners.push(c.map(|w| {
                if wedge_map[w as usize] == NONE {
                    wedge_map[w as usize] = kept_wedges.len() as u32;
                    kept_wedges.push(w);
                }
                wedge_map[w as usize]
            }));
        }
        if !mesh.materials().is_empty() {
            materials.push(mesh.material(f));
        }
    }
    let wedge_positions = kept_wedges
        .iter()
        .map(|&w| pos_map[grown.wedge_position_of(mesh, w) as usize])
        .collect();
    let scalars = mesh
        .scalars()
        .iter()
        .map(|s| VertexScalar {
            name: s.name.clone(),
            values: kept_pos
                .iter()
                .map(|&v| s.values[grown.input_position(mesh, v) as usize])
                .collect(),
        })
        .collect();
    Mesh::from_parts(MeshParts {
        positions: kept_pos.iter().map(|&v| positions[v as usize]).collect(),
        triangles,
        wedge_positions,
        corners,
        attributes: attributes
            .map(|a| a.select(&kept_wedges))
            .unwrap_or_default(),
        materials,
        scalars,
    })
}
