//! End-to-end properties of `simplify` on shapes generated in code.

use curvlod_decimate::{
    most_important, rank_normalized, simplify, Blocker, Engine, Guidance, GuidanceForm, Seams,
    SimplifyOptions, StopReason, Target,
};
use curvlod_mesh::{shapes, Mesh, MeshBuilder, Vec2, Vec3};
use proptest::prelude::*;

mod support;
use support::{each_engine, on_threads, shared_mesh, uv_unfolded, ENGINE};

/// The default options, with the engine of [`each_engine`].
fn defaults() -> SimplifyOptions {
    SimplifyOptions::default().with_engine(ENGINE.get())
}

fn to(n: usize) -> SimplifyOptions {
    defaults().with_target(Target::Triangles(n))
}

fn is_manifold(m: &Mesh) -> bool {
    let r = m.topology_report();
    r.nonmanifold_edges == 0 && r.nonmanifold_vertices == 0 && r.misoriented_edges == 0
}

/// Every face of a star-shaped closed mesh around the origin faces away from it.
fn faces_point_outward(m: &Mesh) -> bool {
    (0..m.triangle_count()).all(|t| {
        let [a, b, c] = m.triangle_positions(t);
        m.face_cross(t).dot(((a + b + c) / 3.0).as_dvec3()) > 0.0
    })
}

/// A sphere with a little radial noise, so that no two collapse costs tie.
fn bumpy_sphere(subdivisions: u32, seed: u32) -> Mesh {
    let s = shapes::icosphere(1.0, subdivisions);
    let positions = s
        .positions()
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            let h = (i as u32)
                .wrapping_mul(2654435761)
                .wrapping_add(seed.wrapping_mul(40503));
            p * (1.0 + 0.02 * ((h >> 8) as f32 / (1u32 << 24) as f32 - 0.5))
        })
        .collect();
    Mesh::from_triangles(positions, s.triangles().to_vec()).unwrap()
}

#[test]
fn a_closed_sphere_reaches_the_target_exactly_and_stays_a_closed_genus_0_manifold() {
    each_engine(|| {
        let m = bumpy_sphere(4, 1);
        let out = simplify(&m, &to(500)).unwrap();
        assert_eq!(out.report.triangles, 500);
        assert_eq!(out.report.stop, StopReason::TargetReached);
        let r = out.mesh.topology_report();
        assert!(r.watertight && r.genus == Some(0), "{r:?}");
        assert!(faces_point_outward(&out.mesh));
        assert!(out.report.max_error > 0.0 && out.report.max_error < 0.05);
    });
}

#[test]
fn a_torus_keeps_its_genus() {
    each_engine(|| {
        let m = shapes::torus(1.0, 0.3, 48, 24);
        let out = simplify(&m, &to(120)).unwrap();
        let r = out.mesh.topology_report();
        assert!(r.watertight, "{r:?}");
        assert_eq!(r.genus, Some(1));
        assert_eq!(out.report.triangles, 120);
    });
}

#[test]
fn an_odd_target_on_a_closed_mesh_stops_one_above_and_says_why() {
    each_engine(|| {
        let m = bumpy_sphere(3, 2);
        let out = simplify(&m, &to(301)).unwrap();
        assert_eq!(out.report.triangles, 302);
        assert_eq!(out.report.stop, StopReason::WouldOvershoot);
    });
}

#[test]
fn a_flat_grid_decimates_to_two_triangles_on_its_plane() {
    each_engine(|| {
        let m = shapes::grid(12, 9);
        let out = simplify(&m, &to(2)).unwrap();
        assert_eq!(out.report.triangles, 2);
        let mut corners: Vec<[u32; 3]> = out
            .mesh
            .positions()
            .iter()
            .map(|p| p.to_array().map(f32::to_bits))
            .collect();
        corners.sort_unstable();
        let mut expected: Vec<[u32; 3]> = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]
            .iter()
            .map(|&[x, y]| [x, y, 0f32].map(f32::to_bits))
            .collect();
        expected.sort_unstable();
        assert_eq!(corners, expected);
        // Zero up to rounding: the corners above are exact, and the reported error (a quadric
        // evaluated as pᵀAp + 2bᵀp + c, which cancels to ~1e-8 of the diagonal) is below the
        // resolution of f32 coordinates.
        assert!(out.report.max_error < f32::EPSILON as f64);
    });
}

