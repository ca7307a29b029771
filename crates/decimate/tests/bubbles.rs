//! `Stage::Bubbles`: closed sheets hanging on non-manifold edges go when they are thinner than
//! the level's error. The shapes are built here: a flat grid with a ribbon of flat tetrahedra
//! zipped along one of its lines (the office chair of ../shared has three such ribbons), the
//! same grid with a closed pillow of zero thickness standing on that line, the grid with caps
//! on some of its triangles (blisters), and a book of pages as in tests/curves.rs
//! (non-manifold, but every page has a border).

use curvlod_decimate::{simplify, Engine, Simplified, SimplifyOptions, Stage, StopReason, Target};
use curvlod_mesh::{Mesh, Vec3};

mod support;
use support::{on_threads, shared_mesh};

const ENGINES: [Engine; 2] = [Engine::Greedy, Engine::Passes];

/// Quads per side of the grid (the unit square in z = 0).
const GRID: usize = 16;
/// The grid row the ribbon and the pillow stand on, and the columns they span.
const ROW: usize = GRID / 2;
const FROM: usize = 2;
const TO: usize = 14;

/// The unit grid: its positions and triangles; vertex `(i, j)` is `j * (GRID + 1) + i`.
fn grid() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let n = GRID + 1;
    let at = |i: usize, j: usize| (j * n + i) as u32;
    let mut positions = Vec::new();
    for j in 0..n {
        for i in 0..n {
            positions.push(Vec3::new(
                i as f32 / GRID as f32,
                j as f32 / GRID as f32,
                0.0,
            ));
        }
    }
    let mut triangles = Vec::new();
    for j in 0..GRID {
        for i in 0..GRID {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    (positions, triangles)
}

/// The grid's vertex on the ribbon's row at column `i`.
fn spine(i: usize) -> u32 {
    (ROW * (GRID + 1) + i) as u32
}

/// The grid with a ribbon of `width` standing on row `ROW` from column `FROM` to `TO`: a chain
/// of flat closed tetrahedra `(s_k, s_k+1, p_k+1, p_k)`, each with its four faces, `p_k` the
/// point `width` above the spine's `s_k`. Each spine edge has four triangles (two of the grid,
/// two of its tetrahedron), each rung `s_k p_k` between two tetrahedra four too.
fn ribbon(width: f32) -> Mesh {
    let (mut positions, mut triangles) = grid();
    let top: Vec<u32> = (FROM..=TO)
        .map(|i| {
            let s = positions[spine(i) as usize];
            positions.push(s + Vec3::new(0.0, 0.0, width));
            positions.len() as u32 - 1
        })
        .collect();
    for k in 0..TO - FROM {
        let (a, b) = (spine(FROM + k), spine(FROM + k + 1));
        let (c, d) = (top[k + 1], top[k]);
        triangles.extend([[a, c, b], [a, b, d], [a, d, c], [b, c, d]]);
    }
    Mesh::from_triangles(positions, triangles).unwrap()
}

/// The grid with a closed pillow of zero thickness and `height` standing on row `ROW` from
/// column `FROM` to `TO`: a front and a back sheet of `(TO − FROM) × rows` quads over the same
/// rectangle of the plane y = const, sharing its rim (the bottom of the rim is the grid's row),
/// each with its own interior vertices.
fn pillow(height: f32, rows: usize) -> Mesh {
    let (mut positions, mut triangles) = grid();
    let cols = TO - FROM;
    let mut rim = std::collections::HashMap::new();
    let mut sheets = [Vec::new(), Vec::new()];
    for (side, sheet) in sheets.iter_mut().enumerate() {
        for r in 0..=rows {
            for c in 0..=cols {
                let on_rim = r == 0 || r == rows || c == 0 || c == cols;
                let v = if r == 0 {
                    spine(FROM + c)
                } else if on_rim && side == 1 {
                    rim[&(r, c)]
                } else {
                    let base = positions[spine(FROM + c) as usize];
                    positions.push(base + Vec3::new(0.0, 0.0, height * r as f32 / rows as f32));
                    positions.len() as u32 - 1
                };
                if on_rim {
                    rim.insert((r, c), v);
                }
                sheet.push(v);
            }
        }
    }
    let at = |r: usize, c: usize| r * (cols + 1) + c;
    for (side, sheet) in sheets.iter().enumerate() {
        for r in 0..rows {
            for c in 0..cols {
                let (a, b) = (sheet[at(r, c)], sheet[at(r, c + 1)]);
                let (d, e) = (sheet[at(r + 1, c + 1)], sheet[at(r + 1, c)]);
                if side == 0 {
                    triangles.extend([[a, b, d], [a, d, e]]);
                } else {
                    triangles.extend([[a, d, b], [a, e, d]]);
                }
            }
        }
    }
    Mesh::from_triangles(positions, triangles).unwrap()
}

/// Every triangle of `m` again with the opposite winding (a double-sided mesh).
fn double_sided(m: &Mesh) -> Mesh {
    let mut triangles = m.triangles().to_vec();
    triangles.extend(m.triangles().iter().map(|t| [t[0], t[2], t[1]]));
    Mesh::from_triangles(m.positions().to_vec(), triangles).unwrap()
}

fn options(engine: Engine, ratio: f32, max_error: f32, ladder: Vec<Stage>) -> SimplifyOptions {
    SimplifyOptions::default()
        .with_engine(engine)
        .with_target(Target::Ratio(ratio))
        .with_max_error(Some(max_error))
        .with_ladder(ladder)
}

/// The default ladder without `Stage::Bubbles`.
fn without_bubbles() -> Vec<Stage> {
    Stage::AUTO
        .iter()
        .copied()
        .filter(|&s| s != Stage::Bubbles)
        .collect()
}

fn run(m: &Mesh, o: &SimplifyOptions) -> Simplified {
    simplify(m, o).unwrap()
}

/// Every level the record holds, replayed in one pass and one by one, against the counts the
/// record gives; the last one against the run's output.
fn replays_every_level(m: &Mesh, out: &Simplified) {
    let mut targets: Vec<usize> = out
        .record
        .collapses()
        .iter()
        .map(|c| c.triangles_after as usize)
        .collect();
    targets.dedup();
    let levels = out.record.levels(m, &targets).unwrap();
    for (level, &t) in levels.iter().zip(&targets) {
        assert_eq!(level.triangle_count(), t);
        assert_eq!(level, &out.record.replay(m, t).unwrap());
        assert_eq!(out.record.input_faces(m, t).len(), t);
    }
    assert_eq!(levels.last(), Some(&out.mesh));
}

#[test]
fn the_default_ladder_removes_bubbles_last_but_for_cutting_handles() {
    // After every stage that keeps the topology, so that every level they reach stays theirs;
    // only the cutting of handles, which changes the genus, comes later.
    let n = Stage::AUTO.len();
    assert_eq!(Stage::AUTO[n - 2], Stage::Bubbles);
    assert_eq!(Stage::AUTO[n - 1], Stage::Handles);
    assert!(Stage::ALL.contains(&Stage::Bubbles));
    assert_eq!(Stage::Bubbles.name(), "bubbles");
}

#[test]
fn a_thin_ribbon_of_flat_tetrahedra_goes_and_the_grid_reaches_its_target() {
    let m = ribbon(0.02);
    let tetrahedra = TO - FROM;
    for engine in ENGINES {
        let ratio = 0.02;
        let target = curvlod_decimate::target_triangles(Target::Ratio(ratio), m.triangle_count());
        // Without the stage every vertex on the ribbon is pinned: the ribbon's triangles
        // and the grid's around it stay.
        let old = run(&m, &options(engine, ratio, 0.05, without_bubbles()));
        assert!(
            old.report.triangles >= 4 * tetrahedra + 2 * (TO - FROM),
            "{engine:?} {:?}",
            old.report
        );
        assert_ne!(old.report.stop, StopReason::TargetReached);
        let new = run(&m, &options(engine, ratio, 0.05, Stage::AUTO.to_vec()));
        let r = &new.report;
        // On it, or one above it: most collapses remove two triangles.
        assert!(
            (target..=target + 1).contains(&r.triangles),
            "{engine:?} {r:?}"
        );
        assert_eq!(
            (r.bubbles.sheets, r.bubbles.triangles),
            (tetrahedra, 4 * tetrahedra),
            "{engine:?} {r:?}"
        );
        assert!(r.relaxed.iter().any(|x| x.stage == Stage::Bubbles), "{r:?}");
        // Its width, as a fraction of the bounding box's diagonal (√2 and a little).
        assert!(r.max_error <= 0.05, "{r:?}");
        let t = new.mesh.topology_report();
        assert_eq!(
            (
                t.nonmanifold_edges,
                t.nonmanifold_vertices,
                t.misoriented_edges
            ),
            (0, 0, 0),
            "{engine:?} {t:?}"
        );
        assert!(new.mesh.positions().iter().all(|p| p.z.abs() < 1e-6));
        // One entry per ribbon (the tetrahedra share rungs: they go together), which drops
        // every ribbon triangle of the input from there on.
        let entries: Vec<usize> = (0..new.record.collapses().len())
            .filter(|&i| new.record.collapses()[i].bubble)
            .collect();
        assert_eq!(entries.len(), 1, "{engine:?}");
        let gone: Vec<usize> = new.record.removed_faces(entries[0]).collect();
        let ribbon_faces: Vec<usize> = (2 * GRID * GRID..m.triangle_count()).collect();
        assert_eq!(gone, ribbon_faces);
        let after = new.record.collapses()[entries[0]].triangles_after as usize;
        assert!(new
            .record
            .input_faces(&m, after)
            .iter()
            .all(|&f| f < 2 * GRID * GRID));
        replays_every_level(&m, &new);
    }
}

#[test]
fn a_ribbon_wider_than_the_error_bound_stays() {
    let m = ribbon(0.02);
    for engine in ENGINES {
        // The ribbon is 0.02 / √2 ≈ 0.014 of the diagonal wide.
        let with = run(&m, &options(engine, 0.02, 0.005, Stage::AUTO.to_vec()));
        let without = run(&m, &options(engine, 0.02, 0.005, without_bubbles()));
        assert_eq!(with.report.bubbles.sheets, 0, "{:?}", with.report);
        assert_eq!(with.mesh, without.mesh, "{engine:?}");
    }
}

#[test]
fn a_double_sided_ribbon_goes_with_its_back_sides() {
    let m = double_sided(&ribbon(0.02));
    let tetrahedra = TO - FROM;
    for engine in ENGINES {
        let ratio = 0.02;
        let target = curvlod_decimate::target_triangles(Target::Ratio(ratio), m.triangle_count());
        let out = run(&m, &options(engine, ratio, 0.05, Stage::AUTO.to_vec()));
        let r = &out.report;
        // A collapse removes two or four triangles of the output (each with its back side).
        assert!(
            (target..=target + 4).contains(&r.triangles),
            "{engine:?} {r:?}"
        );
        assert_eq!(
            (r.bubbles.sheets, r.bubbles.triangles),
            (tetrahedra, 8 * tetrahedra),
            "{engine:?} {r:?}"
        );
        replays_every_level(&m, &out);
    }
}

#[test]
fn a_large_flat_closed_pillow_stays_and_a_thin_one_goes() {
    for engine in ENGINES {
        // As high as half the grid: removing it would move the surface by 0.35 diagonals.
        let tall = pillow(0.5, 4);
        let with = run(&tall, &options(engine, 0.02, 0.05, Stage::AUTO.to_vec()));
        let without = run(&tall, &options(engine, 0.02, 0.05, without_bubbles()));
        assert_eq!(with.report.bubbles.sheets, 0, "{:?}", with.report);
        assert_eq!(with.mesh, without.mesh, "{engine:?}");
        assert!(with.mesh.topology_report().nonmanifold_edges > 0);
        let alone = run(&tall, &options(engine, 0.02, 0.05, vec![Stage::Bubbles]));
        let strict = run(&tall, &options(engine, 0.02, 0.05, Vec::new()));
        assert_eq!(alone.report.bubbles.sheets, 0, "{:?}", alone.report);
        assert_eq!(alone.mesh, strict.mesh, "{engine:?}");
        // The same pillow 0.01 high goes. Its foot is a non-manifold curve, along which the
        // strict rules shrink it first, folding its front and back onto an edge they share:
        // what is left of it comes to the stage as a few sheets (front, back, the
        // double-sided triangle between them), of more triangles than the run has left above
        // its target, so that the run starts again from higher up for them to go.
        let low = pillow(0.01, 4);
        let out = run(&low, &options(engine, 0.02, 0.05, vec![Stage::Bubbles]));
        let r = &out.report;
        assert!(r.bubbles.sheets >= 1, "{engine:?} {r:?}");
        assert_eq!(r.triangles, r.target_triangles, "{engine:?} {r:?}");
        assert!(r.bubbles.triangles > 0, "{engine:?} {r:?}");
        assert_eq!(out.mesh.topology_report().nonmanifold_edges, 0);
        assert!(out.mesh.positions().iter().all(|p| p.z.abs() < 1e-6));
        replays_every_level(&low, &out);
    }
}

/// The grid with a cap of `height` over each of 9 of its triangles, away from its border and
/// from each other: three triangles from the triangle's edges up to a point above its centroid
/// (a blister). Each edge of a capped triangle has three triangles: two of the grid, one of
/// its cap.
fn capped(height: f32) -> (Mesh, usize) {
    let (mut positions, mut triangles) = grid();
    let mut caps = 0;
    for j in (3..GRID - 2).step_by(5) {
        for i in (3..GRID - 2).step_by(5) {
            let [a, b, c] = triangles[2 * (j * GRID + i)];
            let centroid =
                (positions[a as usize] + positions[b as usize] + positions[c as usize]) / 3.0;
            positions.push(centroid + Vec3::new(0.0, 0.0, height));
            let apex = positions.len() as u32 - 1;
            triangles.extend([[a, b, apex], [b, c, apex], [c, a, apex]]);
            caps += 1;
        }
    }
    (Mesh::from_triangles(positions, triangles).unwrap(), caps)
}

#[test]
fn thin_caps_on_a_grid_go_and_tall_ones_stay() {
    for engine in ENGINES {
        let (low, caps) = capped(0.01);
        assert_eq!(caps, 9);
        assert_eq!(low.topology_report().nonmanifold_edges, 3 * caps);
        let out = run(&low, &options(engine, 0.02, 0.05, Stage::AUTO.to_vec()));
        let r = &out.report;
        assert_eq!(
            (r.bubbles.sheets, r.bubbles.triangles),
            (caps, 3 * caps),
            "{engine:?} {r:?}"
        );
        let t = out.mesh.topology_report();
        assert_eq!(
            (
                t.nonmanifold_edges,
                t.nonmanifold_vertices,
                t.boundary_loops
            ),
            (0, 0, 1),
            "{engine:?} {t:?}"
        );
        // The stages before may have left a vertex of the grid where an apex was (the caps'
        // vertices are pinned, others collapse onto them); none is higher.
        let highest = out.mesh.positions().iter().map(|p| p.z).fold(0.0, f32::max);
        assert!(highest <= 0.01 + 1e-6, "{engine:?} {highest}");
        replays_every_level(&low, &out);
        // The stage alone reaches the target (in the default ladder the curves stage before
        // it gives the capped triangles' edges the constraint planes of curves, and under the
        // bound of 0.05 the grid stops a few triangles short).
        let alone = run(&low, &options(engine, 0.02, 0.05, vec![Stage::Bubbles]));
        let r = &alone.report;
        assert_eq!(r.bubbles.sheets, caps, "{engine:?} {r:?}");
        assert!(
            (r.target_triangles..=r.target_triangles + 1).contains(&r.triangles),
            "{engine:?} {r:?}"
        );
        assert_eq!(alone.mesh.topology_report().nonmanifold_edges, 0);
        replays_every_level(&low, &alone);
        // A third of the grid high: each would move the surface by 0.2 diagonals.
        let (tall, _) = capped(0.3);
        let with = run(&tall, &options(engine, 0.02, 0.05, Stage::AUTO.to_vec()));
        let without = run(&tall, &options(engine, 0.02, 0.05, without_bubbles()));
        assert_eq!(with.report.bubbles.sheets, 0, "{:?}", with.report);
        assert_eq!(with.mesh, without.mesh, "{engine:?}");
    }
}

#[test]
fn bubbles_come_out_the_same_on_one_thread_and_on_four() {
    for m in [
        ribbon(0.02),
        double_sided(&ribbon(0.02)),
        pillow(0.01, 4),
        capped(0.01).0,
    ] {
        for engine in ENGINES {
            for ratio in [0.1, 0.02] {
                let o = options(engine, ratio, 0.05, Stage::AUTO.to_vec());
                let one = on_threads(1, || run(&m, &o));
                let four = on_threads(4, || run(&m, &o));
                assert_eq!(one, four, "{engine:?} {ratio}");
            }
        }
    }
}

/// Three pages meeting along a straight spine (tests/curves.rs has them along an arc): every
/// spine edge has three triangles, every page a border.
fn book() -> Mesh {
    let (spine, rows) = (12usize, 5usize);
    let mut positions: Vec<Vec3> = (0..=spine)
        .map(|i| Vec3::new(i as f32 / spine as f32, 0.0, 0.0))
        .collect();
    let mut triangles = Vec::new();
    for p in 0..3 {
        let angle = p as f32 * 2.0 * std::f32::consts::PI / 3.0;
        let away = Vec3::new(0.0, angle.cos(), angle.sin());
        let first = positions.len() as u32;
        for i in 0..=spine {
            for j in 1..=rows {
                positions.push(positions[i] + away * (0.5 * j as f32 / rows as f32));
            }
        }
        let at = |i: usize, j: usize| {
            if j == 0 {
                i as u32
            } else {
                first + (i * rows + j - 1) as u32
            }
        };
        for i in 0..spine {
            for j in 0..rows {
                let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
                triangles.extend([[a, b, c], [a, c, d]]);
            }
        }
    }
    Mesh::from_triangles(positions, triangles).unwrap()
}

#[test]
fn a_book_of_pages_is_not_a_bubble() {
    let m = book();
    for engine in ENGINES {
        for ratio in [0.1, 0.02] {
            let with = run(&m, &options(engine, ratio, 0.05, Stage::AUTO.to_vec()));
            let without = run(&m, &options(engine, ratio, 0.05, without_bubbles()));
            assert_eq!(with.report.bubbles.sheets, 0);
            assert_eq!(with.mesh, without.mesh, "{engine:?} {ratio}");
            assert_eq!(with.record, without.record, "{engine:?} {ratio}");
        }
    }
}

#[test]
fn the_office_chair_reaches_its_lod_targets() {
    let Some(m) = shared_mesh("meshlab/sample/office_chair.obj") else {
        return;
    };
    for engine in ENGINES {
        let o = SimplifyOptions::default()
            .with_engine(engine)
            .with_target(Target::Ratio(0.02))
            .with_seams(curvlod_decimate::Seams::Auto);
        let out = run(&m, &o);
        let r = &out.report;
        // On it, or one above (within 1 %, as tools/reach.py counts a level reached).
        assert!(
            (r.target_triangles..=r.target_triangles + 1).contains(&r.triangles),
            "{engine:?} {r:?}"
        );
        assert!(r.bubbles.sheets > 0, "{r:?}");
        assert_eq!(out.record.replay(&m, r.triangles).unwrap(), out.mesh);
    }
}

/// [`capped`]`(0.01)` with normals: one wedge per position (facing up), except that each
/// capped triangle and its three neighbours across its edges have their own wedges at the
/// capped triangle's corners, tilted each its own way. Every corner of a capped triangle is
/// then where four normal seams meet (a seam junction, which only permissive seams move) and
/// on its cap's edges (non-manifold), so that no vertex could cross a seam before the caps
/// went.
fn capped_with_seams() -> (Mesh, usize) {
    let (m, caps) = capped(0.01);
    let grid_triangles = 2 * GRID * GRID;
    let n = m.vertex_count() as u32;
    let mut wedge_positions: Vec<u32> = (0..n).collect();
    let mut normals: Vec<Vec3> = vec![Vec3::Z; n as usize];
    let mut corners: Vec<[u32; 3]> = m.triangles().to_vec();
    let mut own_wedges = |f: usize, at: &[u32], tilt: f32, corners: &mut Vec<[u32; 3]>| {
        let t = m.triangles()[f];
        for k in 0..3 {
            if at.contains(&t[k]) {
                corners[f][k] = wedge_positions.len() as u32;
                wedge_positions.push(t[k]);
                normals.push(Vec3::new(tilt, 0.5 * tilt, 1.0).normalize());
            }
        }
    };
    // The capped triangles, as `capped` picks them.
    let capped: Vec<usize> = (3..GRID - 2)
        .step_by(5)
        .flat_map(|j| (3..GRID - 2).step_by(5).map(move |i| 2 * (j * GRID + i)))
        .collect();
    assert_eq!(capped.len(), caps);
    for &capped in &capped {
        let t = m.triangles()[capped];
        own_wedges(capped, &t, 0.1, &mut corners);
        for (k, tilt) in [(0, 0.2), (1, 0.3), (2, 0.4)] {
            let edge = [t[k], t[(k + 1) % 3]];
            let across = (0..grid_triangles)
                .find(|&f| f != capped && edge.iter().all(|v| m.triangles()[f].contains(v)))
                .unwrap();
            own_wedges(across, &edge, tilt, &mut corners);
        }
    }
    let mut parts = m.into_parts();
    parts.wedge_positions = wedge_positions;
    parts.corners = corners;
    parts.attributes.normals = Some(normals);
    (Mesh::from_parts(parts).unwrap(), caps)
}

#[test]
fn a_stage_with_nothing_to_relax_at_its_turn_gets_another_once_bubbles_go() {
    let (m, caps) = capped_with_seams();
    for engine in ENGINES {
        let ratio = 0.02;
        // Under a bound of 0.05, as the caps' own tests: their width (0.01) is within it.
        let o = options(engine, ratio, 0.05, Stage::AUTO.to_vec());
        let out = run(&m, &o);
        let r = &out.report;
        assert_eq!(r.bubbles.sheets, caps, "{engine:?} {r:?}");
        let at = |s: Stage| r.relaxed.iter().position(|x| x.stage == s);
        // Permissive seams come first in the ladder, but with every seam vertex on a cap's
        // edges there was nothing to relax then: they come after the caps went.
        let (seams, bubbles) = (at(Stage::Seams), at(Stage::Bubbles));
        assert!(
            seams.is_some() && bubbles.is_some() && seams > bubbles,
            "{engine:?} {r:?}"
        );
        assert!(
            r.triangles <= r.relaxed[seams.unwrap()].from_triangles - 2,
            "{engine:?} {r:?}"
        );
        assert_eq!(out.mesh.topology_report().nonmanifold_edges, 0);
        replays_every_level(&m, &out);
        let one = on_threads(1, || run(&m, &o));
        let four = on_threads(4, || run(&m, &o));
        assert_eq!(one.mesh, four.mesh, "{engine:?}");
    }
}
