//! The position grid of `KHR_mesh_quantization`, as the GLB writer quantizes a scene mesh:
//! here, beside the scene, so that a LOD chain can measure what the quantized file will hold
//! without linking the writer.

/// Bits of a quantized position, per axis, on a grid over the mesh's bounding box (gltfpack's
/// default, `-vp 14`).
pub const POSITION_BITS: u32 = 14;
/// The grid the GLB writer's quantization (`curvlod_io::GlbOptions::quantize`) snaps a scene
/// mesh's positions to: `offset + step · q`
/// for integers `q` in `0..2^POSITION_BITS` on each axis, one uniform step over the mesh's
/// bounding box (every primitive of the mesh on one grid, so that they still meet). The node
/// that instances the mesh carries `offset` and `step` as its dequantization transform.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionGrid {
    /// The bounding box's smallest corner.
    pub offset: [f32; 3],
    /// The grid's spacing: the box's longest side over `2^POSITION_BITS − 1`.
    pub step: f32,
}

impl PositionGrid {
    /// The grid over `points`' bounding box; `None` when there are none.
    pub fn of(points: impl IntoIterator<Item = [f32; 3]>) -> Option<PositionGrid> {
        let mut min = [f32::INFINITY; 3];
        let mut max = [f32::NEG_INFINITY; 3];
        let mut any = false;
        for p in points {
            any = true;
            for k in 0..3 {
                min[k] = min[k].min(p[k]);
                max[k] = max[k].max(p[k]);
            }
        }
        if !any {
            return None;
        }
        let extent = (0..3).map(|k| max[k] - min[k]).fold(0.0f32, f32::max);
        let levels = ((1u32 << POSITION_BITS) - 1) as f32;
        let step = if extent > 0.0 && extent.is_finite() {
            extent / levels
        } else {
            1.0
        };
        Some(PositionGrid { offset: min, step })
    }

    /// The grid of a scene mesh: over the positions its primitives' triangles use (what
    /// the quantizing GLB writer writes, and what a measurement of the quantized mesh snaps to).
    pub fn over<'a>(
        primitives: impl IntoIterator<Item = &'a curvlod_mesh::Mesh>,
    ) -> Option<PositionGrid> {
        PositionGrid::of(primitives.into_iter().flat_map(|mesh| {
            mesh.triangles()
                .iter()
                .flatten()
                .map(|&i| mesh.positions()[i as usize].to_array())
        }))
    }

    /// The grid point nearest `p`, as integers.
    pub fn quantize(&self, p: [f32; 3]) -> [u16; 3] {
        let top = ((1u32 << POSITION_BITS) - 1) as f32;
        std::array::from_fn(|k| {
            ((p[k] - self.offset[k]) / self.step)
                .round()
                .clamp(0.0, top) as u16
        })
    }

    /// `p` snapped to the grid: what a reader sees after dequantization.
    pub fn snap(&self, p: [f32; 3]) -> [f32; 3] {
        let q = self.quantize(p);
        std::array::from_fn(|k| self.offset[k] + self.step * q[k] as f32)
    }

    /// The furthest a point moves when snapped: half the grid's diagonal step.
    pub fn max_error(&self) -> f32 {
        0.5 * 3f32.sqrt() * self.step
    }
}
