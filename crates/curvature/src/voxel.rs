//! The sparse octree voxelization (section 4, step 1, of "Analysis of surface curvature for
//! polygonal models") and one surface point per marked cell.
//!
//! Coordinates here are *cell units of the finest depth* `D`: the root cell is
//! `[0, 2^D]³`, the normalized model's `[0, 1]` maps to `[0.5, 2^D − 0.5]`, so that the root
//! spans `[−h/2, 1 + h/2]` in model units with `h = 1 / (2^D − 1)` (docs/curvature.md, "The grid").
//! Cell boundaries are integers, so clipping against a cell uses exact planes.
//!
//! The octree is built per triangle, top-down: a triangle starts at the deepest cell that
//! holds its whole bounding box and descends only into the children it overlaps (exact
//! separating-axis test, Akenine-Möller 2001), so only marked cells are ever subdivided. In
//! the last two levels the triangle is instead cut along the cell planes into its pieces per
//! finest cell (exact too, and the pieces give the surface points). A cell is marked when a
//! piece with area lies in it. The marked finest cells, sorted by Morton code, then *are* the
//! octree: the cells of a coarser depth `d` are the runs of equal `code >> 3(D − d)`, and
//! a coarse cell's point is the area-weighted mean of its children's.

use glam::DVec3;
use rayon::prelude::*;

/// Where the point of a marked cell sits.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PointPlacement {
    /// The area-weighted centroid of the surface inside the cell (the clip polygons of all
    /// triangles with that cell). On the surface, and the same whatever the triangulation.
    #[default]
    Surface,
    /// The cell centre, as in the paper. Adds a noise floor of about 0.39·h/R that depends
    /// on the surface's orientation (docs/curvature.md, "The points of a ball").
    Centers,
}

/// A surface piece smaller than this (in finest-cell face areas) is a touch, not an overlap:
/// the separating-axis test counts a triangle that meets a cell in an edge or a corner, and
/// rounding can give such a touch a width of a few ulps. Real pieces of a mesh whose
/// triangles are at least 1e-6 cells wide are many orders larger.
const MIN_PIECE_AREA: f64 = 1e-12;

/// The marked cells of one depth and their points.
#[derive(Clone, Debug)]
pub(crate) struct Level {
    /// The depth (the root is depth 0).
    pub depth: u32,
    /// Cell coordinates at this depth, in Morton order.
    pub cells: Vec<[u32; 3]>,
    /// One point per cell, in cell units of this depth (cell `i` spans `[i, i + 1]`).
    pub points: Vec<DVec3>,
}

/// Spreads the low 21 bits of `v` to every third bit.
fn spread(v: u32) -> u64 {
    let mut x = v as u64 & 0x1f_ffff;
    x = (x | (x << 32)) & 0x1f00000000ffff;
    x = (x | (x << 16)) & 0x1f0000ff0000ff;
    x = (x | (x << 8)) & 0x100f00f00f00f00f;
    x = (x | (x << 4)) & 0x10c30c30c30c30c3;
    x = (x | (x << 2)) & 0x1249249249249249;
    x
}

fn compact(mut x: u64) -> u32 {
    x &= 0x1249249249249249;
    x = (x | (x >> 2)) & 0x10c30c30c30c30c3;
    x = (x | (x >> 4)) & 0x100f00f00f00f00f;
    x = (x | (x >> 8)) & 0x1f0000ff0000ff;
    x = (x | (x >> 16)) & 0x1f00000000ffff;
    x = (x | (x >> 32)) & 0x1f_ffff;
    x as u32
}

fn morton(c: [u32; 3]) -> u64 {
    spread(c[0]) | (spread(c[1]) << 1) | (spread(c[2]) << 2)
}

fn unmorton(k: u64) -> [u32; 3] {
    [compact(k), compact(k >> 1), compact(k >> 2)]
}

