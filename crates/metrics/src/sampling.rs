//! Deterministic area-weighted surface sampling (Monte Carlo, as in Metro and MeshLab's
//! Hausdorff filter), plus the mesh's own vertices.
//!
//! Cignoni, Rocchini, Scopigno, "Metro: measuring error on simplified surfaces", Computer
//! Graphics Forum 17(2), 1998: sample one surface, measure each sample's distance to the other.

use curvlod_mesh::Mesh;
use glam::DVec3;
use rayon::prelude::*;

use crate::MetricsOptions;

/// What a [`Sample`] is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SampleKind {
    /// One of the mesh's vertices.
    Vertex,
    /// A point spread evenly along an edge.
    Edge,
    /// A random area-weighted point inside a triangle.
    Face,
}

/// A point on a mesh's surface, with where it lies: a triangle and barycentric coordinates
/// (`point = b0·a + b1·b + b2·c` over the triangle's corners), so that per-vertex values can be
/// interpolated at it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// The point, in model space.
    pub point: DVec3,
    /// The index of the triangle it lies on (for a vertex or an edge, one of those there).
    pub triangle: u32,
    /// Barycentric coordinates in that triangle (non-negative, summing to 1).
    pub barycentric: [f64; 3],
    /// What kind of sample it is.
    pub kind: SampleKind,
}

/// SplitMix64 (Steele, Lea, Flood, "Fast splittable pseudorandom number generators", OOPSLA
/// 2014): one 64-bit state, passes BigCrush, and is all a fixed-seed sampler needs. Kept here
/// rather than pulling a `rand` stack so that the sample sequence can never change under us
/// with a dependency upgrade.
#[derive(Clone, Debug)]
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1): the top 53 bits fill an f64 mantissa exactly.
    fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// Samples `mesh` as `options` say, in this order: every vertex that a triangle references
/// (by index, when `include_vertices`); `edge_samples` points spread over the edges by length,
/// each edge getting its share evenly spaced (no randomness); then `samples` random points, each
/// on a triangle chosen with probability proportional to its area and uniform inside it. The
/// same mesh and options give the same samples on every machine. A mesh without area gets no
/// random points.
pub fn sample_surface(mesh: &Mesh, options: &MetricsOptions) -> Vec<Sample> {
    let mut samples =
        Vec::with_capacity(options.samples + options.edge_samples + mesh.vertex_count());
    if options.include_vertices {
        let mut first = vec![None; mesh.vertex_count()];
        for (t, tri) in mesh.triangles().iter().enumerate() {
            for (corner, &v) in tri.iter().enumerate() {
                first[v as usize].get_or_insert((t as u32, corner));
            }
        }
        for (v, at) in first.into_iter().enumerate() {
            if let Some((triangle, corner)) = at {
                let mut barycentric = [0.0; 3];
                barycentric[corner] = 1.0;
                samples.push(Sample {
                    point: mesh.positions()[v].as_dvec3(),
                    triangle,
                    barycentric,
                    kind: SampleKind::Vertex,
                });
            }
        }
    }
    if options.edge_samples > 0 {
        sample_edges(mesh, options.edge_samples, &mut samples);
    }
    sample_faces(mesh, options.samples, options.seed, &mut samples);
    samples
}

