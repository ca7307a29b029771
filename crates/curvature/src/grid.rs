//! Ball queries over the points of one depth (section 4, step 3, of "Analysis of surface curvature
//! for polygonal models"), and the per-vertex measure in voxel mode.
//!
//! Points are snapped to an integer lattice of `2^Q` steps per cell and bucketed into rows:
//! columns along x of `2^b × 2^b` cells in y and z, each row sorted by x. A query visits the
//! rows the ball reaches, finds the x interval of the ball's chord in each by binary search,
//! and tests those points only. With `b` chosen from R/h the work per vertex is a fixed
//! multiple of the ≈ π(R/h)² points in the ball, whatever R is.
//!
//! Vertices come in groups of neighbours (consecutive in the spatial order, within 3R/4 of
//! each other per axis): the rows and chords of a group are searched once, into a superset of
//! every member's candidates, and each vertex then tests those candidates against its own
//! rows, chords and ball, eight at a time (AVX2 kernels where the CPU has them, the same
//! bits as the portable ones). Which points a vertex takes is exactly what a query of its own
//! takes; the grouping only saves the row look-ups and binary searches.
//!
//! Why a lattice: every coordinate relative to the (snapped) vertex is then a small integer,
//! so the sums Σq and Σqqᵀ are exact in f64 and therefore independent of the order the points
//! come in. A mirror-symmetric model gives mirror-symmetric sums bit for bit, and with the
//! order-free fit (see `fit`) mirrored vertices get the same curvature bit for bit. Q is
//! chosen per scale so that no sum can exceed 2^52; the snapping moves a point by at most
//! 2^−(Q+1) cells (Q is 15 at the default h ≤ R/10, i.e. 1.5e−5 h).

use glam::DVec3;
use rayon::prelude::*;

use crate::fit::{fit_plane, Moments, PlaneFit};
pub(crate) use crate::measure::Sample;
use crate::voxel::Level;

/// Largest row array (rows per axis squared): 4M entries of 4 bytes. Beyond it, rows widen.
const MAX_ROWS: u64 = 1 << 22;

/// One scale's queryable points.
pub(crate) struct BallGrid {
    /// Lattice steps per cell, log2.
    q_bits: u32,
    /// The query radius in lattice steps: the ball's, clamped to the lattice (see
    /// [`BallGrid::new`]).
    radius: f64,
    /// The ball's true radius in lattice steps, the R of the normalized error.
    error_radius: f64,
    /// Lattice steps per row side, log2.
    shift: u32,
    /// Rows per axis.
    rows: u32,
    /// Where each row's points start; row (y, z) is `z · rows + y`.
    starts: Vec<u32>,
    xs: Vec<i32>,
    ys: Vec<i32>,
    zs: Vec<i32>,
    /// |d| values are rounded to multiples of 1/abs_scale lattice steps before summing, so
    /// that Σ|d| is exact (order-free) too.
    abs_scale: f64,
    /// R/h.
    radius_cells: f64,
}

/// Per-thread buffers, reused across groups and vertices.
#[derive(Default)]
pub(crate) struct Scratch {
    /// The candidate points of the current group, row segments one after another, each
    /// padded with [`SENTINEL`]s to a multiple of [`LANES`].
    cx: Vec<i32>,
    cy: Vec<i32>,
    cz: Vec<i32>,
    segments: Vec<Segment>,
    /// The group's first row along z, and where the segments of each row along z from it
    /// start (one more entry at the end).
    z_first: i64,
    z_segments: Vec<usize>,
    /// One vertex's chords through the segments its ball reaches.
    chords: Vec<Chord>,
    /// The AVX2 moments pass's blocks for the Σ|d| pass: per block the eight x, y, z relative
    /// to the vertex (zero outside) and the inside mask.
    kept: Vec<Kept>,
}

/// The candidates of one row: `Scratch::cx[start..end]`, sorted by x (its row along z is
/// known from `Scratch::z_segments`).
struct Segment {
    /// Row index along y.
    by: i64,
    /// The lattice interval of that row along y.
    y_lo: f64,
    y_hi: f64,
    start: usize,
    end: usize,
}

/// One vertex's part of a segment: the blocks of candidates `start..end` (multiples of
/// [`LANES`]) that meet the chord `x_lo..=x_hi` of its ball through that row.
#[derive(Clone, Copy, Debug)]
struct Chord {
    start: usize,
    end: usize,
    x_lo: i32,
    x_hi: i32,
}

/// One block of the AVX2 moments pass, kept for the Σ|d| pass: x, y, z relative to the
/// vertex (zero outside the ball) and the mask (all ones inside).
type Kept = [[i32; LANES]; 4];

/// Points per block of the query kernels: the candidates of a row are padded to whole blocks.
const LANES: usize = 8;

/// A padding coordinate: farther from every vertex than any ball reaches, and greater than
/// every chord's end, so that a row stays sorted and the padding is never inside.
const SENTINEL: i32 = i32::MAX;