/// Exact triangle-box overlap by separating axes (Akenine-Möller, "Fast 3D triangle-box
/// overlap testing", 2001): the 3 box normals, the triangle normal and the 9 edge cross
/// products. Closed sets: touching counts as overlapping.
pub(crate) fn triangle_box_overlap(tri: &[DVec3; 3], center: DVec3, half: f64) -> bool {
    let v = [tri[0] - center, tri[1] - center, tri[2] - center];
    let lo = v[0].min(v[1]).min(v[2]);
    let hi = v[0].max(v[1]).max(v[2]);
    if lo.cmpgt(DVec3::splat(half)).any() || hi.cmplt(DVec3::splat(-half)).any() {
        return false;
    }
    let e = [v[1] - v[0], v[2] - v[1], v[0] - v[2]];
    let normal = e[0].cross(e[1]);
    let r = half * normal.abs().element_sum();
    if normal.dot(v[0]).abs() > r {
        return false;
    }
    for edge in e {
        for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
            let a = axis.cross(edge);
            let p = [a.dot(v[0]), a.dot(v[1]), a.dot(v[2])];
            let lo = p[0].min(p[1]).min(p[2]);
            let hi = p[0].max(p[1]).max(p[2]);
            let r = half * a.abs().element_sum();
            if lo > r || hi < -r {
                return false;
            }
        }
    }
    true
}

/// A convex polygon: a triangle clipped by the six planes of a box has at most 9 corners.
#[derive(Clone, Copy)]
struct Polygon {
    v: [DVec3; 9],
    n: usize,
}

impl Polygon {
    fn triangle(t: &[DVec3; 3]) -> Polygon {
        let mut v = [DVec3::ZERO; 9];
        v[..3].copy_from_slice(t);
        Polygon { v, n: 3 }
    }

    const EMPTY: Polygon = Polygon {
        v: [DVec3::ZERO; 9],
        n: 0,
    };

    /// The part with `p[axis] >= plane` (`keep_above`) or `p[axis] <= plane`, into `out`.
    fn clip_into(&self, axis: usize, plane: f64, keep_above: bool, out: &mut Polygon) {
        let inside = |p: &DVec3| {
            if keep_above {
                p[axis] >= plane
            } else {
                p[axis] <= plane
            }
        };
        out.n = 0;
        // Wholly on one side: the loop below would copy every corner in order, or none.
        let n_inside = self.v[..self.n].iter().filter(|p| inside(p)).count();
        if n_inside == self.n {
            out.v[..self.n].copy_from_slice(&self.v[..self.n]);
            out.n = self.n;
            return;
        }
        if n_inside == 0 {
            return;
        }
        for i in 0..self.n {
            let next = if i + 1 == self.n { 0 } else { i + 1 };
            let (a, b) = (self.v[i], self.v[next]);
            let (ia, ib) = (inside(&a), inside(&b));
            if ia && out.n < 9 {
                out.v[out.n] = a;
                out.n += 1;
            }
            if ia != ib && out.n < 9 {
                let t = (plane - a[axis]) / (b[axis] - a[axis]);
                let mut p = a + (b - a) * t;
                // The crossing lies on the plane; say so exactly, so that pieces on both
                // sides of a cell boundary share it bit for bit.
                p[axis] = plane;
                out.v[out.n] = p;
                out.n += 1;
            }
        }
    }

    /// The parts with `p[axis] <= plane` (`below`) and `p[axis] >= plane` (`above`), in one
    /// pass: each crossing is computed once and both parts get it bit for bit. A corner on
    /// the plane goes to both; an edge crosses only between corners strictly on either side.
    fn split_into(&self, axis: usize, plane: f64, below: &mut Polygon, above: &mut Polygon) {
        below.n = 0;
        above.n = 0;
        let (lo, hi) = self.range(axis);
        // Wholly on one side (the common case when slicing a small polygon): one copy.
        if hi <= plane {
            below.copy_from(self);
            return;
        }
        if lo >= plane {
            above.copy_from(self);
            return;
        }
        for i in 0..self.n {
            let next = if i + 1 == self.n { 0 } else { i + 1 };
            let (a, b) = (self.v[i], self.v[next]);
            if a[axis] <= plane && below.n < 9 {
                below.v[below.n] = a;
                below.n += 1;
            }
            if a[axis] >= plane && above.n < 9 {
                above.v[above.n] = a;
                above.n += 1;
            }
            if (a[axis] < plane && b[axis] > plane) || (a[axis] > plane && b[axis] < plane) {
                let t = (plane - a[axis]) / (b[axis] - a[axis]);
                let mut p = a + (b - a) * t;
                // The crossing lies on the plane; say so exactly.
                p[axis] = plane;
                if below.n < 9 {
                    below.v[below.n] = p;
                    below.n += 1;
                }
                if above.n < 9 {
                    above.v[above.n] = p;
                    above.n += 1;
                }
            }
        }
    }

