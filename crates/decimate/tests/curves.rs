//! Vertices on a non-manifold curve move along it, under the strict rules. Two shapes built
//! here: a "book" of three curved pages meeting along a quarter circle (every spine edge has
//! three triangles), and a grid with flaps lying on it (a triangle over two edges of the grid,
//! as scanned meshes repaired by hole filling have them). Pinning the curves' vertices would
//! leave more than a triangle per spine edge (and three pinned vertices per flap) above the
//! targets; moving along the curves, the strict runs reach the targets, the spine stays on its
//! arc, each page stays a manifold disc facing the way it did, the flaps vanish, and the
//! outputs do not depend on the thread count.

use curvlod_decimate::{simplify, Engine, Simplified, SimplifyOptions, Stage, Target};
use curvlod_mesh::{Mesh, Vec3};
use glam::DVec3;

mod support;
use support::on_threads;

const ENGINES: [Engine; 2] = [Engine::Greedy, Engine::Passes];

/// Segments of the spine, rows of each page, the pages' angles around the spine.
const SPINE: usize = 16;
const ROWS: usize = 6;
const PAGES: [f64; 3] = [
    0.0,
    2.0 * std::f64::consts::PI / 3.0,
    4.0 * std::f64::consts::PI / 3.0,
];
const QUARTER: f64 = std::f64::consts::FRAC_PI_2;

/// The spine's point at angle `t`: the unit circle in the plane z = 0.
fn spine(t: f64) -> DVec3 {
    DVec3::new(t.cos(), t.sin(), 0.0)
}

/// Page `p`'s direction away from the spine at `t`.
fn away(p: usize, t: f64) -> DVec3 {
    PAGES[p].cos() * spine(t) + PAGES[p].sin() * DVec3::Z
}

/// Page `p`'s normal at `t`, as the book's triangles wind it.
fn page_normal(p: usize, t: f64) -> DVec3 {
    let tangent = DVec3::new(-t.sin(), t.cos(), 0.0);
    tangent.cross(away(p, t))
}

/// Three pages of `SPINE × ROWS` quads along the quarter circle, each `0.5` wide, sharing the
/// spine's vertices.
fn book() -> Mesh {
    let t = |i: usize| QUARTER * i as f64 / SPINE as f64;
    let mut positions: Vec<Vec3> = (0..=SPINE).map(|i| spine(t(i)).as_vec3()).collect();
    let mut triangles = Vec::new();
    for p in 0..PAGES.len() {
        let first = positions.len() as u32;
        for i in 0..=SPINE {
            for j in 1..=ROWS {
                let s = 0.5 * j as f64 / ROWS as f64;
                positions.push((spine(t(i)) + s * away(p, t(i))).as_vec3());
            }
        }
        let at = |i: usize, j: usize| -> u32 {
            if j == 0 {
                i as u32
            } else {
                first + (i * ROWS + j - 1) as u32
            }
        };
        for i in 0..SPINE {
            for j in 0..ROWS {
                let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
            }
        }
    }
    // Each page is its own material, so that the output says which page a triangle is on.
    let materials = (0..triangles.len())
        .map(|f| (f / (2 * SPINE * ROWS)) as u32)
        .collect();
    let mut parts = Mesh::from_triangles(positions, triangles)
        .unwrap()
        .into_parts();
    parts.materials = materials;
    Mesh::from_parts(parts).unwrap()
}

/// The page a triangle of the book lies on (its material), and the spine's angle at its
/// centroid.
fn page_of(m: &Mesh, f: usize) -> (usize, f64) {
    let [a, b, c] = m.triangle_positions(f).map(|p| p.as_dvec3());
    let centroid = (a + b + c) / 3.0;
    (m.material(f) as usize, centroid.y.atan2(centroid.x))
}

/// The edges of three or more triangles and the positions on them.
fn nonmanifold_vertices(m: &Mesh) -> Vec<u32> {
    let mut edges = std::collections::BTreeMap::new();
    for t in m.triangles() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    let mut out: Vec<u32> = edges
        .iter()
        .filter(|e| *e.1 > 2)
        .flat_map(|(&(a, b), _)| [a, b])
        .collect();
    out.sort_unstable();
    out.dedup();
    out
}

fn options(engine: Engine, ratio: f32, ladder: Vec<Stage>) -> SimplifyOptions {
    SimplifyOptions::default()
        .with_engine(engine)
        .with_target(Target::Ratio(ratio))
        .with_ladder(ladder)
}