#[test]
fn an_intermediate_flat_level_never_leaves_the_plane_or_flips() {
    each_engine(|| {
        let m = shapes::grid(20, 20);
        let out = simplify(&m, &to(60)).unwrap();
        assert_eq!(out.report.triangles, 60);
        assert!(out.mesh.positions().iter().all(|p| p.z == 0.0));
        assert!((0..60).all(|t| out.mesh.face_cross(t).z > 0.0));
        assert!((out.mesh.area() - 1.0).abs() < 1e-6, "the outline moved");
    });
}

/// A grid with a few squares cut out: an outer border and holes.
fn grid_with_holes() -> Mesh {
    let g = shapes::grid(24, 24);
    let keep: Vec<[u32; 3]> = g
        .triangles()
        .iter()
        .enumerate()
        .filter(|(t, _)| {
            let (i, j) = ((t / 2) % 24, (t / 2) / 24);
            let first = (5..8).contains(&i) && (5..8).contains(&j);
            let second = (15..17).contains(&i) && (12..19).contains(&j);
            !(first || second)
        })
        .map(|(_, &t)| t)
        .collect();
    // A gentle bump so that interior collapses have a cost.
    let positions = g
        .positions()
        .iter()
        .map(|p| Vec3::new(p.x, p.y, 0.1 * (3.0 * p.x).sin() * (2.0 * p.y).cos()))
        .collect();
    Mesh::from_triangles(positions, keep).unwrap()
}

#[test]
fn lock_border_keeps_every_boundary_vertex() {
    each_engine(|| {
        let m = grid_with_holes();
        let before = m.topology();
        let boundary: Vec<Vec3> = before
            .edges
            .iter()
            .filter(|e| e.faces.len() == 1)
            .flat_map(|e| e.v)
            .map(|v| m.positions()[v as usize])
            .collect();
        let out = simplify(&m, &to(150).with_lock_border(true)).unwrap();
        for p in &boundary {
            assert!(
                out.mesh.positions().contains(p),
                "boundary vertex {p} is gone"
            );
        }
        assert!(out.report.triangles < m.triangle_count() / 2);
        assert!(is_manifold(&out.mesh));
    });
}

#[test]
fn holes_stay_open_without_locking() {
    each_engine(|| {
        let m = grid_with_holes();
        let loops = m.topology_report().boundary_loops;
        let out = simplify(&m, &to(100)).unwrap();
        let r = out.mesh.topology_report();
        assert_eq!(r.boundary_loops, loops);
        assert!(is_manifold(&out.mesh));
        assert_eq!(out.report.triangles, 100);
    });
}