    /// The part inside the slab `lo <= p[axis] <= lo + width`, into `out` (`tmp` is scratch).
    fn slab_into(&self, axis: usize, lo: f64, width: f64, tmp: &mut Polygon, out: &mut Polygon) {
        self.clip_into(axis, lo, true, tmp);
        tmp.clip_into(axis, lo + width, false, out);
    }

    /// The part inside the slab `lo <= p[axis] <= lo + width`.
    #[cfg(test)]
    fn slab(&self, axis: usize, lo: f64, width: f64) -> Polygon {
        let (mut tmp, mut out) = (Polygon::EMPTY, Polygon::EMPTY);
        self.slab_into(axis, lo, width, &mut tmp, &mut out);
        out
    }

    /// `other`'s corners (only the `n` in use: a whole-struct copy is a 224-byte `memcpy`).
    fn copy_from(&mut self, other: &Polygon) {
        self.v[..other.n].copy_from_slice(&other.v[..other.n]);
        self.n = other.n;
    }

    fn range(&self, axis: usize) -> (f64, f64) {
        self.v[..self.n]
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p[axis]), hi.max(p[axis]))
            })
    }

    /// Area and area-weighted centroid sum (a fan of triangles).
    fn area_moment(&self) -> (f64, DVec3) {
        let mut area = 0.0;
        let mut moment = DVec3::ZERO;
        for k in 1..self.n.saturating_sub(1) {
            let w = 0.5
                * (self.v[k] - self.v[0])
                    .cross(self.v[k + 1] - self.v[0])
                    .length();
            area += w;
            moment += w * (self.v[0] + self.v[k] + self.v[k + 1]) / 3.0;
        }
        (area, moment)
    }
}

/// Levels above the finest at which the octree descent hands over to slicing. Below a cell
/// of 4³ finest cells, testing each child costs more than cutting the triangle into the cells
/// it crosses (which the surface points need anyway): 13 separating axes per candidate child
/// against one slab clip per marked cell. Measured on the turbine blade: 8× faster voxelization
/// than descending to the finest level, with the same cells.
const SLICE_LEVELS: u32 = 2;

/// The surface pieces of `tri` in the finest cells: (Morton code, area, area-weighted centroid
/// sum). Top-down octree descent with the separating-axis test (see the module doc) to cells
/// `SLICE_LEVELS` above the finest, then the triangle is sliced into the finest cells.
fn triangle_pieces(
    tri: &[DVec3; 3],
    depth: u32,
    stack: &mut Vec<(u32, [u32; 3])>,
    out: &mut Vec<(u64, f64, DVec3)>,
) {
    let n = 1u32 << depth;
    let lo = tri[0].min(tri[1]).min(tri[2]);
    let hi = tri[0].max(tri[1]).max(tri[2]);
    let cell_of = |x: f64| floor_u32(x).min(n - 1);
    let (a, b) = (
        [cell_of(lo.x), cell_of(lo.y), cell_of(lo.z)],
        [cell_of(hi.x), cell_of(hi.y), cell_of(hi.z)],
    );
    let differ = (a[0] ^ b[0]) | (a[1] ^ b[1]) | (a[2] ^ b[2]);
    // The deepest level whose one cell holds the whole bounding box.
    let start = depth - (32 - differ.leading_zeros());
    let slice_level = depth.saturating_sub(SLICE_LEVELS).max(start);
    let shift = depth - start;
    stack.clear();
    stack.push((start, [a[0] >> shift, a[1] >> shift, a[2] >> shift]));
    let whole = Polygon::triangle(tri);
    while let Some((level, c)) = stack.pop() {
        let size = (1u32 << (depth - level)) as f64;
        if level == slice_level {
            let min = DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64) * size;
            let (mut tmp, mut a, mut b) = (Polygon::EMPTY, Polygon::EMPTY, Polygon::EMPTY);
            whole.slab_into(0, min[0], size, &mut tmp, &mut a);
            a.slab_into(1, min[1], size, &mut tmp, &mut b);
            b.slab_into(2, min[2], size, &mut tmp, &mut a);
            slice(&a, 0, [0; 3], out);
            continue;
        }
        let child_size = size / 2.0;
        for k in 0..8u32 {
            let cc = [
                2 * c[0] + (k & 1),
                2 * c[1] + ((k >> 1) & 1),
                2 * c[2] + ((k >> 2) & 1),
            ];
            let min = DVec3::new(cc[0] as f64, cc[1] as f64, cc[2] as f64) * child_size;
            let max = min + DVec3::splat(child_size);
            if lo.cmpgt(max).any() || hi.cmplt(min).any() {
                continue;
            }
            // A bounding box inside the child makes the overlap certain.
            let inside = lo.cmpge(min).all() && hi.cmple(max).all();
            if inside || triangle_box_overlap(tri, (min + max) * 0.5, child_size * 0.5) {
                stack.push((level + 1, cc));
            }
        }
    }
}