fn run(m: &Mesh, o: &SimplifyOptions) -> Simplified {
    simplify(m, o).unwrap()
}

#[test]
fn a_book_of_three_pages_reaches_its_target_along_its_spine_and_keeps_its_pages() {
    let m = book();
    for engine in ENGINES {
        let ratio = 0.05;
        let target = curvlod_decimate::target_triangles(Target::Ratio(ratio), m.triangle_count());
        // With every spine vertex pinned, each of the 16 spine edges would keep a triangle on
        // each of the three pages (one triangle over three spine vertices can hold two of
        // them): more than one triangle per spine edge above the target. The strict rules
        // alone, no ladder, reach it: on it, or just above it (a collapse along the spine
        // removes three triangles).
        let new = run(&m, &options(engine, ratio, Vec::new()));
        let r = &new.report;
        assert!(
            (target..=target + 2).contains(&r.triangles),
            "{engine:?} {r:?}"
        );
        assert!(r.triangles < target + SPINE, "{engine:?} {r:?}");
        assert!(r.relaxed.is_empty(), "{engine:?} {r:?}");
        let out = &new.mesh;
        assert_eq!(
            &new.record.replay(&m, r.triangles).unwrap(),
            out,
            "{engine:?}"
        );
        // The spine: its vertices on the arc (the two ends stay where they were), and the arc
        // never far from the spine's polyline.
        let on_spine = nonmanifold_vertices(out);
        assert!(
            on_spine.len() >= 2 && on_spine.len() < SPINE + 1,
            "{on_spine:?}"
        );
        let p = out.positions();
        let off_arc = |q: DVec3| {
            let radial = (q.x * q.x + q.y * q.y).sqrt();
            ((radial - 1.0).powi(2) + q.z * q.z).sqrt()
        };
        let worst = on_spine
            .iter()
            .map(|&v| off_arc(p[v as usize].as_dvec3()))
            .fold(0.0, f64::max);
        for end in [spine(0.0), spine(QUARTER)] {
            assert!(
                on_spine
                    .iter()
                    .any(|&v| p[v as usize].as_dvec3().distance(end) < 1e-6),
                "{engine:?}: the spine's end {end} moved"
            );
        }
        let mut angles: Vec<f64> = on_spine
            .iter()
            .map(|&v| p[v as usize].y.atan2(p[v as usize].x) as f64)
            .collect();
        angles.sort_by(f64::total_cmp);
        let widest = angles.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
        // A chord of angle `w` is 1 − cos(w / 2) from the arc at its middle.
        let sag = 1.0 - (widest / 2.0).cos();
        assert!(
            sag < 0.02,
            "{engine:?}: the spine cuts {sag} inside its arc"
        );
        // The spine moves with its pages from the start, so it keeps about as few vertices as
        // they do (6 or 7 here): a vertex placed for its two chords sits off the arc, but by
        // less than a chord sags inside it.
        assert!(
            worst < sag,
            "{engine:?}: a spine vertex {worst} off the arc, more than the sag {sag}"
        );
        // Each page: a manifold disc, every triangle facing the way the page's input did.
        let mut pages: Vec<Vec<[u32; 3]>> = vec![Vec::new(); PAGES.len()];
        for f in 0..out.triangle_count() {
            let (page, t) = page_of(out, f);
            let n = out.face_cross(f).normalize();
            assert!(
                n.dot(page_normal(page, t)) > 0.0,
                "{engine:?}: triangle {f} of page {page} turned"
            );
            pages[page].push(out.triangles()[f]);
        }
        for (page, tris) in pages.into_iter().enumerate() {
            assert!(!tris.is_empty(), "{engine:?}: page {page} vanished");
            let sheet = Mesh::from_triangles(p.to_vec(), tris).unwrap();
            let t = sheet.topology_report();
            assert_eq!(
                (
                    t.nonmanifold_edges,
                    t.nonmanifold_vertices,
                    t.misoriented_edges
                ),
                (0, 0, 0),
                "{engine:?}: page {page} {t:?}"
            );
            assert_eq!(
                (t.components, t.boundary_loops),
                (1, 1),
                "{engine:?}: {t:?}"
            );
        }
    }
}

#[test]
fn the_book_comes_out_the_same_on_one_thread_and_on_four() {
    let m = book();
    for engine in ENGINES {
        for ratio in [0.05, 0.02] {
            let o = options(engine, ratio, Stage::AUTO.to_vec());
            let one = on_threads(1, || run(&m, &o));
            let four = on_threads(4, || run(&m, &o));
            assert_eq!(one.mesh, four.mesh, "{engine:?} {ratio}");
            assert_eq!(one.record, four.record, "{engine:?} {ratio}");
        }
    }
}