/// A cube whose six faces are separate UV charts (chart `i` has u in `[i, i + 1]`): every cube
/// edge is a seam, positions are welded.
fn cube_with_uv_seams(n: usize) -> Mesh {
    let mut b = MeshBuilder::new();
    let mut uvs = Vec::new();
    let frames = [
        (Vec3::X, Vec3::Y, Vec3::Z),
        (Vec3::NEG_X, Vec3::Z, Vec3::Y),
        (Vec3::Y, Vec3::Z, Vec3::X),
        (Vec3::NEG_Y, Vec3::X, Vec3::Z),
        (Vec3::Z, Vec3::X, Vec3::Y),
        (Vec3::NEG_Z, Vec3::Y, Vec3::X),
    ];
    for (chart, (normal, u, v)) in frames.into_iter().enumerate() {
        let base = b.vertex_count() as u32;
        for j in 0..=n {
            for i in 0..=n {
                let (s, t) = (i as f32 / n as f32, j as f32 / n as f32);
                b.add_vertex(normal * 0.5 + u * (s - 0.5) + v * (t - 0.5));
                uvs.push(Vec2::new(chart as f32 + 0.05 + 0.9 * s, 0.05 + 0.9 * t));
            }
        }
        let id = |i: usize, j: usize| base + (j * (n + 1) + i) as u32;
        for j in 0..n {
            for i in 0..n {
                b.add_triangle([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                b.add_triangle([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
    }
    b.add_uv_set(uvs);
    b.build().unwrap()
}

#[test]
fn uv_seams_stay_seams_and_charts_do_not_mix() {
    each_engine(|| {
        let m = cube_with_uv_seams(6);
        assert!(m.topology_report().watertight);
        let out = simplify(&m, &to(12)).unwrap();
        let o = &out.mesh;
        assert!(o.topology_report().watertight);
        assert_eq!(out.report.triangles, 12, "{:?}", out.report);
        let uv = &o.attributes().uvs[0];
        for c in o.corners() {
            let charts = c.map(|w| uv[w as usize].x.floor() as i32);
            assert!(
                charts[0] == charts[1] && charts[1] == charts[2],
                "{charts:?}"
            );
        }
        // Each chart keeps its square: every wedge still sits on its chart's UV frame.
        for (w, &p) in o.wedge_positions().iter().enumerate() {
            let p = o.positions()[p as usize];
            assert!(p.abs().max_element() > 0.499, "{p} left the cube's surface");
            assert!((0.04..=0.96).contains(&uv[w].y), "{}", uv[w]);
        }
        // 8 corners, each with three wedges (three charts).
        assert_eq!(o.vertex_count(), 8);
        assert_eq!(o.wedge_count(), 24);
    });
}

#[test]
fn without_attributes_the_cube_collapses_across_its_charts() {
    each_engine(|| {
        let m = cube_with_uv_seams(6);
        let out = simplify(&m, &to(12).with_attributes(false)).unwrap();
        assert!(out.mesh.attributes().is_empty());
        assert_eq!(out.mesh.triangle_count(), 12);
    });
}

#[test]
fn normals_follow_the_surface() {
    each_engine(|| {
        let s = bumpy_sphere(4, 3);
        let mut b = MeshBuilder::new();
        b.add_vertices(s.positions());
        b.set_normals(s.vertex_normals());
        for &t in s.triangles() {
            b.add_triangle(t);
        }
        let m = b.build().unwrap();
        let out = simplify(&m, &to(400)).unwrap();
        let o = &out.mesh;
        let normals = o.attributes().normals.as_ref().unwrap();
        for (w, &p) in o.wedge_positions().iter().enumerate() {
            let radial = o.positions()[p as usize].normalize();
            assert!(normals[w].dot(radial) > 0.9);
            assert!((normals[w].length() - 1.0).abs() < 1e-5);
        }
    });
}

#[test]
fn the_same_input_gives_the_same_output() {
    each_engine(|| {
        let m = bumpy_sphere(4, 4);
        let a = simplify(&m, &to(700)).unwrap();
        let b = simplify(&m, &to(700)).unwrap();
        assert_eq!(a, b);
    });
}

#[test]
fn zero_curvature_weight_is_plain_qem_exactly_and_a_positive_one_protects_important_vertices() {
    each_engine(|| {
        let m = bumpy_sphere(4, 5);
        let importance: Vec<f32> = m
            .positions()
            .iter()
            .map(|p| if p.z > 0.0 { 1.0 } else { 0.0 })
            .collect();
        let plain = simplify(&m, &to(600)).unwrap();
        let zero = simplify(
            &m,
            &to(600).with_guidance(Some(Guidance::new(0.0, importance.clone()))),
        )
        .unwrap();
        assert_eq!(plain, zero);
        let weighted = simplify(
            &m,
            &to(600).with_guidance(Some(Guidance::new(20.0, importance))),
        )
        .unwrap();
        let upper = |m: &Mesh| m.positions().iter().filter(|p| p.z > 0.0).count();
        assert!(upper(&weighted.mesh) > upper(&plain.mesh) + 50);
    });
}

#[test]
fn an_error_bound_stops_the_run_and_is_respected() {
    each_engine(|| {
        let m = bumpy_sphere(4, 6);
        let out = simplify(&m, &to(0).with_max_error(Some(0.002))).unwrap();
        assert_eq!(out.report.stop, StopReason::ErrorBound);
        assert!(out.report.max_error <= 0.002);
        assert!(out.report.triangles < m.triangle_count() && out.report.triangles > 20);
        assert!(out.record.collapses().iter().all(|c| c.error <= 0.002));
    });
}

#[test]
fn a_tetrahedron_cannot_collapse() {
    each_engine(|| {
        let m = shapes::icosphere(1.0, 0);
        let tet = Mesh::from_triangles(
            vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z],
            vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
        )
        .unwrap();
        let out = simplify(&tet, &to(0)).unwrap();
        assert_eq!(out.report.triangles, 4);
        assert_eq!(out.report.stop, StopReason::NothingCollapsible);
        let ico = simplify(&m, &to(0)).unwrap();
        assert!(ico.mesh.topology_report().watertight);
        assert!(ico.report.triangles >= 4);
    });
}

#[test]
fn a_run_that_stops_short_reports_its_topology_floor() {
    each_engine(|| {
        // A torus and a sphere apart: genus 1 and 0, two components, no holes. No collapse
        // keeping both can go below 14 + 2 triangles, so a target of 3 is out of reach.
        let both =
            shapes::disjoint(&[&shapes::torus(1.0, 0.3, 16, 10), &shapes::icosphere(0.5, 2)]);
        let out = simplify(&both, &to(3)).unwrap();
        assert_ne!(out.report.stop, StopReason::TargetReached);
        let floor = out
            .report
            .topology_floor
            .expect("a missed target has a floor");
        assert_eq!(
            (floor.components, floor.genus, floor.holes, floor.triangles),
            (2, 1, 0, 16)
        );
        assert!(out.report.triangles >= floor.triangles);
        assert_eq!(floor, out.mesh.triangle_floor());
        // A reached target has none.
        let half = simplify(&both, &to(both.triangle_count() / 2)).unwrap();
        assert_eq!(half.report.stop, StopReason::TargetReached);
        assert_eq!(half.report.topology_floor, None);
    });
}

#[test]
fn replaying_the_whole_record_gives_the_output_and_levels_come_from_one_run() {
    each_engine(|| {
        let m = cube_with_uv_seams(8);
        let out = simplify(&m, &to(24)).unwrap();
        assert_eq!(
            out.record.replay(&m, out.report.triangles).unwrap(),
            out.mesh
        );
        let targets = [600, 100, 300];
        let levels = out.record.levels(&m, &targets).unwrap();
        for (level, &t) in levels.iter().zip(&targets) {
            assert!(level.triangle_count() >= t && level.triangle_count() <= t + 1);
            assert!(level.topology_report().watertight);
        }
        let direct = simplify(&m, &to(300)).unwrap();
        assert_eq!(
            levels[2], direct.mesh,
            "a prefix of the run is the run to that target"
        );
    });
}

#[test]
fn a_ratio_target_rounds_to_the_nearest_count() {
    each_engine(|| {
        let m = bumpy_sphere(3, 7);
        let out = simplify(&m, &defaults().with_target(Target::Ratio(0.25))).unwrap();
        assert_eq!(out.report.target_triangles, 320);
        assert_eq!(out.report.triangles, 320);
    });
}

#[test]
fn bad_options_are_errors() {
    each_engine(|| {
        let m = shapes::icosphere(1.0, 1);
        for o in [
            defaults().with_target(Target::Ratio(1.5)),
            // A weight without one importance value per position.
            defaults().with_guidance(Some(Guidance::new(1.0, Vec::new()))),
            defaults().with_locked_vertices(vec![1000]),
            defaults().with_max_error(Some(f32::NAN)),
        ] {
            assert!(simplify(&m, &o).is_err());
        }
    });
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn manifold_in_manifold_out(seed in 0u32..10_000, target in 4usize..1200) {
        let m = bumpy_sphere(3, seed);
        let out = simplify(&m, &to(target)).unwrap();
        let r = out.mesh.topology_report();
        prop_assert!(r.watertight && r.genus == Some(0), "{:?}", r);
        prop_assert!(faces_point_outward(&out.mesh));
        prop_assert!(out.report.triangles >= target.min(m.triangle_count()));
        prop_assert!(out.report.stop == StopReason::TargetReached || out.report.triangles <= target + 1
            || out.report.stop == StopReason::NothingCollapsible);
    }

    #[test]
    fn dirty_soup_never_panics_and_stays_valid(
        points in prop::collection::vec((0u8..6, 0u8..6, 0u8..3), 3..40),
        faces in prop::collection::vec((0usize..40, 0usize..40, 0usize..40), 1..120),
        ratio in 0.0f32..1.0,
    ) {
        let positions: Vec<Vec3> = points.iter().map(|&(x, y, z)| Vec3::new(x as f32, y as f32, z as f32 * 0.5)).collect();
        let n = positions.len();
        let triangles: Vec<[u32; 3]> = faces.iter().map(|&(a, b, c)| [(a % n) as u32, (b % n) as u32, (c % n) as u32]).collect();
        let m = Mesh::from_triangles(positions, triangles).unwrap();
        let before = m.topology_report();
        let out = simplify(&m, &defaults()
.with_target(Target::Ratio(ratio))).unwrap();
        let after = out.mesh.topology_report();
        prop_assert!(out.report.triangles <= m.triangle_count());
        prop_assert!(after.nonmanifold_edges <= before.nonmanifold_edges + before.duplicate_faces);
        prop_assert_eq!(out.record.replay(&m, out.report.triangles).unwrap(), out.mesh);
    }
}

/// A bumpy sphere with per-vertex normals scaled by `length(i)`, as scanners and some
/// exporters write them (the horse's PLY normals run from 0.05 to 13 in length).
fn sphere_with_scaled_normals(length: impl Fn(usize) -> f32) -> Mesh {
    let s = bumpy_sphere(4, 5);
    let mut b = MeshBuilder::new();
    b.add_vertices(s.positions());
    b.set_normals(
        s.vertex_normals()
            .iter()
            .enumerate()
            .map(|(i, &n)| n * length(i))
            .collect(),
    );
    for &t in s.triangles() {
        b.add_triangle(t);
    }
    b.build().unwrap()
}

#[test]
fn the_length_of_input_normals_does_not_change_the_geometric_error() {
    each_engine(|| {
        let unit = simplify(&sphere_with_scaled_normals(|_| 1.0), &to(300)).unwrap();
        let scaled = simplify(
            &sphere_with_scaled_normals(|i| {
                let h = (i as u32).wrapping_mul(2654435761) >> 8;
                0.05 + 13.0 * (h as f32 / (1u32 << 24) as f32)
            }),
            &to(300),
        )
        .unwrap();
        assert!(
            scaled.report.max_error <= 1.1 * unit.report.max_error,
            "unit normals: {}, scaled normals: {}",
            unit.report.max_error,
            scaled.report.max_error
        );
    });
}

/// Both engines give the same output, bit for bit, at 1, 2 and 4 threads (their set-up and
/// costing run on rayon).
#[test]
fn the_output_does_not_depend_on_the_thread_count() {
    let meshes = [bumpy_sphere(5, 9), cube_with_uv_seams(12)];
    for engine in [Engine::Greedy, Engine::Passes] {
        for m in &meshes {
            let options = SimplifyOptions::default()
                .with_target(Target::Ratio(0.05))
                .with_engine(engine);
            let runs: Vec<_> = [1, 2, 4]
                .into_iter()
                .map(|threads| on_threads(threads, || simplify(m, &options).unwrap()))
                .collect();
            assert!(runs[0].report.collapses > 0);
            assert_eq!(runs[0], runs[1], "{engine:?}: 1 and 2 threads");
            assert_eq!(runs[0], runs[2], "{engine:?}: 1 and 4 threads");
        }
    }
}

/// The passes engine stays close to the greedy one: on a bumpy sphere at 5 %, its largest
/// collapse error is within 1.5 times the greedy engine's.
#[test]
fn the_passes_engine_stays_close_to_the_greedy_order() {
    let m = bumpy_sphere(5, 11);
    let run = |engine| {
        simplify(
            &m,
            &SimplifyOptions::default()
                .with_target(Target::Ratio(0.05))
                .with_engine(engine),
        )
        .unwrap()
    };
    let (greedy, passes) = (run(Engine::Greedy), run(Engine::Passes));
    assert_eq!(greedy.report.triangles, passes.report.triangles);
    assert!(
        greedy.mesh != passes.mesh,
        "the engines take different orders"
    );
    assert!(
        passes.report.max_error <= 1.5 * greedy.report.max_error,
        "passes {} greedy {}",
        passes.report.max_error,
        greedy.report.max_error
    );
}

/// The undirected edges of `m`'s triangles.
fn edge_count(m: &Mesh) -> usize {
    let mut edges: Vec<(u32, u32)> = m
        .triangles()
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]))))
        .collect();
    edges.sort_unstable();
    edges.dedup();
    edges.len()
}