/// `x.floor().max(0.0) as u32`, for every `x` (NaN and the saturation included): the cast
/// truncates toward zero and saturates, which is the floor from zero up. `f64::floor` is a
/// library call in this build (no SSE4.1 outside the AVX2 kernels).
#[inline(always)]
fn floor_u32(x: f64) -> u32 {
    x as u32
}

/// `x.ceil() as u32`, for every `x` (NaN and the saturation included), without the library
/// call: the truncation, plus one where it fell below `x`.
#[inline(always)]
fn ceil_u32(x: f64) -> u32 {
    let t = x as u32;
    if (t as f64) < x {
        t.saturating_add(1)
    } else {
        t
    }
}

/// Cuts `poly` along the integer planes of `axis` and the following axes into finest cells.
fn slice(poly: &Polygon, axis: usize, mut cell: [u32; 3], out: &mut Vec<(u64, f64, DVec3)>) {
    if poly.n < 3 {
        return;
    }
    if axis == 3 {
        let (area, moment) = poly.area_moment();
        if area > MIN_PIECE_AREA {
            out.push((morton(cell), area, moment));
        }
        return;
    }
    let (lo, hi) = poly.range(axis);
    let (first, last) = (floor_u32(lo), ceil_u32(hi).max(1) - 1);
    if first >= last {
        cell[axis] = first;
        slice(poly, axis + 1, cell, out);
        return;
    }
    // A sweep along the axis: each cut splits what is left in one pass into the piece of
    // slab i and the rest above it (half the clipping of cutting every slab from `poly`).
    let mut piece = Polygon::EMPTY;
    let mut rests = [Polygon::EMPTY; 2];
    cell[axis] = first;
    poly.split_into(axis, (first + 1) as f64, &mut piece, &mut rests[0]);
    slice(&piece, axis + 1, cell, out);
    for (k, i) in (first + 1..last).enumerate() {
        cell[axis] = i;
        let [a, b] = &mut rests;
        let (rest, next) = if k % 2 == 0 { (&*a, b) } else { (&*b, a) };
        rest.split_into(axis, (i + 1) as f64, &mut piece, next);
        slice(&piece, axis + 1, cell, out);
    }
    cell[axis] = last;
    slice(&rests[(last - first - 1) as usize % 2], axis + 1, cell, out);
}

/// The sums a voxel estimate needs, over triangles in normalized model units: Σ area·‖n‖₁
/// (the area the triangles project onto the three axis planes), Σ half the L1 perimeter (the
/// grid planes an edge loop crosses, per unit of cell size) and the triangle count.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Extent {
    projected_area: f64,
    half_perimeter: f64,
    triangles: f64,
}

impl Extent {
    pub fn of(triangles: &[[DVec3; 3]]) -> Extent {
        triangles.iter().fold(Extent::default(), |e, t| {
            let (a, p) = triangle_extent(t);
            Extent {
                projected_area: e.projected_area + a,
                half_perimeter: e.half_perimeter + p,
                triangles: e.triangles + 1.0,
            }
        })
    }