/// The height of the flapped grid at `(x, y)`: a gentle bump.
fn height(x: f64, y: f64) -> f64 {
    0.05 * (3.0 * x).sin() * (2.0 * y).cos()
}

/// A grid of `n × n` quads over the unit square (each split along its `(i + 1, j)–(i, j + 1)`
/// diagonal), with a flap `(i, j), (i + 1, j), (i + 1, j + 1)` on every fourth quad inside:
/// the flap's two grid edges hold three triangles, its third edge is a border.
fn flapped_grid(n: usize) -> (Mesh, usize) {
    let at = |i: usize, j: usize| (i * (n + 1) + j) as u32;
    let mut positions = Vec::new();
    for i in 0..=n {
        for j in 0..=n {
            let (x, y) = (i as f64 / n as f64, j as f64 / n as f64);
            positions.push(Vec3::new(x as f32, y as f32, height(x, y) as f32));
        }
    }
    let mut triangles = Vec::new();
    for i in 0..n {
        for j in 0..n {
            triangles.push([at(i, j), at(i + 1, j), at(i, j + 1)]);
            triangles.push([at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    let mut flaps = 0;
    for i in (2..n - 2).step_by(4) {
        for j in (2..n - 2).step_by(4) {
            triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            flaps += 1;
        }
    }
    (Mesh::from_triangles(positions, triangles).unwrap(), flaps)
}

#[test]
fn flaps_on_a_grid_shrink_away_and_the_grid_reaches_its_target() {
    let (m, flaps) = flapped_grid(24);
    assert_eq!(flaps, 25);
    assert_eq!(m.topology_report().nonmanifold_edges, 2 * flaps);
    for engine in ENGINES {
        let ratio = 0.02;
        let target = curvlod_decimate::target_triangles(Target::Ratio(ratio), m.triangle_count());
        // Three pinned vertices per flap would leave more than twice the target; the strict
        // rules alone reach it.
        let new = run(&m, &options(engine, ratio, Vec::new()));
        let r = &new.report;
        assert!(
            r.triangles == target || r.triangles == target + 1,
            "{engine:?} {r:?}"
        );
        assert!(r.relaxed.is_empty(), "{engine:?} {r:?}");
        // A flap's corner moves round the corner of its curve, priced as a border vertex
        // rounding a corner of its border, so flaps go as the grid's own collapses get as
        // dear: at this level at most one of the 25 is left, whole (its two grid edges of
        // three triangles, its third edge a border of its own).
        let t = new.mesh.topology_report();
        let left = t.nonmanifold_edges / 2;
        assert!(left <= 1, "{engine:?}: {left} flaps left {t:?}");
        assert_eq!(
            (
                t.nonmanifold_edges,
                t.nonmanifold_vertices,
                t.misoriented_edges
            ),
            (2 * left, 3 * left, 0),
            "{engine:?} {t:?}"
        );
        assert_eq!(
            (t.components, t.boundary_loops),
            (1, 1 + left),
            "{engine:?} {t:?}"
        );
        for f in 0..new.mesh.triangle_count() {
            assert!(
                new.mesh.face_cross(f).z > 0.0,
                "{engine:?}: {f} turned over"
            );
        }
        // Every vertex stays on the bump (it is nearly flat: the kept places lie on it, and
        // an optimum off it by more than this would show a moved flap or a fold).
        let worst = new
            .mesh
            .positions()
            .iter()
            .map(|p| (p.z as f64 - height(p.x as f64, p.y as f64)).abs())
            .fold(0.0, f64::max);
        assert!(worst < 0.02, "{engine:?}: a vertex {worst} off the surface");
        let o = options(engine, ratio, Stage::AUTO.to_vec());
        let one = on_threads(1, || run(&m, &o));
        let four = on_threads(4, || run(&m, &o));
        assert_eq!(one.mesh, four.mesh, "{engine:?}");
        assert_eq!(one.record, four.record, "{engine:?}");
    }
}

#[test]
fn a_membrane_across_a_tube_stays_and_the_tube_is_never_pinched() {
    // A torus of triangular cross-section with a triangle across it, over the first ring: each
    // ring edge has the membrane and two tube triangles, every ring vertex is a curve vertex.
    // A collapse along a ring edge passes the link condition over all the triangles (the
    // third ring vertex is the membrane's apex) but not on the tube's sheet, where it would
    // pinch the ring's other two edges into one edge of four triangles.
    let torus = curvlod_mesh::shapes::torus(1.0, 0.3, 24, 3);
    let mut triangles = torus.triangles().to_vec();
    triangles.push([0, 1, 2]);
    let m = Mesh::from_triangles(torus.positions().to_vec(), triangles).unwrap();
    assert_eq!(m.topology_report().nonmanifold_edges, 3);
    for engine in ENGINES {
        let out = run(&m, &options(engine, 0.02, Stage::AUTO.to_vec()));
        let mut edges = std::collections::BTreeMap::new();
        for t in out.mesh.triangles() {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
        assert!(edges.values().all(|&n| n <= 3), "{engine:?}: {edges:?}");
        let t = out.mesh.topology_report();
        assert_eq!(t.nonmanifold_edges, 3, "{engine:?}: {t:?}");
        // The membrane's corners, where they were.
        let corners: Vec<Vec3> = nonmanifold_vertices(&out.mesh)
            .iter()
            .map(|&v| out.mesh.positions()[v as usize])
            .collect();
        assert_eq!(corners, m.positions()[..3].to_vec(), "{engine:?}");
    }
}

/// [`book`] with normals: one wedge per page at every spine vertex (the pages meet at an
/// angle, so each has its own normal there), one wedge at every other vertex.
fn book_with_normals() -> Mesh {
    let m = book();
    let per_page = 2 * SPINE * ROWS;
    let spine_vertices = (SPINE + 1) as u32;
    let n = m.vertex_count() as u32;
    // Wedges: one per position (the spine's for page 0), then the spine's for pages 1 and 2.
    let mut wedge_positions: Vec<u32> = (0..n).collect();
    for _ in 1..PAGES.len() {
        wedge_positions.extend(0..spine_vertices);
    }
    let wedge = |p: usize, v: u32| {
        if v < spine_vertices && p > 0 {
            n + (p as u32 - 1) * spine_vertices + v
        } else {
            v
        }
    };
    let corners: Vec<[u32; 3]> = m
        .triangles()
        .iter()
        .enumerate()
        .map(|(f, t)| t.map(|v| wedge(f / per_page, v)))
        .collect();
    let normals: Vec<Vec3> = wedge_positions
        .iter()
        .enumerate()
        .map(|(w, &v)| {
            let q = m.positions()[v as usize].as_dvec3();
            let page = if (w as u32) < n {
                if v < spine_vertices {
                    0
                } else {
                    ((v - spine_vertices) as usize) / ((SPINE + 1) * ROWS)
                }
            } else {
                1 + (w - n as usize) / spine_vertices as usize
            };
            page_normal(page, q.y.atan2(q.x)).normalize().as_vec3()
        })
        .collect();
    let mut parts = m.into_parts();
    parts.wedge_positions = wedge_positions;
    parts.corners = corners;
    parts.attributes.normals = Some(normals);
    Mesh::from_parts(parts).unwrap()
}

#[test]
fn each_page_keeps_its_own_normals_along_the_spine() {
    let m = book_with_normals();
    for engine in ENGINES {
        let ratio = 0.05;
        let target = curvlod_decimate::target_triangles(Target::Ratio(ratio), m.triangle_count());
        let out = run(&m, &options(engine, ratio, Stage::AUTO.to_vec()));
        let r = &out.report;
        assert!(
            (target..=target + 2).contains(&r.triangles),
            "{engine:?} {r:?}"
        );
        assert!(r.relaxed.is_empty(), "{engine:?} {r:?}");
        // The record gives back the run's normals bit for bit.
        assert_eq!(
            out.record.replay(&m, r.triangles).unwrap(),
            out.mesh,
            "{engine:?}"
        );
        // No page's wedge went to another page: the three corners of every triangle carry
        // the normals of one page (each corner's normal is nearest to that page's normal at
        // the corner), and the triangle does not face away from them.
        let normals = out.mesh.attributes().normals.as_ref().unwrap();
        let positions = out.mesh.positions();
        let wedge_positions = out.mesh.wedge_positions();
        for f in 0..out.mesh.triangle_count() {
            let pages = out.mesh.corners()[f].map(|w| {
                let n = normals[w as usize].as_dvec3().normalize();
                let q = positions[wedge_positions[w as usize] as usize];
                let t = (q.y as f64).atan2(q.x as f64);
                let fit = |p: usize| n.dot(page_normal(p, t).normalize());
                let p = (0..PAGES.len())
                    .max_by(|&x, &y| fit(x).total_cmp(&fit(y)))
                    .unwrap();
                assert!(fit(p) > 0.9, "{engine:?}: a normal {n} of no page");
                (p, n)
            });
            assert!(
                pages[1].0 == pages[0].0 && pages[2].0 == pages[0].0,
                "{engine:?}: triangle {f} mixes the pages' normals {pages:?}"
            );
            let face = out.mesh.face_cross(f).normalize();
            for (_, n) in pages {
                assert!(face.dot(n) > 0.0, "{engine:?}: triangle {f} turned");
            }
        }
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]

    /// Dirty soups (many edges of three or more triangles) through every stage: no panic, no
    /// edge of more triangles than before, and the record replays the output exactly.
    #[test]
    fn dirty_soups_through_every_stage_stay_valid(
        points in proptest::collection::vec((0u8..5, 0u8..5, 0u8..3), 3..30),
        faces in proptest::collection::vec((0usize..30, 0usize..30, 0usize..30), 1..150),
        ratio in 0.0f32..1.0,
        passes in proptest::bool::ANY,
    ) {
        let positions: Vec<Vec3> = points
            .iter()
            .map(|&(x, y, z)| Vec3::new(x as f32, y as f32, z as f32 * 0.5))
            .collect();
        let n = positions.len();
        let triangles: Vec<[u32; 3]> = faces
            .iter()
            .map(|&(a, b, c)| [(a % n) as u32, (b % n) as u32, (c % n) as u32])
            .collect();
        let m = Mesh::from_triangles(positions, triangles).unwrap();
        let engine = if passes { Engine::Passes } else { Engine::Greedy };
        let out = run(&m, &options(engine, ratio, Stage::ALL.to_vec()));
        let most = |m: &Mesh| {
            let mut edges = std::collections::BTreeMap::new();
            for t in m.triangles() {
                for k in 0..3 {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    if a != b {
                        *edges.entry((a.min(b), a.max(b))).or_insert(0usize) += 1;
                    }
                }
            }
            edges.values().copied().max().unwrap_or(0)
        };
        proptest::prop_assert!(out.report.triangles <= m.triangle_count());
        proptest::prop_assert!(most(&out.mesh) <= most(&m), "{} > {}", most(&out.mesh), most(&m));
        proptest::prop_assert_eq!(out.record.replay(&m, out.report.triangles).unwrap(), out.mesh);
    }

    /// The book shaken (every position moved by up to `shake`) and with some triangles taken
    /// out (so that some spine vertices are curve ends or junctions of sheets of other
    /// shapes), to targets below the 48 triangles the rules before the stage stop at: no edge
    /// gets more triangles than before, no sheet is pinched into an edge of four, and the
    /// record replays the output.
    #[test]
    fn shaken_and_holed_books_stay_valid(
        seed in 0u32..100_000,
        shake in 0.0f32..0.03,
        holes in 0u32..8,
        ratio in 0.0f32..0.08,
        passes in proptest::bool::ANY,
    ) {
        let hash = |i: u32| i.wrapping_mul(2654435761) ^ seed.wrapping_mul(40503);
        let b = book();
        let positions: Vec<Vec3> = b
            .positions()
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let h = hash(i as u32);
                let d = |k: u32| ((h >> k) & 0xff) as f32 / 255.0 - 0.5;
                *p + shake * Vec3::new(d(0), d(8), d(16))
            })
            .collect();
        let triangles: Vec<[u32; 3]> = b
            .triangles()
            .iter()
            .enumerate()
            .filter(|(f, _)| hash(*f as u32 + 7) % 64 >= holes)
            .map(|(_, t)| *t)
            .collect();
        let m = Mesh::from_triangles(positions, triangles).unwrap();
        let engine = if passes { Engine::Passes } else { Engine::Greedy };
        let out = run(&m, &options(engine, ratio, Stage::AUTO.to_vec()));
        let most = |m: &Mesh| {
            let mut edges = std::collections::BTreeMap::new();
            for t in m.triangles() {
                for k in 0..3 {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    *edges.entry((a.min(b), a.max(b))).or_insert(0usize) += 1;
                }
            }
            edges.values().copied().max().unwrap_or(0)
        };
        proptest::prop_assert!(most(&out.mesh) <= 3, "{}", most(&out.mesh));
        proptest::prop_assert!(
            out.mesh.topology_report().nonmanifold_edges <= m.topology_report().nonmanifold_edges
        );
        proptest::prop_assert_eq!(out.record.replay(&m, out.report.triangles).unwrap(), out.mesh);
    }
}