#[test]
fn a_missed_target_says_which_rule_blocks_every_edge_left() {
    each_engine(|| {
        // The cube's 8 corners are where three UV charts meet: pinned, so 12 triangles is the
        // floor, and each of its 18 edges joins two pinned corners.
        let m = cube_with_uv_seams(6);
        let out = simplify(&m, &to(4)).unwrap();
        let r = &out.report;
        assert_eq!(r.triangles, 12);
        assert_eq!(r.stop, StopReason::NothingCollapsible);
        assert_eq!(r.blocked.total(), edge_count(&out.mesh), "{:?}", r.blocked);
        assert_eq!(r.blocked.get(Blocker::SeamJunction), 18, "{:?}", r.blocked);
        assert_eq!(r.blocked.dominant(), Some(Blocker::SeamJunction));
        // A reached target blocks nothing.
        let out = simplify(&m, &to(100)).unwrap();
        assert_eq!(out.report.stop, StopReason::TargetReached);
        assert_eq!(out.report.blocked.total(), 0);
    });
}

#[test]
fn the_error_bound_and_the_link_condition_are_named() {
    each_engine(|| {
        // A tetrahedron cannot lose a triangle: every collapse would fold it (link condition).
        let m = Mesh::from_triangles(
            vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z],
            vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        )
        .unwrap();
        let out = simplify(&m, &to(2)).unwrap();
        assert_eq!(out.report.triangles, 4);
        let b = out.report.blocked;
        assert_eq!(b.total(), 6, "{b:?}");
        assert_eq!(b.get(Blocker::LinkCondition), 6, "{b:?}");
        // A bound below every collapse's error: every edge of the sphere is the error bound's.
        let m = bumpy_sphere(2, 4);
        let o = to(10).with_max_error(Some(1e-9));
        let out = simplify(&m, &o).unwrap();
        assert_eq!(out.report.stop, StopReason::ErrorBound);
        assert_eq!(out.report.triangles, m.triangle_count());
        assert_eq!(out.report.blocked.get(Blocker::ErrorBound), edge_count(&m));
        assert!(out.report.refused.get(Blocker::ErrorBound) > 0);
    });
}