    /// The estimated surface pieces (triangle-cell overlaps) at `cells_per_unit` cells per
    /// model unit: a triangle of projected area A and half L1 perimeter P in cell units
    /// makes about A + P + 1 pieces (the cells its plane crosses, plus one cut per grid plane
    /// its outline crosses, plus the cell it starts in). Within 1 % of the real count on the
    /// turbine blade, the horse and a triangle soup; memory and voxelization time are
    /// proportional to it.
    pub fn pieces(&self, cells_per_unit: f64) -> f64 {
        self.projected_area * cells_per_unit * cells_per_unit
            + self.half_perimeter * cells_per_unit
            + self.triangles
    }
}

/// A triangle's projected area ‖n‖₁ · area and half its L1 perimeter, in its own units.
fn triangle_extent(t: &[DVec3; 3]) -> (f64, f64) {
    let n = (t[1] - t[0]).cross(t[2] - t[0]);
    let perimeter = (t[1] - t[0]).abs().element_sum()
        + (t[2] - t[1]).abs().element_sum()
        + (t[0] - t[2]).abs().element_sum();
    (0.5 * n.abs().element_sum(), 0.5 * perimeter)
}

/// Triangles per block of the voxelization, at most.
const BLOCK_TRIANGLES: usize = 1024;

/// Estimated pieces per block, at most (a block of one large triangle may exceed it): a block
/// holds its pieces twice while it sorts them, so a few large triangles must not make one
/// block the size of the whole lattice.
const BLOCK_PIECES: f64 = 65536.0;

/// Consecutive runs of `triangles` (in finest cell units) of at most [`BLOCK_TRIANGLES`]
/// triangles and, where a triangle allows, [`BLOCK_PIECES`] estimated pieces.
fn triangle_blocks(triangles: &[[DVec3; 3]]) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let (mut start, mut pieces) = (0, 0.0);
    for (i, t) in triangles.iter().enumerate() {
        let (a, p) = triangle_extent(t);
        let est = a + p + 1.0;
        if i > start && (i - start == BLOCK_TRIANGLES || pieces + est > BLOCK_PIECES) {
            out.push(start..i);
            (start, pieces) = (i, 0.0);
        }
        pieces += est;
    }
    if start < triangles.len() {
        out.push(start..triangles.len());
    }
    out
}