/// At most about `budget` samples of each kind, queried with `query`, for a cheaper measure
/// of the same statistics as querying every sample (see `Comparison::within`).
///
/// * Vertices and face points are thinned by one common factor, so that mean and RMS (taken
///   over both, as for the full set) keep their mix: face points are cut to a prefix of the
///   seeded sequence (itself an area-weighted random sample), vertices to every k-th in
///   Morton (z-curve) order, so that the kept ones cover the surface evenly whatever the file's
///   vertex order.
/// * Edge points are thinned to every k-th in Morton order.
/// * Then the search for the max is refined, up to `budget` more queries each: around each
///   thinned vertex or edge point whose distance is at least [`REFINE_SHARE`] of the largest
///   found, the ones skipped between it and its Morton neighbours; then from each vertex
///   queried so far that is that high, the vertices around it over the mesh's edges, as long
///   as they stay that high (see [`grow`]). They count for the max only (they come back as [`SampleKind::Edge`]), so that
///   mean and RMS stay unbiased. `samples` must be `mesh`'s, as [`sample_surface`] made them.
///
/// `full_faces` is the number of face points of the full set: `samples` may hold only its
/// prefix (sampled with a lower count to save time), and the factor is taken against the full
/// count, so that the mix is the full set's.
///
/// Returns the samples queried and their answers, in a fixed order. With every kind at most
/// `budget`, that is every sample in order, the same as querying them all.
#[allow(clippy::too_many_arguments)]
pub(crate) fn adaptive<N: Send>(
    mesh: &Mesh,
    layout: Option<&Layout>,
    seeds: &[u32],
    samples: &[Sample],
    full_faces: usize,
    budget: usize,
    query: &(dyn Fn(DVec3) -> N + Sync),
    distance: impl Fn(&N) -> f64,
) -> (Vec<Sample>, Vec<N>) {
    let count = |kind| samples.iter().filter(|s| s.kind == kind).count();
    let (vertices, edges) = (count(SampleKind::Vertex), count(SampleKind::Edge));
    let faces = samples.len() - vertices - edges;
    let all = |samples: &[Sample]| -> (Vec<Sample>, Vec<N>) {
        (
            samples.to_vec(),
            samples.par_iter().map(|s| query(s.point)).collect(),
        )
    };
    if vertices <= budget && edges <= budget && full_faces.max(faces) <= budget {
        return all(samples);
    }
    let owned;
    let layout = match layout {
        Some(layout) => layout,
        None => {
            owned = Layout::new(mesh, samples);
            &owned
        }
    };
    let (v, rest) = samples.split_at(vertices);
    let (e, f) = rest.split_at(edges);
    // One factor for vertices and faces, so that their mix in mean and RMS is kept.
    let factor = (budget as f64 / vertices.max(full_faces.max(faces)) as f64).min(1.0);
    let keep = |n: usize, factor: f64| ((n as f64 * factor).ceil() as usize).min(n);
    let (v_order, v_step) = (&layout.v_order, step(vertices, keep(vertices, factor)));
    let (e_order, e_step) = (&layout.e_order, step(edges, edges.min(budget)));
    let mut first: Vec<Sample> = Vec::new();
    first.extend(v_order.iter().step_by(v_step).map(|&i| v[i]));
    first.extend(e_order.iter().step_by(e_step).map(|&i| e[i]));
    first.extend_from_slice(&f[..keep(full_faces.max(faces), factor).min(faces)]);
    let (mut used, mut answers) = all(&first);

    // Refinement near the max: edge points by Morton windows, then vertices by growing over
    // the mesh's edges.
    let largest = answers.iter().map(&distance).fold(0.0f64, f64::max);
    let thinned_v = v_order.len().div_ceil(v_step);
    // (part, its Morton order, step, offset of its thinned answers, is it the vertices)
    let mut extra = Vec::new();
    let mut window_vertices = Vec::new();
    for (part, order, step, offset, vertices) in [
        (v, v_order, v_step, 0, true),
        (e, e_order, e_step, thinned_v, false),
    ] {
        if step <= 1 {
            continue;
        }
        let kept = order.len().div_ceil(step);
        let mut high: Vec<(f64, usize)> = (0..kept)
            .map(|k| (distance(&answers[offset + k]), k))
            .filter(|&(d, _)| largest > 0.0 && d >= REFINE_SHARE * largest)
            .collect();
        // Highest first, so that the budget goes where the max most likely is.
        high.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let mut added = 0;
        'windows: for (_, k) in high {
            let centre = k * step;
            let (lo, hi) = (
                centre.saturating_sub(step - 1),
                (centre + step).min(order.len()),
            );
            for j in (lo..hi).filter(|&j| j % step != 0) {
                if added >= budget {
                    break 'windows;
                }
                added += 1;
                if vertices {
                    window_vertices.push(order[j]);
                }
                extra.push(Sample {
                    kind: SampleKind::Edge,
                    ..part[order[j]]
                });
            }
        }
    }
    let (extra, extra_answers) = all(&extra);
    let mut known: Vec<(usize, f64)> = (0..thinned_v)
        .map(|k| (v_order[k * v_step], distance(&answers[k])))
        .collect();
    known.extend(
        window_vertices
            .iter()
            .zip(&extra_answers)
            .map(|(&i, n)| (i, distance(n))),
    );
    let largest = extra_answers.iter().map(&distance).fold(largest, f64::max);
    used.extend(extra);
    answers.extend(extra_answers);
    if v_step > 1 {
        let (grown, grown_answers) = grow(
            mesh, layout, v, &known, seeds, largest, budget, query, &distance,
        );
        used.extend(grown);
        answers.extend(grown_answers);
    }
    (used, answers)
}