/// A bumpy sphere cut into eight UV charts, one per octant (by triangle centroid): each chart
/// is the projection onto the plane across its octant's direction, counter-clockwise seen from
/// outside, and offset so that charts do not overlap. Six points where four charts meet and
/// many where three do: strict seams pin them all.
fn sphere_with_octant_charts(subdivisions: u32) -> Mesh {
    let s = bumpy_sphere(subdivisions, 5);
    let mut b = MeshBuilder::new();
    let mut uvs = Vec::new();
    let mut wedge = std::collections::HashMap::new();
    for t in s.triangles() {
        let p = t.map(|v| s.positions()[v as usize]);
        let c = (p[0] + p[1] + p[2]) / 3.0;
        let chart = (c.x > 0.0) as u32 | ((c.y > 0.0) as u32) << 1 | ((c.z > 0.0) as u32) << 2;
        let d = Vec3::new(c.x.signum(), c.y.signum(), c.z.signum()).normalize();
        let e1 = d.any_orthonormal_vector();
        let e2 = d.cross(e1);
        let corners = t.map(|v| {
            *wedge.entry((v, chart)).or_insert_with(|| {
                let q = s.positions()[v as usize];
                uvs.push(Vec2::new(3.0 * chart as f32 + q.dot(e1), q.dot(e2)));
                b.add_vertex(q)
            })
        });
        b.add_triangle(corners);
    }
    b.add_uv_set(uvs);
    b.build().unwrap()
}