/// Vertices consecutive in the spatial order whose snapped positions span at most this many
/// ball radii per axis share one gather of candidate points (the rows and chords their balls
/// reach together). Each vertex then masks the candidates with its own ball: only the speed
/// depends on the grouping. Wide groups cost each member little, because it skips the
/// segments and blocks its own rows and chords miss; 3/4 was the fastest of 1/4, 3/4 and 3/2
/// (BENCHMARKS.md, "Curvature: group extent").
const GROUP_EXTENT: f64 = 0.75;

/// Most vertices in a group.
const GROUP_MAX: usize = 256;

fn log2_ceil(x: f64) -> i32 {
    x.log2().ceil() as i32
}

impl BallGrid {
    /// The grid of `level`'s points for a ball of `radius_cells` cells (R/h).
    pub fn new(level: &Level, radius_cells: f64) -> BallGrid {
        let cells = 1u64 << level.depth;
        // Every point and every vertex lies in the lattice's cube, so a ball wider than its
        // diagonal takes every point whatever its radius: the queries use the radius clamped
        // there (the terms of GF keep the true R). Otherwise the bounds below would let a
        // ball so wide reach the padding (SENTINEL) and overflow the integer sums.
        let diagonal = 3f64.sqrt() * cells as f64 + 2.0;
        let true_cells = radius_cells;
        let radius_cells = radius_cells.min(diagonal);
        // Rows between R/4 and R/2 wide, and at least 2 cells: every row segment a ball meets
        // is padded to whole blocks of LANES, so narrow rows pay for padding and for row
        // look-ups, wide ones for candidates outside the ball. Of rows up to R/4, up to R/2 and up
        // to R wide this took the fewest instructions (BENCHMARKS.md, "Curvature: row width");
        // the rows change no value where they leave the lattice step Q as it was, only the
        // work. Never coarser than the whole grid
        // (a ball far wider than the model).
        let mut row_bits = ((radius_cells / 2.0).log2().floor().max(1.0) as u32).min(level.depth);
        while (cells >> row_bits).max(1).pow(2) > MAX_ROWS {
            row_bits += 1;
        }
        let row_cells = (1u64 << row_bits) as f64;
        // Q: absolute coordinates fit i32, candidate differences are exact in f32 (< 2^24),
        // and N_max·(R/h + 1)²·4^Q < 2^52 with N_max the cells of the ball's bounding cube.
        let reach = radius_cells + 2.0 * row_cells + 1.0;
        let n_max = (2.0 * radius_cells + 3.0).powi(3);
        let q_abs = 30 - level.depth as i32;
        let q_f32 = 23 - log2_ceil(reach);
        let q_sum = ((52.0 - (n_max * (radius_cells + 1.0).powi(2)).log2()) / 2.0).floor() as i32;
        let q_bits = q_abs.min(q_f32).min(q_sum).clamp(0, 16) as u32;
        let step = (1u64 << q_bits) as f64;
        let k = (52.0 - (n_max * 2.0 * (radius_cells + 1.0) * step).log2()).floor() as i32;
        let shift = q_bits + row_bits;
        let rows = (cells >> row_bits).max(1) as u32;
        let row_of = |c: [u32; 3]| {
            let r = |v: u32| (v >> row_bits).min(rows - 1) as usize;
            r(c[2]) * rows as usize + r(c[1])
        };
        let mut starts = vec![0u32; rows as usize * rows as usize + 1];
        for &c in &level.cells {
            starts[row_of(c) + 1] += 1;
        }
        for i in 1..starts.len() {
            starts[i] += starts[i - 1];
        }
        // The lattice points once, in parallel; then a counting sort by row, and each row
        // sorted by x in parallel.
        let snapped: Vec<[i32; 3]> = level.points.par_iter().map(|&p| lattice(p, step)).collect();
        let mut order = vec![(0i32, 0u32); level.cells.len()];
        let mut fill = starts.clone();
        for (i, (&c, p)) in level.cells.iter().zip(&snapped).enumerate() {
            let slot = &mut fill[row_of(c)];
            order[*slot as usize] = (p[0], i as u32);
            *slot += 1;
        }
        let mut rows_of_order = Vec::new();
        let mut rest = &mut order[..];
        for w in starts.windows(2) {
            let (row, tail) = rest.split_at_mut((w[1] - w[0]) as usize);
            if row.len() > 1 {
                rows_of_order.push(row);
            }
            rest = tail;
        }
        rows_of_order
            .par_iter_mut()
            .for_each(|row| row.sort_unstable());
        let n = order.len();
        let (mut xs, mut ys, mut zs) = (vec![0i32; n], vec![0i32; n], vec![0i32; n]);
        for (slot, &(_, i)) in order.iter().enumerate() {
            let [x, y, z] = snapped[i as usize];
            xs[slot] = x;
            ys[slot] = y;
            zs[slot] = z;
        }
        BallGrid {
            q_bits,
            radius: radius_cells * step,
            error_radius: true_cells * step,
            shift,
            rows,
            starts,
            xs,
            ys,
            zs,
            abs_scale: 2f64.powi(k),
            radius_cells: true_cells,
        }
    }

