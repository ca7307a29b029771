//! Ball queries over the points of one depth (paper section 4, step 3), and the per-vertex
//! measure in voxel mode.
//!
//! Points are snapped to an integer lattice of `2^Q` steps per cell and bucketed into rows:
//! columns along x of `2^b × 2^b` cells in y and z, each row sorted by x. A query visits the
//! rows the ball reaches, finds the x interval of the ball's chord in each by binary search,
//! and tests those points only. With `b` chosen from R/h the work per vertex is a fixed
//! multiple of the ≈ π(R/h)² points in the ball, whatever R is.
//!
//! Why a lattice: every coordinate relative to the (snapped) vertex is then a small integer,
//! so the sums Σq and Σqqᵀ are exact in f64 and therefore independent of the order the points
//! come in. A mirror-symmetric model gives mirror-symmetric sums bit for bit, and with the
//! order-free fit (see `fit`) mirrored vertices get the same curvature bit for bit. Q is
//! chosen per scale so that no sum can exceed 2^52; the snapping moves a point by at most
//! 2^−(Q+1) cells (Q is 15 at the default h ≤ R/10, i.e. 1.5e−5 h).

use glam::DVec3;

use crate::fit::{fit_plane, FittedPlane, Moments, PlaneFit};
use crate::voxel::Level;

/// Largest row array (rows per axis squared): 4M entries of 4 bytes. Beyond it, rows widen.
const MAX_ROWS: u64 = 1 << 22;

/// One scale's queryable points.
pub(crate) struct BallGrid {
    /// Lattice steps per cell, log2.
    q_bits: u32,
    /// The ball radius in lattice steps.
    radius: f64,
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

/// Per-thread buffers of one query, reused across vertices.
#[derive(Default)]
pub(crate) struct Scratch {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
}

/// The measure at one vertex before weighting.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sample {
    /// Points in the ball.
    pub count: u32,
    /// The plane (relative to the vertex, lattice steps), `None` when undefined.
    pub plane: Option<FittedPlane>,
    /// Σ|d| / (N·R), the paper's normalized error.
    pub error: f64,
    /// N / OptPlane.
    pub count_ratio: f64,
}

fn log2_ceil(x: f64) -> i32 {
    x.log2().ceil() as i32
}

impl BallGrid {
    /// The grid of `level`'s points for a ball of `radius_cells` cells (R/h).
    pub fn new(level: &Level, radius_cells: f64) -> BallGrid {
        let cells = 1u64 << level.depth;
        // Rows about R/4 wide: the rows a ball reaches then hold about 1.3× the points inside
        // it, at the price of some 100 row look-ups per query (cheap: most are empty).
        let mut row_bits = (radius_cells / 4.0).log2().floor().max(0.0) as u32;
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
        // Counting sort by row, then each row by x.
        let mut order = vec![(0i32, 0u32); level.cells.len()];
        let mut fill = starts.clone();
        for (i, (&c, &p)) in level.cells.iter().zip(&level.points).enumerate() {
            let slot = &mut fill[row_of(c)];
            order[*slot as usize] = (lattice(p, step)[0], i as u32);
            *slot += 1;
        }
        for w in starts.windows(2) {
            order[w[0] as usize..w[1] as usize].sort_unstable();
        }
        let n = order.len();
        let (mut xs, mut ys, mut zs) = (vec![0i32; n], vec![0i32; n], vec![0i32; n]);
        for (slot, &(_, i)) in order.iter().enumerate() {
            let [x, y, z] = lattice(level.points[i as usize], step);
            xs[slot] = x;
            ys[slot] = y;
            zs[slot] = z;
        }
        BallGrid {
            q_bits,
            radius: radius_cells * step,
            shift,
            rows,
            starts,
            xs,
            ys,
            zs,
            abs_scale: 2f64.powi(k),
            radius_cells,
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

    /// The measure at the snapped vertex `v`; `model_vertex` is the vertex in lattice steps
    /// from the normalized model's origin (for the normal-equation form).
    pub fn sample(
        &self,
        v: [i32; 3],
        model_vertex: DVec3,
        fit: PlaneFit,
        s: &mut Scratch,
    ) -> Sample {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            return unsafe { self.sample_avx2(v, model_vertex, fit, s) };
        }
        self.sample_any(v, model_vertex, fit, s)
    }

    /// [`BallGrid::sample`] compiled for AVX2: the lane loops become 256-bit operations. The
    /// result is the same bit for bit (no fused multiply-add, and the sums are exact).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn sample_avx2(
        &self,
        v: [i32; 3],
        model_vertex: DVec3,
        fit: PlaneFit,
        s: &mut Scratch,
    ) -> Sample {
        self.sample_any(v, model_vertex, fit, s)
    }