#[test]
fn permissive_seams_keep_the_sphere_closed_and_its_charts_unfolded() {
    each_engine(|| {
        let m = sphere_with_octant_charts(4);
        assert!(m.topology_report().watertight && uv_unfolded(&m));
        // A tetrahedron: strict seams keep the points where three or four charts meet.
        let target = 4;
        let strict = simplify(&m, &to(target)).unwrap();
        assert!(strict.report.triangles > target + 1, "{:?}", strict.report);
        assert!(strict.report.blocked.get(Blocker::SeamJunction) > 0);
        assert_eq!(strict.report.permissive_from, None);
        for seams in [Seams::Permissive, Seams::Auto] {
            let out = simplify(&m, &to(target).with_seams(seams)).unwrap();
            let r = &out.report;
            // The target reached or the reason stated.
            assert!(
                r.stop == StopReason::TargetReached || r.blocked.total() > 0,
                "{seams:?}: {r:?}"
            );
            let topo = out.mesh.topology_report();
            assert!(
                topo.watertight && topo.genus == Some(0),
                "{seams:?}: {topo:?}"
            );
            assert!(is_manifold(&out.mesh));
            assert!(faces_point_outward(&out.mesh), "{seams:?}");
            assert!(uv_unfolded(&out.mesh), "{seams:?}: a UV chart folded");
            let expected_from = match seams {
                Seams::Permissive => m.triangle_count(),
                _ => strict.report.triangles,
            };
            assert_eq!(r.permissive_from, Some(expected_from), "{seams:?}");
        }
        // Auto is the strict run down to where strict stopped: the record's prefix replays to
        // the strict output.
        let auto = simplify(&m, &to(target).with_seams(Seams::Auto)).unwrap();
        let prefix = auto.record.replay(&m, strict.report.triangles).unwrap();
        assert_eq!(prefix, strict.mesh);
    });
}