/// The marked cells at every depth in `depths` (each at most `depth`), for triangles given in
/// finest cell units, and the number of surface pieces made at the finest depth.
///
/// A finest cell's area and centroid sum add its pieces in triangle order, and a coarser
/// cell's add its finest children in Morton order, whatever the thread count. The work is cut
/// into buckets, the cells of one coarse depth (at most every depth in `depths`): each
/// bucket holds whole cells of every depth built, so buckets are independent, and they come
/// in Morton order. Blocks of triangles are cut by count and by estimated pieces; only
/// speed and memory depend on where.
pub(crate) fn voxelize(
    triangles: &[[DVec3; 3]],
    depth: u32,
    depths: &[u32],
    placement: PointPlacement,
) -> (Vec<Level>, usize) {
    // Blocks of triangles, in triangle order; each block's pieces sorted stably by bucket,
    // so that the pieces of one cell stay in triangle order.
    let coarse = depths.iter().copied().min().unwrap_or(depth).min(4);
    let bucket_shift = 3 * (depth - coarse);
    let buckets = 1usize << (3 * coarse);
    let blocks: Vec<(Vec<Piece>, Vec<u32>)> = triangle_blocks(triangles)
        .into_par_iter()
        .map(|range| {
            let (mut stack, mut cells) = (Vec::new(), Vec::new());
            for tri in &triangles[range] {
                triangle_pieces(tri, depth, &mut stack, &mut cells);
            }
            // A stable counting sort by bucket: bounds[b]..bounds[b + 1] are the pieces of
            // bucket b, in triangle order.
            let mut bounds = vec![0u32; buckets + 1];
            for p in &cells {
                bounds[(p.0 >> bucket_shift) as usize + 1] += 1;
            }
            for b in 1..bounds.len() {
                bounds[b] += bounds[b - 1];
            }
            let mut fill = bounds.clone();
            let mut sorted = vec![(0u64, 0.0f64, DVec3::ZERO); cells.len()];
            for p in &cells {
                let slot = &mut fill[(p.0 >> bucket_shift) as usize];
                sorted[*slot as usize] = *p;
                *slot += 1;
            }
            (sorted, bounds)
        })
        .collect();
    let pieces_made = blocks.iter().map(|b| b.0.len()).sum();
    let mut per_bucket: Vec<Vec<Level>> = (0..buckets)
        .into_par_iter()
        .map(|b| {
            let size = blocks
                .iter()
                .map(|(_, bounds)| (bounds[b + 1] - bounds[b]) as usize)
                .sum();
            let mut pieces: Vec<Piece> = Vec::with_capacity(size);
            for (cells, bounds) in &blocks {
                pieces.extend_from_slice(&cells[bounds[b] as usize..bounds[b + 1] as usize]);
            }
            let finest = if bucket_shift <= 32 && pieces.len() <= u32::MAX as usize {
                // The pieces in the order of a stable sort by code, by sorting keys instead of
                // the 40-byte pieces: the code within the bucket above the piece's position
                // (the keys are distinct, so any sort gives that order).
                let low = (1u64 << bucket_shift) - 1;
                let mut keys: Vec<u64> = pieces
                    .iter()
                    .enumerate()
                    .map(|(i, p)| ((p.0 & low) << 32) | i as u64)
                    .collect();
                keys.sort_unstable();
                merge(keys.iter().map(|&k| pieces[(k & 0xffff_ffff) as usize]), 0)
            } else {
                pieces.sort_by_key(|p| p.0);
                merge(pieces.iter().copied(), 0)
            };
            depths
                .iter()
                .map(|&d| level(&finest, depth, d, placement))
                .collect()
        })
        .collect();
    // The pieces are summed into the levels: free them before the levels are joined, and
    // free each bucket's part of a level as soon as it is copied.
    drop(blocks);
    let levels = depths
        .iter()
        .enumerate()
        .map(|(i, &d)| {
            let n = per_bucket.iter().map(|levels| levels[i].cells.len()).sum();
            let mut joined = Level {
                depth: d,
                cells: Vec::with_capacity(n),
                points: Vec::with_capacity(n),
            };
            for levels in &mut per_bucket {
                let part = std::mem::replace(
                    &mut levels[i],
                    Level {
                        depth: d,
                        cells: Vec::new(),
                        points: Vec::new(),
                    },
                );
                joined.cells.extend_from_slice(&part.cells);
                joined.points.extend_from_slice(&part.points);
            }
            joined
        })
        .collect();
    (levels, pieces_made)
}

/// A surface piece in a finest cell: (Morton code, area, area-weighted centroid sum).
type Piece = (u64, f64, DVec3);

/// Sums consecutive pieces with equal `code >> shift`, in order: (that parent code, area,
/// area-weighted centroid sum).
fn merge(pieces: impl Iterator<Item = Piece>, shift: u32) -> Vec<Piece> {
    let mut out: Vec<Piece> = Vec::new();
    for (k, area, moment) in pieces {
        let parent = k >> shift;
        match out.last_mut() {
            Some(last) if last.0 == parent => {
                last.1 += area;
                last.2 += moment;
            }
            _ => out.push((parent, area, moment)),
        }
    }
    out
}