    /// A point given in cell units of this depth, on the lattice.
    pub fn snap(&self, u: DVec3) -> [i32; 3] {
        lattice(u, (1u64 << self.q_bits) as f64)
    }

    /// Length of one lattice step in cells.
    pub fn step_cells(&self) -> f64 {
        1.0 / (1u64 << self.q_bits) as f64
    }

    /// The measure at each snapped vertex of `vertices` (in the spatial order), pushed to
    /// `out`; `models[i]` is vertex i in lattice steps from the normalized model's origin (for
    /// the normal-equation form).
    pub fn sample_block(
        &self,
        vertices: &[[i32; 3]],
        models: &[DVec3],
        fit: PlaneFit,
        s: &mut Scratch,
        out: &mut Vec<Sample>,
    ) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            return unsafe { self.sample_block_avx2(vertices, models, fit, s, out) };
        }
        self.sample_block_any::<false>(vertices, models, fit, s, out)
    }

    /// [`BallGrid::sample_block`] with the AVX2 kernels of [`simd`]. The result is the same
    /// bit for bit as the portable kernels' (no fused multiply-add, and the sums are exact).
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn sample_block_avx2(
        &self,
        vertices: &[[i32; 3]],
        models: &[DVec3],
        fit: PlaneFit,
        s: &mut Scratch,
        out: &mut Vec<Sample>,
    ) {
        self.sample_block_any::<true>(vertices, models, fit, s, out)
    }

    /// Groups consecutive vertices (see [`GROUP_EXTENT`]), gathers each group's candidates
    /// once and measures its vertices. `AVX2` selects the kernels: true only when called from
    /// [`BallGrid::sample_block_avx2`].
    #[inline(always)]
    fn sample_block_any<const AVX2: bool>(
        &self,
        vertices: &[[i32; 3]],
        models: &[DVec3],
        fit: PlaneFit,
        s: &mut Scratch,
        out: &mut Vec<Sample>,
    ) {
        let limit = self.radius * GROUP_EXTENT;
        let mut i = 0;
        while i < vertices.len() {
            let (mut lo, mut hi) = (vertices[i], vertices[i]);
            let mut j = i + 1;
            while j < vertices.len() && j - i < GROUP_MAX {
                let v = vertices[j];
                let nlo = [lo[0].min(v[0]), lo[1].min(v[1]), lo[2].min(v[2])];
                let nhi = [hi[0].max(v[0]), hi[1].max(v[1]), hi[2].max(v[2])];
                if (0..3).any(|a| (nhi[a] as f64 - nlo[a] as f64) > limit) {
                    break;
                }
                (lo, hi) = (nlo, nhi);
                j += 1;
            }
            self.gather_group(lo, hi, s);
            for k in i..j {
                out.push(self.sample_one::<AVX2>(vertices[k], models[k], fit, s));
            }
            i = j;
        }
    }

    /// The row of a lattice coordinate along y or z, clamped to the grid.
    #[inline(always)]
    fn row(&self, x: f64) -> i64 {
        ((x.floor() as i64) >> self.shift).clamp(0, self.rows as i64 - 1)
    }

    /// Distance from the lattice interval `[a, b]` to that of row `row` along one axis
    /// (exact: integers below 2^53).
    #[inline(always)]
    fn gap(&self, a: i32, b: i32, row: i64) -> f64 {
        let lo = (row << self.shift) as f64;
        let hi = ((row + 1) << self.shift) as f64;
        (lo - b as f64).max(a as f64 - hi).max(0.0)
    }

    /// Collects into `s` the candidate points of every vertex in the box `[lo, hi]`: the
    /// points of the rows and x chords that a ball around any point of the box reaches.
    ///
    /// A vertex's own query ([`BallGrid::chords`]) takes the rows whose row span contains the
    /// vertex and whose gap leaves `rest = r² − gz² − gy² ≥ 0`, and in each the points with
    /// `floor(vx − √rest) ≤ x ≤ ceil(vx + √rest)`. Gaps from the box are at most the gaps from
    /// any vertex in it, and every rounded operation here is monotone, so the box's rows and
    /// chords contain each vertex's: the group's candidates are a superset.
    ///
    /// Inlined, so that under [`BallGrid::sample_block_avx2`] the floors and ceilings are
    /// instructions rather than library calls.
    #[inline(always)]
    fn gather_group(&self, lo: [i32; 3], hi: [i32; 3], s: &mut Scratch) {
        let r = self.radius;
        let (z0, z1) = (self.row(lo[2] as f64 - r), self.row(hi[2] as f64 + r));
        let (y0, y1) = (self.row(lo[1] as f64 - r), self.row(hi[1] as f64 + r));
        s.cx.clear();
        s.cy.clear();
        s.cz.clear();
        s.segments.clear();
        s.z_first = z0;
        s.z_segments.clear();
        let nr = self.rows as i64;
        for bz in z0..=z1 {
            s.z_segments.push(s.segments.len());
            let gz = self.gap(lo[2], hi[2], bz);
            for by in y0..=y1 {
                let gy = self.gap(lo[1], hi[1], by);
                let rest = r * r - gz * gz - gy * gy;
                if rest < 0.0 {
                    continue;
                }
                let index = (bz * nr + by) as usize;
                let (start, end) = (self.starts[index] as usize, self.starts[index + 1] as usize);
                if start == end {
                    continue;
                }
                let half = rest.sqrt();
                let xs = &self.xs[start..end];
                let (x_lo, x_hi) = ((lo[0] as f64 - half).floor(), (hi[0] as f64 + half).ceil());
                let a = start + xs.partition_point(|&x| (x as f64) < x_lo);
                let b = start + xs.partition_point(|&x| (x as f64) <= x_hi);
                if a == b {
                    continue;
                }
                let begin = s.cx.len();
                s.cx.extend_from_slice(&self.xs[a..b]);
                s.cy.extend_from_slice(&self.ys[a..b]);
                s.cz.extend_from_slice(&self.zs[a..b]);
                let padded = begin + (b - a).div_ceil(LANES) * LANES;
                s.cx.resize(padded, SENTINEL);
                s.cy.resize(padded, SENTINEL);
                s.cz.resize(padded, SENTINEL);
                s.segments.push(Segment {
                    by,
                    y_lo: (by << self.shift) as f64,
                    y_hi: ((by + 1) << self.shift) as f64,
                    start: begin,
                    end: padded,
                });
            }
        }
        s.z_segments.push(s.segments.len());
        if s.kept.len() < s.cx.len() / LANES {
            s.kept.resize(s.cx.len() / LANES, [[0; LANES]; 4]);
        }
    }

    /// Fills `s.chords` with the chords of the ball around `v` through the group's segments.
    ///
    /// A point is inside the ball when it is what the per-vertex query always took: in a row
    /// whose span contains `v` and whose gap leaves `rest ≥ 0`, within that row's chord, and
    /// `dx² + dy² + dz² ≤ r²` in f32 (coordinates relative to `v` are exact in f32). The
    /// kernels test the last two per point.
    #[inline(always)]
    fn chords(&self, v: [i32; 3], s: &mut Scratch) {
        let r = self.radius;
        let (vx, vy, vz) = (v[0], v[1], v[2]);
        let (z0, z1) = (self.row(vz as f64 - r), self.row(vz as f64 + r));
        let (y0, y1) = (self.row(vy as f64 - r), self.row(vy as f64 + r));
        s.chords.clear();
        // The vertex's rows along z lie within the group's: only their segments.
        for bz in z0..=z1 {
            let row = (bz - s.z_first) as usize;
            let segments = &s.segments[s.z_segments[row]..s.z_segments[row + 1]];
            if segments.is_empty() {
                continue;
            }
            let gz = self.gap(vz, vz, bz);
            // `rest` below is (r² − gz²) − gy², evaluated in that order as always.
            let rest_z = r * r - gz * gz;
            if rest_z < 0.0 {
                continue;
            }
            for seg in segments {
                if seg.by < y0 {
                    continue;
                }
                if seg.by > y1 {
                    break;
                }
                // `gap(vy, vy, by)` with the row's interval at hand.
                let gy = (seg.y_lo - vy as f64).max(vy as f64 - seg.y_hi).max(0.0);
                let rest = rest_z - gy * gy;
                if rest < 0.0 {
                    continue;
                }
                // The chord of the ball along x at this row's closest y and z; the casts
                // saturate, which keeps `x_lo <= x` and `x <= x_hi` as they are for every x.
                let half = rest.sqrt();
                let x_lo = (vx as f64 - half).floor() as i32;
                let x_hi = (vx as f64 + half).ceil() as i32;
                // The segment is sorted by x (padding last): the blocks meeting the chord are
                // a run.
                let mut start = seg.start;
                while start < seg.end && s.cx[start + LANES - 1] < x_lo {
                    start += LANES;
                }
                let mut end = start;
                while end < seg.end && s.cx[end] <= x_hi {
                    end += LANES;
                }
                if start < end {
                    s.chords.push(Chord {
                        start,
                        end,
                        x_lo,
                        x_hi,
                    });
                }
            }
        }
    }

    /// The measure at the snapped vertex `v` from the candidates of its group in `s`.
    #[inline(always)]
    fn sample_one<const AVX2: bool>(
        &self,
        v: [i32; 3],
        model_vertex: DVec3,
        fit: PlaneFit,
        s: &mut Scratch,
    ) -> Sample {
        self.chords(v, s);
        let r2 = (self.radius * self.radius) as f32;
        let points = Candidates {
            x: &s.cx,
            y: &s.cy,
            z: &s.cz,
        };
        let (count, sums) = if AVX2 {
            #[cfg(target_arch = "x86_64")]
            {
                // SAFETY: AVX2 is true only under `sample_block_avx2`, whose caller checked
                // that the CPU supports AVX2.
                unsafe { simd::moments(&points, &s.chords, v, r2, &mut s.kept) }
            }
            #[cfg(not(target_arch = "x86_64"))]
            unreachable!("AVX2 kernels exist on x86_64 only")
        } else {
            portable::moments(&points, &s.chords, v, r2)
        };
        let n = count as f64;
        let m = Moments {
            n,
            s1: DVec3::new(sums[0], sums[1], sums[2]),
            s2: [sums[3], sums[4], sums[5], sums[6], sums[7], sums[8]],
        };
        let plane = if count >= 3 {
            fit_plane(&m, fit, model_vertex)
        } else {
            None
        };
        let Some(p) = plane else {
            return Sample::undefined(count);
        };
        let plane_terms = (p.normal.to_array(), p.offset, self.abs_scale);
        let abs_sum = if AVX2 {
            #[cfg(target_arch = "x86_64")]
            {
                // SAFETY: as for the moments above.
                unsafe { simd::abs_sum(&s.kept, &s.chords, plane_terms) }
            }
            #[cfg(not(target_arch = "x86_64"))]
            unreachable!("AVX2 kernels exist on x86_64 only")
        } else {
            portable::abs_sum(&points, &s.chords, v, r2, plane_terms)
        } / self.abs_scale;
        // Points count cells; the distances are in lattice steps.
        Sample::measured(count, p, n, abs_sum, self.radius_cells, self.error_radius)
    }
}