#[test]
fn permissive_seams_do_not_depend_on_the_thread_count() {
    let m = sphere_with_octant_charts(4);
    for engine in [Engine::Greedy, Engine::Passes] {
        for seams in [Seams::Permissive, Seams::Auto] {
            let options = SimplifyOptions::default()
                .with_target(Target::Ratio(0.02))
                .with_engine(engine)
                .with_seams(seams);
            let runs: Vec<_> = [1, 2, 4]
                .into_iter()
                .map(|threads| on_threads(threads, || simplify(&m, &options).unwrap()))
                .collect();
            assert_eq!(runs[0], runs[1], "{engine:?} {seams:?}: 1 and 2 threads");
            assert_eq!(runs[0], runs[2], "{engine:?} {seams:?}: 1 and 4 threads");
        }
    }
}

#[test]
fn auto_seams_reach_the_textured_bunnys_target_that_strict_seams_miss() {
    // CesiumMilkTruck is not here: at 2 % it stops at 78 of 72 (link condition).
    let name = "meshlab/sample/bunny10k_textured.obj";
    {
        let Some(m) = shared_mesh(name) else {
            return;
        };
        each_engine(|| {
            let strict = simplify(&m, &defaults().with_target(Target::Ratio(0.02))).unwrap();
            let target = strict.report.target_triangles;
            assert!(
                strict.report.triangles > target + target / 100 + 1,
                "{name}: {:?}",
                strict.report
            );
            let auto = defaults()
                .with_target(Target::Ratio(0.02))
                .with_seams(Seams::Auto);
            let out = simplify(&m, &auto).unwrap();
            let r = &out.report;
            assert!(r.triangles <= target + target / 100 + 1, "{name}: {r:?}");
            assert_eq!(r.permissive_from, Some(strict.report.triangles), "{name}");
            let (before, after) = (m.topology_report(), out.mesh.topology_report());
            assert!(
                after.nonmanifold_edges <= before.nonmanifold_edges,
                "{name}: {after:?}"
            );
            assert_eq!(after.misoriented_edges, 0, "{name}");
        });
    }
}