    #[inline(always)]
    fn sample_any(
        &self,
        v: [i32; 3],
        model_vertex: DVec3,
        fit: PlaneFit,
        s: &mut Scratch,
    ) -> Sample {
        let n = self.gather(v, s);
        let count = n as u32;
        let mut m = Moments {
            n: n as f64,
            ..Moments::default()
        };
        // Four lanes: the sums are exact, so splitting them changes nothing but the speed.
        let mut acc = [[0.0f64; 4]; 9];
        let (xs, ys, zs) = (&s.x[..n], &s.y[..n], &s.z[..n]);
        let chunks = n / 4;
        for c in 0..chunks {
            // One lane per index: the nine accumulators are indexed together.
            #[allow(clippy::needless_range_loop)]
            for l in 0..4 {
                let i = 4 * c + l;
                let (x, y, z) = (xs[i] as f64, ys[i] as f64, zs[i] as f64);
                acc[0][l] += x;
                acc[1][l] += y;
                acc[2][l] += z;
                acc[3][l] += x * x;
                acc[4][l] += x * y;
                acc[5][l] += x * z;
                acc[6][l] += y * y;
                acc[7][l] += y * z;
                acc[8][l] += z * z;
            }
        }
        for i in 4 * chunks..n {
            let (x, y, z) = (xs[i] as f64, ys[i] as f64, zs[i] as f64);
            for (a, v) in acc
                .iter_mut()
                .zip([x, y, z, x * x, x * y, x * z, y * y, y * z, z * z])
            {
                a[0] += v;
            }
        }
        let total = |a: &[f64; 4]| (a[0] + a[1]) + (a[2] + a[3]);
        m.s1 = DVec3::new(total(&acc[0]), total(&acc[1]), total(&acc[2]));
        for k in 0..6 {
            m.s2[k] = total(&acc[3 + k]);
        }
        let plane = if n >= 3 {
            fit_plane(&m, fit, model_vertex)
        } else {
            None
        };
        let Some(p) = plane else {
            return Sample {
                count,
                plane: None,
                error: f64::NAN,
                count_ratio: f64::NAN,
            };
        };
        // Rounding |d| to a fixed grid before summing makes the sum exact; adding and removing
        // 2^52 is the branch-free round-to-nearest for values below 2^52.
        const ROUND: f64 = (1u64 << 52) as f64;
        let (nx, ny, nz, off, sc) = (p.normal.x, p.normal.y, p.normal.z, p.offset, self.abs_scale);
        let mut lanes = [0.0f64; 4];
        for c in 0..chunks {
            for (l, lane) in lanes.iter_mut().enumerate() {
                let i = 4 * c + l;
                let d = nx * xs[i] as f64 + ny * ys[i] as f64 + nz * zs[i] as f64 - off;
                *lane += (d.abs() * sc + ROUND) - ROUND;
            }
        }
        for i in 4 * chunks..n {
            let d = nx * xs[i] as f64 + ny * ys[i] as f64 + nz * zs[i] as f64 - off;
            lanes[0] += (d.abs() * sc + ROUND) - ROUND;
        }
        let abs_sum = ((lanes[0] + lanes[1]) + (lanes[2] + lanes[3])) / sc;
        let opt_plane = std::f64::consts::PI
            * self.radius_cells
            * self.radius_cells
            * p.normal.abs().element_sum();
        let r = n as f64 / opt_plane;
        Sample {
            count,
            plane: Some(p),
            error: abs_sum / (n as f64 * self.radius),
            count_ratio: r.min(1.0 / r),
        }
    }

    /// Copies the points within the ball around `v` into `s`, relative to `v`; returns their
    /// number.
    #[inline(always)]
    fn gather(&self, v: [i32; 3], s: &mut Scratch) -> usize {
        let r = self.radius;
        let r2 = (r * r) as f32;
        let last = self.rows as i64 - 1;
        let row = |x: f64| ((x.floor() as i64) >> self.shift).clamp(0, last);
        let span = |axis: usize| (row(v[axis] as f64 - r), row(v[axis] as f64 + r));
        let ((z0, z1), (y0, y1)) = (span(2), span(1));
        // Distance from a coordinate to the lattice interval of row index b along one axis.
        let gap = |c: i32, b: i64| {
            let lo = (b << self.shift) as f64;
            let hi = ((b + 1) << self.shift) as f64;
            let c = c as f64;
            (lo - c).max(c - hi).max(0.0)
        };
        let (vx, vy, vz) = (v[0], v[1], v[2]);
        let mut n = 0usize;
        let nr = self.rows as i64;
        for bz in z0..=z1 {
            let gz = gap(vz, bz);
            for by in y0..=y1 {
                let gy = gap(vy, by);
                let rest = r * r - gz * gz - gy * gy;
                if rest < 0.0 {
                    continue;
                }
                let index = (bz * nr + by) as usize;
                let (start, end) = (self.starts[index] as usize, self.starts[index + 1] as usize);
                if start == end {
                    continue;
                }
                // The chord of the ball along x at this row's closest y and z.
                let half = rest.sqrt();
                let xs = &self.xs[start..end];
                let (x_lo, x_hi) = ((vx as f64 - half).floor(), (vx as f64 + half).ceil());
                let lo = start + xs.partition_point(|&x| (x as f64) < x_lo);
                let hi = start + xs.partition_point(|&x| (x as f64) <= x_hi);
                if lo == hi {
                    continue;
                }
                if s.x.len() < n + (hi - lo) {
                    let len = (n + hi - lo).next_power_of_two();
                    s.x.resize(len, 0.0);
                    s.y.resize(len, 0.0);
                    s.z.resize(len, 0.0);
                }
                let (xs, ys, zs) = (&self.xs[lo..hi], &self.ys[lo..hi], &self.zs[lo..hi]);
                let (bx, by_, bz_) = (
                    &mut s.x[n..n + hi - lo],
                    &mut s.y[n..n + hi - lo],
                    &mut s.z[n..n + hi - lo],
                );
                let mut k = 0usize;
                for i in 0..hi - lo {
                    let dx = (xs[i] - vx) as f32;
                    let dy = (ys[i] - vy) as f32;
                    let dz = (zs[i] - vz) as f32;
                    bx[k] = dx;
                    by_[k] = dy;
                    bz_[k] = dz;
                    k += (dx * dx + dy * dy + dz * dz <= r2) as usize;
                }
                n += k;
            }
        }
        n
    }
}

fn lattice(u: DVec3, step: f64) -> [i32; 3] {
    [
        (u.x * step).round() as i32,
        (u.y * step).round() as i32,
        (u.z * step).round() as i32,
    ]
}