/// The cells of depth `d` and their points from the finest cells (in Morton order).
fn level(finest: &[Piece], depth: u32, d: u32, placement: PointPlacement) -> Level {
    let scale = 0.5f64.powi((depth - d) as i32);
    let merged = merge(finest.iter().copied(), 3 * (depth - d));
    let cells: Vec<[u32; 3]> = merged.iter().map(|p| unmorton(p.0)).collect();
    let points = merged
        .iter()
        .zip(&cells)
        .map(|(&(_, area, moment), c)| match placement {
            PointPlacement::Surface => moment / area * scale,
            PointPlacement::Centers => {
                DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64) + DVec3::splat(0.5)
            }
        })
        .collect();
    Level {
        depth: d,
        cells,
        points,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic LCG of uniform values in `[lo, hi)`.
    fn uniform(mut seed: u64, lo: f64, hi: f64) -> impl FnMut() -> f64 {
        move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            lo + (seed >> 11) as f64 / (1u64 << 53) as f64 * (hi - lo)
        }
    }

    #[test]
    fn floor_and_ceil_without_the_library_calls_agree_with_them() {
        let mut xs = vec![
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.0,
            -0.0,
            -0.5,
            -1.0,
            0.5,
            1.0,
            f64::MIN_POSITIVE,
            1.0 - f64::EPSILON,
            4294967295.0,
            4294967295.5,
            4294967296.0,
            1e300,
            -1e300,
        ];
        let mut s = 99u64;
        for _ in 0..10_000 {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let x = (s >> 11) as f64 / (1u64 << 53) as f64 * 2100.0 - 50.0;
            xs.extend([
                x,
                x.floor(),
                x.ceil(),
                x.floor().next_up(),
                x.ceil().next_down(),
            ]);
        }
        for x in xs {
            assert_eq!(floor_u32(x), x.floor().max(0.0) as u32, "floor of {x}");
            assert_eq!(ceil_u32(x), x.ceil() as u32, "ceil of {x}");
        }
    }

    #[test]
    fn blocks_cover_every_triangle_in_order_and_split_large_ones_apart() {
        let small = [DVec3::ZERO, DVec3::X * 0.1, DVec3::Y * 0.1];
        let large = [DVec3::ZERO, DVec3::X * 400.0, DVec3::Y * 400.0];
        let mut tris = vec![small; 2500];
        tris[10] = large;
        tris[11] = large;
        let blocks = triangle_blocks(&tris);
        assert_eq!(blocks[0], 0..10);
        assert_eq!(blocks[1], 10..11);
        assert_eq!(blocks[2], 11..12);
        assert!(blocks.windows(2).all(|w| w[0].end == w[1].start));
        assert_eq!(blocks.last().unwrap().end, tris.len());
        assert!(blocks.iter().all(|b| b.len() <= BLOCK_TRIANGLES));
    }

    #[test]
    fn morton_round_trips() {
        for c in [[0, 0, 0], [1, 2, 3], [65535, 0, 4097], [511, 511, 511]] {
            assert_eq!(unmorton(morton(c)), c);
        }
        // Children of one parent are contiguous: the parent is the code shifted by 3.
        assert_eq!(morton([3, 5, 7]) >> 3, morton([1, 2, 3]));
    }

    #[test]
    fn a_split_gives_both_slabs_and_slicing_covers_the_triangle() {
        // Random triangles over a few cells: each split's two parts are the two half-space
        // clips (same area to rounding), and the pieces `slice` cuts add up to the triangle.
        let mut rnd = uniform(987654321, 0.0, 5.0);
        let mut cut = 0;
        for _ in 0..2000 {
            let tri = [
                DVec3::new(rnd(), rnd(), rnd()),
                DVec3::new(rnd(), rnd(), rnd()),
                DVec3::new(rnd(), rnd(), rnd()),
            ];
            let whole = Polygon::triangle(&tri);
            let (area, moment) = whole.area_moment();
            for axis in 0..3 {
                let plane = 2.0;
                let (mut below, mut above) = (Polygon::EMPTY, Polygon::EMPTY);
                whole.split_into(axis, plane, &mut below, &mut above);
                let (mut lo, mut hi) = (Polygon::EMPTY, Polygon::EMPTY);
                whole.clip_into(axis, plane, false, &mut lo);
                whole.clip_into(axis, plane, true, &mut hi);
                let (a, b) = (below.area_moment().0, above.area_moment().0);
                assert!((a - lo.area_moment().0).abs() <= 1e-12 * area.max(1.0));
                assert!((b - hi.area_moment().0).abs() <= 1e-12 * area.max(1.0));
                assert!((a + b - area).abs() <= 1e-12 * area.max(1.0), "{tri:?}");
                assert!(below.v[..below.n].iter().all(|p| p[axis] <= plane));
                assert!(above.v[..above.n].iter().all(|p| p[axis] >= plane));
                cut += (a > 0.0 && b > 0.0) as usize;
            }
            let mut pieces = Vec::new();
            slice(&whole, 0, [0; 3], &mut pieces);
            let total: f64 = pieces.iter().map(|p| p.1).sum();
            let centroid: DVec3 = pieces.iter().map(|p| p.2).sum();
            assert!((total - area).abs() <= 1e-9 * area.max(1.0), "{tri:?}");
            assert!((centroid - moment).length() <= 1e-9 * moment.length().max(1.0));
            let mut codes: Vec<u64> = pieces.iter().map(|p| p.0).collect();
            codes.sort_unstable();
            codes.dedup();
            assert_eq!(codes.len(), pieces.len(), "one piece per cell");
        }
        assert!(cut > 1000, "the sample must cut triangles, got {cut}");
    }

    #[test]
    fn separating_axis_test_agrees_with_clipping_on_random_triangles() {
        // A deterministic LCG: the overlap test must say "yes" whenever clipping finds area,
        // and a clear separation must say "no".
        let mut rnd = uniform(12345, -1.0, 2.0);
        let mut overlaps = 0;
        for _ in 0..2000 {
            let tri = [
                DVec3::new(rnd(), rnd(), rnd()),
                DVec3::new(rnd(), rnd(), rnd()),
                DVec3::new(rnd(), rnd(), rnd()),
            ];
            let (area, _) = Polygon::triangle(&tri)
                .slab(0, 0.0, 1.0)
                .slab(1, 0.0, 1.0)
                .slab(2, 0.0, 1.0)
                .area_moment();
            let sat = triangle_box_overlap(&tri, DVec3::splat(0.5), 0.5);
            if area > 1e-9 {
                assert!(sat, "{tri:?} has area {area} in the cell but SAT says no");
                overlaps += 1;
            }
        }
        assert!(
            overlaps > 100,
            "the sample must exercise overlaps, got {overlaps}"
        );
        // Beside the cell's corner (1, 1) with an overlapping bounding box: only an edge axis
        // separates it (the region x + y >= 2.2 at z = 0.5). Moved to x + y >= 1.8 it overlaps.
        let beside = |c: f64| {
            [
                DVec3::new(c + 0.3, -0.3, 0.5),
                DVec3::new(c + 0.3, c + 0.3, 0.5),
                DVec3::new(-0.3, c + 0.3, 0.5),
            ]
        };
        assert!(!triangle_box_overlap(&beside(2.2), DVec3::splat(0.5), 0.5));
        assert!(triangle_box_overlap(&beside(1.8), DVec3::splat(0.5), 0.5));
    }

    #[test]
    fn a_plane_marks_one_layer_with_points_on_it() {
        // z = 2.5 (a cell centre plane), x and y over the whole root of depth 3.
        let tris = [
            [
                DVec3::new(0.5, 0.5, 2.5),
                DVec3::new(7.5, 0.5, 2.5),
                DVec3::new(7.5, 7.5, 2.5),
            ],
            [
                DVec3::new(0.5, 0.5, 2.5),
                DVec3::new(7.5, 7.5, 2.5),
                DVec3::new(0.5, 7.5, 2.5),
            ],
        ];
        let (levels, pieces) = voxelize(&tris, 3, &[3, 2], PointPlacement::Surface);
        // 64 cells, the 8 on the diagonal cut in two; the estimate is 49 + 28 + 2.
        assert_eq!(pieces, 72);
        assert_eq!(Extent::of(&tris).pieces(1.0), 79.0);
        assert_eq!(levels[0].cells.len(), 64);
        assert!(levels[0].cells.iter().all(|c| c[2] == 2));
        assert!(levels[0].points.iter().all(|p| p.z == 2.5));
        // Interior cells are fully covered: the centroid is the cell centre (to rounding).
        let interior = levels[0]
            .cells
            .iter()
            .zip(&levels[0].points)
            .find(|(c, _)| c[0] == 3 && c[1] == 4)
            .unwrap();
        assert!((interior.1.x - 3.5).abs() < 1e-12 && (interior.1.y - 4.5).abs() < 1e-12);
        // Depth 2: 16 cells, the plane at z = 1.25 in depth-2 units.
        assert_eq!(levels[1].cells.len(), 16);
        assert!(levels[1].points.iter().all(|p| (p.z - 1.25).abs() < 1e-12));
    }
}