/// Importance 1 above z = 0, 0 below, on a bumpy sphere.
fn upper_half_important(m: &Mesh) -> Vec<f32> {
    m.positions()
        .iter()
        .map(|p| if p.z > 0.0 { 1.0 } else { 0.0 })
        .collect()
}

#[test]
fn every_guidance_form_at_uniform_importance_is_plain_qem_exactly() {
    // Importance 1 everywhere and λ = 1 scale every cost (or every geometric quadric) by 2,
    // exactly in floating point: the order of collapses, and so the output, cannot change.
    // (Without attributes: the quadric form scales the geometric quadrics only.)
    each_engine(|| {
        let m = bumpy_sphere(4, 6);
        let geometry = || to(500).with_attributes(false);
        let plain = simplify(&m, &geometry()).unwrap();
        for form in [
            GuidanceForm::Cost,
            GuidanceForm::Quadric,
            GuidanceForm::Placement,
        ] {
            let guidance = Guidance::new(1.0, vec![1.0; m.vertex_count()]).with_form(form);
            let guided = simplify(&m, &geometry().with_guidance(Some(guidance))).unwrap();
            assert_eq!(plain.mesh, guided.mesh, "{form:?}");
        }
    });
}

#[test]
fn quadric_guidance_protects_important_vertices() {
    each_engine(|| {
        let m = bumpy_sphere(4, 7);
        let plain = simplify(&m, &to(600)).unwrap();
        let weighted = simplify(
            &m,
            &to(600).with_guidance(Some(
                Guidance::new(20.0, upper_half_important(&m)).with_form(GuidanceForm::Quadric),
            )),
        )
        .unwrap();
        assert_eq!(weighted.report.triangles, 600);
        let upper = |m: &Mesh| m.positions().iter().filter(|p| p.z > 0.0).count();
        assert!(upper(&weighted.mesh) > upper(&plain.mesh) + 50);
    });
}

#[test]
fn placement_guidance_keeps_a_lone_important_vertex_where_it_is() {
    // One important vertex among unimportant ones: every edge at it differs by more than the
    // margin, so whatever it absorbs, it stays put (it is an interior manifold vertex, so
    // the kind rules let either end of its edges go).
    each_engine(|| {
        let m = bumpy_sphere(4, 8);
        let lone = 17;
        let mut importance = vec![0.0; m.vertex_count()];
        importance[lone] = 1.0;
        let p = m.positions()[lone];
        let options = |form| {
            to(200).with_guidance(Some(Guidance::new(1.0, importance.clone()).with_form(form)))
        };
        let placed = simplify(&m, &options(GuidanceForm::Placement)).unwrap();
        assert_eq!(placed.report.triangles, 200);
        assert!(placed.mesh.positions().contains(&p));
        // Under the cost form the same vertex is merged and moved.
        let cost = simplify(&m, &options(GuidanceForm::Cost)).unwrap();
        assert!(!cost.mesh.positions().contains(&p));
    });
}

#[test]
fn locking_the_most_important_keeps_them_and_rank_normalization_keeps_the_order() {
    let m = bumpy_sphere(4, 9);
    let importance: Vec<f32> = m.positions().iter().map(|p| p.z.max(0.0)).collect();
    let locked = most_important(&importance, 0.05);
    assert_eq!(
        locked.len(),
        (0.05 * m.vertex_count() as f64).ceil() as usize
    );
    let out = simplify(&m, &to(400).with_locked_vertices(locked.clone())).unwrap();
    for &v in &locked {
        assert!(out.mesh.positions().contains(&m.positions()[v as usize]));
    }
    let ranked = rank_normalized(&importance);
    for (i, &w) in importance.iter().enumerate() {
        assert!((0.0..=1.0).contains(&ranked[i]));
        // The most important locked ones have the highest ranks.
        if locked.binary_search(&(i as u32)).is_ok() {
            assert!(ranked[i] >= 0.94, "{i}: {w} -> {}", ranked[i]);
        }
    }
}