/// A group's candidate points (absolute lattice coordinates).
struct Candidates<'a> {
    x: &'a [i32],
    y: &'a [i32],
    z: &'a [i32],
}

/// Rounding |d| to a fixed grid before summing makes Σ|d| exact; adding and removing 2^52 is
/// the branch-free round-to-nearest for values below 2^52.
const ROUND: f64 = (1u64 << 52) as f64;

/// The kernels in plain Rust: one point at a time. Every sum is exact, so the order of the
/// points does not matter and the result equals the AVX2 kernels' bit for bit.
mod portable {
    use super::{Candidates, Chord, ROUND};

    /// The candidate `i` relative to `v`, if it is inside the ball of the chord `c`.
    #[inline(always)]
    fn inside(p: &Candidates, i: usize, c: &Chord, v: [i32; 3], r2: f32) -> Option<[f64; 3]> {
        let dx = p.x[i].wrapping_sub(v[0]) as f32;
        let dy = p.y[i].wrapping_sub(v[1]) as f32;
        let dz = p.z[i].wrapping_sub(v[2]) as f32;
        let ok = dx * dx + dy * dy + dz * dz <= r2 && p.x[i] >= c.x_lo && p.x[i] <= c.x_hi;
        ok.then_some([dx as f64, dy as f64, dz as f64])
    }