/// Queries the vertices around the high ones of `known` (indices into `v`, the vertex
/// samples, with their distances): rounds over the mesh's edges, each querying the
/// unqueried neighbours of the last round's vertices that reach [`REFINE_SHARE`] of the
/// largest distance yet, until none does or `budget` vertices have been queried. So every
/// region of high distance that a thinned vertex lands in is searched whole, and its peak is
/// found. `seeds` (vertex ids, e.g. where the decimator's costliest collapses removed
/// vertices) are queried first and grow like the rest. The vertices come back as
/// [`SampleKind::Edge`] (for the max only).
#[allow(clippy::too_many_arguments)]
fn grow<N: Send>(
    mesh: &Mesh,
    layout: &Layout,
    v: &[Sample],
    known: &[(usize, f64)],
    seeds: &[u32],
    mut largest: f64,
    budget: usize,
    query: &(dyn Fn(DVec3) -> N + Sync),
    distance: &impl Fn(&N) -> f64,
) -> (Vec<Sample>, Vec<N>) {
    let vertex_of = |s: &Sample| vertex_of(mesh, s);
    let (rings, sample_of) = (&layout.rings, &layout.sample_of);
    let mut queried = vec![false; v.len()];
    for &(i, _) in known {
        queried[i] = true;
    }
    let mut frontier: Vec<usize> = known
        .iter()
        .filter(|&&(_, d)| largest > 0.0 && d >= REFINE_SHARE * largest)
        .map(|&(i, _)| i)
        .collect();
    let (mut used, mut answers) = (Vec::new(), Vec::new());
    // The seeds go first, as one round of their own.
    let mut seeded: Vec<usize> = seeds
        .iter()
        .filter_map(|&n| sample_of.get(n as usize).map(|&i| i as usize))
        .filter(|&i| i != u32::MAX as usize && !queried[i])
        .collect();
    seeded.sort_unstable();
    seeded.dedup();
    seeded.truncate(budget);
    let mut first = Some(seeded);
    while used.len() < budget {
        let mut next: Vec<usize> = match first.take() {
            Some(seeded) => seeded,
            None if frontier.is_empty() => break,
            None => frontier
                .iter()
                .flat_map(|&i| rings.of(vertex_of(&v[i])))
                .map(|&n| sample_of[n as usize] as usize)
                .filter(|&i| i != u32::MAX as usize && !queried[i])
                .collect(),
        };
        next.sort_unstable();
        next.dedup();
        next.truncate(budget - used.len());
        for &i in &next {
            queried[i] = true;
        }
        let found: Vec<N> = next.par_iter().map(|&i| query(v[i].point)).collect();
        largest = found.iter().map(distance).fold(largest, f64::max);
        frontier.clear();
        frontier.extend(
            next.iter()
                .zip(&found)
                .filter(|(_, n)| distance(n) >= REFINE_SHARE * largest)
                .map(|(&i, _)| i),
        );
        used.extend(next.iter().map(|&i| Sample {
            kind: SampleKind::Edge,
            ..v[i]
        }));
        answers.extend(found);
    }
    (used, answers)
}

/// Each vertex's neighbours over the mesh's edges (compressed rows).
struct Rings {
    start: Vec<u32>,
    list: Vec<u32>,
}