    /// Points inside and their Σx, Σy, Σz, Σxx, Σxy, Σxz, Σyy, Σyz, Σzz relative to `v`.
    pub(super) fn moments(
        p: &Candidates,
        chords: &[Chord],
        v: [i32; 3],
        r2: f32,
    ) -> (u32, [f64; 9]) {
        let mut n = 0u32;
        let mut s = [0.0f64; 9];
        for c in chords {
            for i in c.start..c.end {
                if let Some([x, y, z]) = inside(p, i, c, v, r2) {
                    n += 1;
                    for (a, t) in
                        s.iter_mut()
                            .zip([x, y, z, x * x, x * y, x * z, y * y, y * z, z * z])
                    {
                        *a += t;
                    }
                }
            }
        }
        (n, s)
    }

    /// Σ round(|n·q − offset| · scale) over the points q inside (relative to `v`).
    pub(super) fn abs_sum(
        p: &Candidates,
        chords: &[Chord],
        v: [i32; 3],
        r2: f32,
        (n, offset, scale): ([f64; 3], f64, f64),
    ) -> f64 {
        let mut sum = 0.0f64;
        for c in chords {
            for i in c.start..c.end {
                if let Some([x, y, z]) = inside(p, i, c, v, r2) {
                    let d = n[0] * x + n[1] * y + n[2] * z - offset;
                    sum += (d.abs() * scale + ROUND) - ROUND;
                }
            }
        }
        sum
    }
}

/// The kernels with AVX2: eight candidates per step, the f32 ball test in one register, the
/// moments in integer lanes (exact) and Σ|d| in f64 lanes. No fused multiply-add, so every
/// rounded operation rounds as in [`portable`]; the sums are exact, so their lane split does
/// not matter. The moments pass keeps its blocks (coordinates and mask) for the Σ|d| pass.
#[cfg(target_arch = "x86_64")]
mod simd {
    use std::arch::x86_64::*;

    use super::{Candidates, Chord, Kept, LANES, ROUND};

    #[target_feature(enable = "avx2")]
    #[inline]
    fn load(s: &[i32; LANES]) -> __m256i {
        // One unaligned load once compiled (the same instruction count as `loadu`).
        _mm256_setr_epi32(s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7])
    }

    #[target_feature(enable = "avx2")]
    #[inline]
    fn store(s: &mut [i32; LANES], v: __m256i) {
        // SAFETY: `s` is eight writable i32, the 32 bytes the unaligned store writes. Keeping
        // the moments pass's blocks for the Σ|d| pass instead of testing the ball again cut
        // the instructions of a whole run on the horse by 9 % (callgrind), and there is no
        // safe store of a vector register.
        unsafe { _mm256_storeu_si256(s.as_mut_ptr().cast(), v) }
    }

    /// The blocks of one chord: x, y and z of eight candidates each.
    fn blocks<'a>(
        p: &'a Candidates,
        c: &Chord,
    ) -> impl Iterator<Item = (&'a [i32; LANES], &'a [i32; LANES], &'a [i32; LANES])> + 'a {
        let r = c.start..c.end;
        let (x, y, z) = (
            p.x[r.clone()].as_chunks::<LANES>().0,
            p.y[r.clone()].as_chunks::<LANES>().0,
            p.z[r].as_chunks::<LANES>().0,
        );
        x.iter().zip(y).zip(z).map(|((x, y), z)| (x, y, z))
    }

    #[target_feature(enable = "avx2")]
    #[inline]
    fn sum_pd(v: __m256d) -> f64 {
        let s = _mm_add_pd(_mm256_castpd256_pd128(v), _mm256_extractf128_pd::<1>(v));
        _mm_cvtsd_f64(s) + _mm_cvtsd_f64(_mm_unpackhi_pd(s, s))
    }

    #[target_feature(enable = "avx2")]
    #[inline]
    fn sum_epi32(v: __m256i) -> i32 {
        let s = _mm_add_epi32(_mm256_castsi256_si128(v), _mm256_extracti128_si256::<1>(v));
        let s = _mm_add_epi32(s, _mm_shuffle_epi32::<0b01_00_11_10>(s));
        let s = _mm_add_epi32(s, _mm_shuffle_epi32::<0b10_11_00_01>(s));
        _mm_cvtsi128_si32(s)
    }

    /// The vertex, the squared radius and one chord's ends, broadcast.
    struct Ball {
        v: [__m256i; 3],
        r2: __m256,
    }

    /// The inside mask (all ones per lane) of block `i` and its coordinates relative to the
    /// vertex, zero outside.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn block(
        (x, y, z): (&[i32; LANES], &[i32; LANES], &[i32; LANES]),
        b: &Ball,
        lo: __m256i,
        hi: __m256i,
    ) -> (__m256i, [__m256i; 3]) {
        let px = load(x);
        let dx = _mm256_sub_epi32(px, b.v[0]);
        let dy = _mm256_sub_epi32(load(y), b.v[1]);
        let dz = _mm256_sub_epi32(load(z), b.v[2]);
        let (fx, fy, fz) = (
            _mm256_cvtepi32_ps(dx),
            _mm256_cvtepi32_ps(dy),
            _mm256_cvtepi32_ps(dz),
        );
        let d2 = _mm256_add_ps(
            _mm256_add_ps(_mm256_mul_ps(fx, fx), _mm256_mul_ps(fy, fy)),
            _mm256_mul_ps(fz, fz),
        );
        let near = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_LE_OQ>(d2, b.r2));
        // lo <= x <= hi, as not(lo > x) and not(x > hi).
        let inside = _mm256_andnot_si256(
            _mm256_cmpgt_epi32(lo, px),
            _mm256_andnot_si256(_mm256_cmpgt_epi32(px, hi), near),
        );
        (
            inside,
            [
                _mm256_and_si256(dx, inside),
                _mm256_and_si256(dy, inside),
                _mm256_and_si256(dz, inside),
            ],
        )
    }

    /// Lanes 0–3 (`HIGH` false) or 4–7 of eight i32 as f64.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn half<const HIGH: bool>(v: __m256i) -> __m256d {
        if HIGH {
            _mm256_cvtepi32_pd(_mm256_extracti128_si256::<1>(v))
        } else {
            _mm256_cvtepi32_pd(_mm256_castsi256_si128(v))
        }
    }

    #[target_feature(enable = "avx2")]
    #[inline]
    fn ball(v: [i32; 3], r2: f32) -> Ball {
        Ball {
            v: v.map(|c| _mm256_set1_epi32(c)),
            r2: _mm256_set1_ps(r2),
        }
    }

    /// The four i64 lanes of `v`, summed.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn sum_epi64(v: __m256i) -> i64 {
        _mm256_extract_epi64::<0>(v)
            + _mm256_extract_epi64::<1>(v)
            + _mm256_extract_epi64::<2>(v)
            + _mm256_extract_epi64::<3>(v)
    }

    /// Blocks whose coordinate sums may wait in i32 lanes: a coordinate inside the ball is
    /// below 2^23 in magnitude (see `BallGrid::new`), so 128 blocks stay below 2^30.
    const FLUSH: u32 = 128;

    /// [`super::portable::moments`], eight candidates at a time, in integers: the sums are
    /// integers below 2^53, so they convert to the same f64 as the portable f64 sums.
    #[target_feature(enable = "avx2")]
    #[inline]
    pub(super) fn moments(
        p: &Candidates,
        chords: &[Chord],
        v: [i32; 3],
        r2: f32,
        kept: &mut [Kept],
    ) -> (u32, [f64; 9]) {
        let b = ball(v, r2);
        let mut kept = kept.iter_mut();
        let zero = _mm256_setzero_si256();
        let (mut linear, mut pending, mut quadratic) = ([zero; 3], [zero; 3], [zero; 6]);
        let mut count = zero;
        let mut blocks_pending = 0u32;
        // Adds the i32 lanes of `pending` to the i64 lanes of `linear`.
        let flush = |linear: &mut [__m256i; 3], pending: &mut [__m256i; 3]| {
            for (l, p) in linear.iter_mut().zip(pending.iter_mut()) {
                let lo = _mm256_cvtepi32_epi64(_mm256_castsi256_si128(*p));
                let hi = _mm256_cvtepi32_epi64(_mm256_extracti128_si256::<1>(*p));
                *l = _mm256_add_epi64(*l, _mm256_add_epi64(lo, hi));
                *p = _mm256_setzero_si256();
            }
        };
        for c in chords {
            let (lo, hi) = (_mm256_set1_epi32(c.x_lo), _mm256_set1_epi32(c.x_hi));
            for xyz in blocks(p, c) {
                let (inside, d) = block(xyz, &b, lo, hi);
                let out = kept.next().expect("room for every candidate block");
                store(&mut out[0], d[0]);
                store(&mut out[1], d[1]);
                store(&mut out[2], d[2]);
                store(&mut out[3], inside);
                count = _mm256_sub_epi32(count, inside);
                for (p, d) in pending.iter_mut().zip(d) {
                    *p = _mm256_add_epi32(*p, d);
                }
                blocks_pending += 1;
                if blocks_pending == FLUSH {
                    flush(&mut linear, &mut pending);
                    blocks_pending = 0;
                }
                // Products of the even i32 lanes, and of the odd ones moved down: exact i64.
                let [dx, dy, dz] = d;
                let [ox, oy, oz] = d.map(|v| _mm256_srli_epi64::<32>(v));
                let products = [
                    (dx, dx, ox, ox),
                    (dx, dy, ox, oy),
                    (dx, dz, ox, oz),
                    (dy, dy, oy, oy),
                    (dy, dz, oy, oz),
                    (dz, dz, oz, oz),
                ];
                for (q, (a, b, c, d)) in quadratic.iter_mut().zip(products) {
                    let t = _mm256_add_epi64(_mm256_mul_epi32(a, b), _mm256_mul_epi32(c, d));
                    *q = _mm256_add_epi64(*q, t);
                }
            }
        }
        flush(&mut linear, &mut pending);
        let [x, y, z] = linear.map(|l| sum_epi64(l) as f64);
        let [xx, xy, xz, yy, yz, zz] = quadratic.map(|q| sum_epi64(q) as f64);
        (sum_epi32(count) as u32, [x, y, z, xx, xy, xz, yy, yz, zz])
    }

    /// [`super::portable::abs_sum`], eight candidates at a time, from the blocks that
    /// [`moments`] kept for the same chords.
    #[target_feature(enable = "avx2")]
    #[inline]
    pub(super) fn abs_sum(
        kept: &[Kept],
        chords: &[Chord],
        (n, offset, scale): ([f64; 3], f64, f64),
    ) -> f64 {
        let blocks: usize = chords.iter().map(|c| (c.end - c.start) / LANES).sum();
        let [nx, ny, nz] = n.map(|c| _mm256_set1_pd(c));
        let (off, sc, round) = (
            _mm256_set1_pd(offset),
            _mm256_set1_pd(scale),
            _mm256_set1_pd(ROUND),
        );
        let abs = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX));
        let mut sum = _mm256_setzero_pd();
        let term = |x: __m256d, y: __m256d, z: __m256d, inside: __m256d| {
            let d = _mm256_sub_pd(
                _mm256_add_pd(
                    _mm256_add_pd(_mm256_mul_pd(nx, x), _mm256_mul_pd(ny, y)),
                    _mm256_mul_pd(nz, z),
                ),
                off,
            );
            let t = _mm256_sub_pd(
                _mm256_add_pd(_mm256_mul_pd(_mm256_and_pd(d, abs), sc), round),
                round,
            );
            _mm256_and_pd(t, inside)
        };
        for [x, y, z, m] in &kept[..blocks] {
            let [dx, dy, dz, inside] = [load(x), load(y), load(z), load(m)];
            let in_lo = _mm256_castsi256_pd(_mm256_cvtepi32_epi64(_mm256_castsi256_si128(inside)));
            let in_hi =
                _mm256_castsi256_pd(_mm256_cvtepi32_epi64(_mm256_extracti128_si256::<1>(inside)));
            sum = _mm256_add_pd(
                sum,
                term(
                    half::<false>(dx),
                    half::<false>(dy),
                    half::<false>(dz),
                    in_lo,
                ),
            );
            sum = _mm256_add_pd(
                sum,
                term(half::<true>(dx), half::<true>(dy), half::<true>(dz), in_hi),
            );
        }
        sum_pd(sum)
    }
}