impl Rings {
    fn new(mesh: &Mesh) -> Rings {
        // Each corner sees its two triangle neighbours: count, fill, then dedup each row.
        let n = mesh.vertex_count();
        let mut start = vec![0u32; n + 1];
        for t in mesh.triangles() {
            for &v in t {
                start[v as usize + 1] += 2;
            }
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut list = vec![0u32; start[n] as usize];
        for t in mesh.triangles() {
            for k in 0..3 {
                let v = t[k] as usize;
                list[fill[v] as usize] = t[(k + 1) % 3];
                list[fill[v] as usize + 1] = t[(k + 2) % 3];
                fill[v] += 2;
            }
        }
        // Compact the rows in place.
        let mut write = 0usize;
        let mut compact = vec![0u32; n + 1];
        for v in 0..n {
            let (a, b) = (start[v] as usize, start[v + 1] as usize);
            list[a..b].sort_unstable();
            let mut last = None;
            for i in a..b {
                if last != Some(list[i]) {
                    last = Some(list[i]);
                    list[write] = list[i];
                    write += 1;
                }
            }
            compact[v + 1] = write as u32;
        }
        list.truncate(write);
        Rings {
            start: compact,
            list,
        }
    }

    fn of(&self, v: usize) -> &[u32] {
        &self.list[self.start[v] as usize..self.start[v + 1] as usize]
    }
}

/// A sample whose distance is at least this share of the largest one found gets its skipped
/// Morton neighbours queried too (see [`adaptive`]).
pub(crate) const REFINE_SHARE: f64 = 0.5;

/// The step that keeps `keep` of `n` samples (1: all of them).
fn step(n: usize, keep: usize) -> usize {
    if keep >= n {
        1
    } else {
        n.div_ceil(keep.max(1))
    }
}

/// The vertex a vertex sample stands on.
fn vertex_of(mesh: &Mesh, s: &Sample) -> usize {
    let corner = (0..3).max_by(|&a, &b| s.barycentric[a].total_cmp(&s.barycentric[b]));
    mesh.triangles()[s.triangle as usize][corner.unwrap_or(0)] as usize
}

/// What [`adaptive`] needs to know of a mesh's samples beyond the samples: the vertex and
/// edge samples in Morton order, the mesh's vertex neighbours, and each vertex's sample.
/// Made once for a mesh measured many times (the original of a chain).
pub(crate) struct Layout {
    v_order: Vec<usize>,
    e_order: Vec<usize>,
    rings: Rings,
    /// Vertex id → the index of its sample among the vertex samples (`u32::MAX`: none).
    sample_of: Vec<u32>,
}

impl Layout {
    /// The layout of `samples`, made by [`sample_surface`] on `mesh`.
    pub(crate) fn new(mesh: &Mesh, samples: &[Sample]) -> Layout {
        let vertices = samples
            .iter()
            .take_while(|s| s.kind == SampleKind::Vertex)
            .count();
        let edges = samples[vertices..]
            .iter()
            .take_while(|s| s.kind == SampleKind::Edge)
            .count();
        let (v, e) = (&samples[..vertices], &samples[vertices..vertices + edges]);
        let mut sample_of = vec![u32::MAX; mesh.vertex_count()];
        for (i, s) in v.iter().enumerate() {
            sample_of[vertex_of(mesh, s)] = i as u32;
        }
        let ((v_order, e_order), rings) = rayon::join(
            || rayon::join(|| morton_order(v), || morton_order(e)),
            || Rings::new(mesh),
        );
        Layout {
            v_order,
            e_order,
            rings,
            sample_of,
        }
    }
}

/// Indices of `samples` sorted along the z-order curve of their points (21 bits per axis over
/// their bounding box), ties by index.
fn morton_order(samples: &[Sample]) -> Vec<usize> {
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for s in samples {
        lo = lo.min(s.point);
        hi = hi.max(s.point);
    }
    let scale = (hi - lo).max(DVec3::splat(f64::MIN_POSITIVE));
    let spread = |x: u64| {
        // The 21 low bits of x, two zero bits between each.
        let mut x = x & 0x1f_ffff;
        x = (x | x << 32) & 0x001f_0000_0000_ffff;
        x = (x | x << 16) & 0x001f_0000_ff00_00ff;
        x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
        x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
        x = (x | x << 2) & 0x1249_2492_4924_9249;
        x
    };
    let code = |p: DVec3| {
        let q = ((p - lo) / scale * 2_097_151.0).clamp(DVec3::ZERO, DVec3::splat(2_097_151.0));
        spread(q.x as u64) | spread(q.y as u64) << 1 | spread(q.z as u64) << 2
    };
    let mut keyed: Vec<(u64, usize)> = samples
        .iter()
        .enumerate()
        .map(|(i, s)| (code(s.point), i))
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

/// Every edge of `mesh` (`v[0] < v[1]`) with the first triangle that has it, sorted by the
/// vertex pair: `Mesh::topology`'s edges and their first faces, without the rest of the
/// topology (a list of faces per edge was most of the cost of sampling a level) and without
/// a sort of all the half-edges.
fn edges_with_first_face(mesh: &Mesh) -> Vec<([u32; 2], u32)> {
    // Each half-edge goes into the bucket of its smaller end (a counting sort), with the
    // other end and its face; faces arrive in increasing order, so sorting each small bucket
    // by (other end, face) orders the whole list by vertex pair, then face.
    let collapsed = |t: &[u32; 3]| t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
    let halves = |t: &[u32; 3]| {
        let t = *t;
        (0..3).map(move |k| (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3])))
    };
    let n = mesh.vertex_count();
    let mut start = vec![0u32; n + 1];
    // A triangle that repeats a position has no edges (as in `Mesh::topology`).
    for t in mesh.triangles().iter().filter(|t| !collapsed(t)) {
        for (a, _) in halves(t) {
            start[a as usize + 1] += 1;
        }
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut half = vec![(0u32, 0u32); start[n] as usize];
    for (f, t) in mesh.triangles().iter().enumerate() {
        if collapsed(t) {
            continue;
        }
        for (a, b) in halves(t) {
            half[fill[a as usize] as usize] = (b, f as u32);
            fill[a as usize] += 1;
        }
    }
    let mut edges = Vec::with_capacity(half.len() / 2 + 1);
    for a in 0..n {
        let row = &mut half[start[a] as usize..start[a + 1] as usize];
        row.sort_unstable();
        let mut last = None;
        for &(b, f) in row.iter() {
            if last != Some(b) {
                last = Some(b);
                edges.push(([a as u32, b], f));
            }
        }
    }
    edges
}

fn sample_edges(mesh: &Mesh, count: usize, samples: &mut Vec<Sample>) {
    let edges = edges_with_first_face(mesh);
    let length = |v: [u32; 2]| {
        (mesh.positions()[v[0] as usize] - mesh.positions()[v[1] as usize]).length() as f64
    };
    let total: f64 = edges.iter().map(|e| length(e.0)).sum();
    if total <= 0.0 || !total.is_finite() {
        return;
    }
    for &(v, t) in &edges {
        let n = (length(v) / total * count as f64).round() as usize;
        let tri = mesh.triangles()[t as usize];
        let corner = |v: u32| {
            tri.iter()
                .position(|&c| c == v)
                .expect("an edge's face holds its ends")
        };
        let (i, j) = (corner(v[0]), corner(v[1]));
        let (a, b) = (
            mesh.positions()[v[0] as usize].as_dvec3(),
            mesh.positions()[v[1] as usize].as_dvec3(),
        );
        for k in 0..n {
            // Midpoints of n equal parts: evenly spaced, and never a vertex (those come first).
            let s = (k as f64 + 0.5) / n as f64;
            let mut barycentric = [0.0; 3];
            barycentric[i] = 1.0 - s;
            barycentric[j] = s;
            samples.push(Sample {
                point: a.lerp(b, s),
                triangle: t,
                barycentric,
                kind: SampleKind::Edge,
            });
        }
    }
}

fn sample_faces(mesh: &Mesh, count: usize, seed: u64, samples: &mut Vec<Sample>) {
    let mut cumulative = Vec::with_capacity(mesh.triangle_count());
    let mut total = 0.0;
    for t in 0..mesh.triangle_count() {
        total += mesh.face_area(t);
        cumulative.push(total);
    }
    if total <= 0.0 || !total.is_finite() {
        return;
    }
    let mut rng = SplitMix64(seed);
    for _ in 0..count {
        let r = rng.next_f64() * total;
        // The first triangle whose cumulative area exceeds r; zero-area triangles never are.
        let t = cumulative
            .partition_point(|&c| c <= r)
            .min(cumulative.len() - 1);
        // Uniform in a triangle: with s = √u1, (1 − s, s(1 − u2), s·u2) (Osada et al., "Shape
        // distributions", ACM TOG 21(4), 2002, eq. 1).
        let s = rng.next_f64().sqrt();
        let u2 = rng.next_f64();
        let barycentric = [1.0 - s, s * (1.0 - u2), s * u2];
        let [a, b, c] = mesh.triangle_positions(t).map(|p| p.as_dvec3());
        samples.push(Sample {
            point: a * barycentric[0] + b * barycentric[1] + c * barycentric[2],
            triangle: t as u32,
            barycentric,
            kind: SampleKind::Face,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use curvlod_mesh::shapes;

    fn faces_only(samples: usize, seed: u64) -> MetricsOptions {
        MetricsOptions::default()
            .with_samples(samples)
            .with_edge_samples(0)
            .with_include_vertices(false)
            .with_seed(seed)
    }

    #[test]
    fn the_same_seed_gives_the_same_samples_and_another_seed_others() {
        let m = shapes::icosphere(1.0, 2);
        let a = sample_surface(&m, &faces_only(500, 7));
        assert_eq!(a, sample_surface(&m, &faces_only(500, 7)));
        assert_ne!(a, sample_surface(&m, &faces_only(500, 8)));
    }

    #[test]
    fn vertices_come_first_and_only_referenced_ones() {
        let m = Mesh::from_triangles(
            vec![
                DVec3::ZERO.as_vec3(),
                glam::Vec3::X,
                glam::Vec3::Y,
                glam::Vec3::Z,
            ],
            vec![[0, 1, 2]],
        )
        .unwrap();
        let options = faces_only(3, 1).with_include_vertices(true);
        let s = sample_surface(&m, &options);
        assert_eq!(s.len(), 6);
        assert!(
            s[..3].iter().all(|s| s.kind == SampleKind::Vertex) && s[3].kind == SampleKind::Face
        );
        assert_eq!(s[1].point, DVec3::X);
        assert_eq!(s[1].barycentric, [0.0, 1.0, 0.0]);
    }

    #[test]
    fn edge_samples_spread_evenly_by_length() {
        // A right triangle with legs 3 and 4: edges of 3, 4 and 5 get 3, 4 and 5 of 12 points.
        let m = Mesh::from_triangles(
            vec![glam::Vec3::ZERO, glam::Vec3::X * 3.0, glam::Vec3::Y * 4.0],
            vec![[0, 1, 2]],
        )
        .unwrap();
        let options = faces_only(0, 1).with_edge_samples(12);
        let s = sample_surface(&m, &options);
        let along_x: Vec<f64> = s
            .iter()
            .filter(|s| s.point.y == 0.0)
            .map(|s| s.point.x)
            .collect();
        assert_eq!(along_x.len(), 3);
        for (x, expected) in along_x.iter().zip([0.5, 1.5, 2.5]) {
            assert!((x - expected).abs() < 1e-12, "{along_x:?}");
        }
        assert_eq!(s.len(), 12);
        assert!(s.iter().all(|s| s.kind == SampleKind::Edge));
        let [a, b, c] = m.triangle_positions(0).map(|p| p.as_dvec3());
        for x in &s {
            let rebuilt = a * x.barycentric[0] + b * x.barycentric[1] + c * x.barycentric[2];
            assert!((rebuilt - x.point).length() < 1e-12);
        }
    }

    #[test]
    fn edges_and_first_faces_are_the_topologys() {
        // A mesh with a collapsed triangle, a non-manifold edge and a border.
        let mut m = shapes::bumpy_blob(1);
        let (positions, mut triangles) = (m.positions().to_vec(), m.triangles().to_vec());
        triangles.push([0, 0, 1]);
        triangles.push(triangles[3]);
        triangles.swap(0, 5);
        triangles.remove(7);
        m = Mesh::from_triangles(positions, triangles).unwrap();
        let expected: Vec<([u32; 2], u32)> = m
            .topology()
            .edges
            .iter()
            .map(|e| (e.v, e.faces[0]))
            .collect();
        assert_eq!(edges_with_first_face(&m), expected);
    }

    #[test]
    fn samples_spread_by_area() {
        // Two triangles of areas 0.5 and 3.
        let m = Mesh::from_triangles(
            vec![
                glam::Vec3::ZERO,
                glam::Vec3::X,
                glam::Vec3::Y,
                glam::Vec3::new(2.0, 0.0, 0.0),
                glam::Vec3::new(5.0, 0.0, 0.0),
                glam::Vec3::new(2.0, 2.0, 0.0),
            ],
            vec![[0, 1, 2], [3, 4, 5]],
        )
        .unwrap();
        let s = sample_surface(&m, &faces_only(40_000, 3));
        let on_second = s.iter().filter(|s| s.triangle == 1).count() as f64 / s.len() as f64;
        // Area share 3 / 3.5 ≈ 0.857; the binomial standard deviation is ≈ 0.0017.
        assert!((on_second - 3.0 / 3.5).abs() < 0.006, "{on_second}");
        assert!(s.iter().all(|s| s.barycentric.iter().all(|&b| b >= 0.0)
            && (s.barycentric.iter().sum::<f64>() - 1.0).abs() < 1e-12));
    }
}