impl BallGrid {
    /// The portable kernels' sample, for comparing with the AVX2 ones in tests.
    #[cfg(test)]
    fn sample_block_portable(
        &self,
        vertices: &[[i32; 3]],
        models: &[DVec3],
        fit: PlaneFit,
        s: &mut Scratch,
        out: &mut Vec<Sample>,
    ) {
        self.sample_block_any::<false>(vertices, models, fit, s, out)
    }
}

fn lattice(u: DVec3, step: f64) -> [i32; 3] {
    [
        (u.x * step).round() as i32,
        (u.y * step).round() as i32,
        (u.z * step).round() as i32,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two wavy sheets at depth 7, one surface point per marked cell.
    fn level() -> Level {
        let mut cells = Vec::new();
        let mut points = Vec::new();
        for base in [40.0, 70.0] {
            for i in 0..128u32 {
                for j in 0..128u32 {
                    let (x, y) = (i as f64 + 0.37, j as f64 + 0.61);
                    let z: f64 = base + 8.0 * (x / 10.0).sin() * (y / 13.0).cos();
                    cells.push([i, j, z.floor() as u32]);
                    points.push(DVec3::new(x, y, z));
                }
            }
        }
        Level {
            depth: 7,
            cells,
            points,
        }
    }

    /// The points the per-vertex query takes, by brute force over every row.
    fn reference_count(g: &BallGrid, v: [i32; 3]) -> u32 {
        let r = g.radius;
        let r2 = (r * r) as f32;
        let (z0, z1) = (g.row(v[2] as f64 - r), g.row(v[2] as f64 + r));
        let (y0, y1) = (g.row(v[1] as f64 - r), g.row(v[1] as f64 + r));
        let mut n = 0;
        for bz in z0..=z1 {
            for by in y0..=y1 {
                let (gz, gy) = (g.gap(v[2], v[2], bz), g.gap(v[1], v[1], by));
                let rest = r * r - gz * gz - gy * gy;
                if rest < 0.0 {
                    continue;
                }
                let half = rest.sqrt();
                let (lo, hi) = ((v[0] as f64 - half).floor(), (v[0] as f64 + half).ceil());
                let index = (bz * g.rows as i64 + by) as usize;
                for i in g.starts[index] as usize..g.starts[index + 1] as usize {
                    let (dx, dy, dz) = (
                        (g.xs[i] - v[0]) as f32,
                        (g.ys[i] - v[1]) as f32,
                        (g.zs[i] - v[2]) as f32,
                    );
                    let x = g.xs[i] as f64;
                    n += (x >= lo && x <= hi && dx * dx + dy * dy + dz * dz <= r2) as u32;
                }
            }
        }
        n
    }

    #[test]
    fn grouped_queries_take_the_per_vertex_points_and_both_kernels_agree_bit_for_bit() {
        let level = level();
        for radius_cells in [3.0, 10.3, 12.8] {
            let grid = BallGrid::new(&level, radius_cells);
            // Vertices near and between the sheets, in runs of close neighbours.
            let mut vertices = Vec::new();
            for i in 0..40 {
                for k in 0..6 {
                    let x = 5.0 + 3.0 * i as f64 + 0.7 * k as f64;
                    let y = 20.0 + 2.1 * i as f64 % 90.0 + 0.3 * k as f64;
                    let base = if i % 2 == 0 { 40.0 } else { 70.0 };
                    let z = base
                        + 8.0 * (x / 10.0).sin() * (y / 13.0).cos()
                        + (0.45 * (i + k) as f64) % 3.0
                        - 1.5;
                    vertices.push(grid.snap(DVec3::new(x, y, z)));
                }
            }
            let models = vec![DVec3::ZERO; vertices.len()];
            let mut a = Vec::new();
            grid.sample_block_portable(
                &vertices,
                &models,
                PlaneFit::Centroid,
                &mut Scratch::default(),
                &mut a,
            );
            let mut b = Vec::new();
            grid.sample_block(
                &vertices,
                &models,
                PlaneFit::Centroid,
                &mut Scratch::default(),
                &mut b,
            );
            for ((v, a), b) in vertices.iter().zip(&a).zip(&b) {
                assert_eq!(a.count, reference_count(&grid, *v), "at {v:?}");
                assert_eq!(a.count, b.count);
                assert_eq!(a.plane, b.plane);
                assert_eq!(a.error.to_bits(), b.error.to_bits());
                assert_eq!(a.count_ratio.to_bits(), b.count_ratio.to_bits());
            }
            assert!(a.iter().filter(|s| s.plane.is_some()).count() > vertices.len() / 2);
        }
    }
}
