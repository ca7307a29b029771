//! The escalation ladder (`SimplifyOptions::ladder`, `Seams::Auto`): each stage relaxes one
//! rule only once the rules before it run out short of the target, so levels the strict rules
//! reach do not change; pruning, the wider flip limit and free borders each reach further on a
//! shape built to need them.

use curvlod_decimate::{
    simplify, Blocker, Engine, Seams, Simplified, SimplifyOptions, Stage, StopReason, Target,
};
use curvlod_mesh::{shapes, Mesh, Vec3};

mod support;
use support::{on_threads, uv_unfolded};

fn each_engine(test: impl Fn(Engine)) {
    for engine in [Engine::Greedy, Engine::Passes] {
        test(engine);
    }
}

fn options(engine: Engine, target: Target) -> SimplifyOptions {
    SimplifyOptions::default()
        .with_engine(engine)
        .with_target(target)
}

fn run(m: &Mesh, o: &SimplifyOptions) -> Simplified {
    simplify(m, o).unwrap()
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

/// `base` with `count` separate triangles of side `size` around it, at distance 1.5.
fn with_specks(base: &Mesh, count: usize, size: f32) -> Mesh {
    let mut positions = base.positions().to_vec();
    let mut triangles = base.triangles().to_vec();
    for i in 0..count {
        let a = i as f32 * std::f32::consts::TAU / count as f32;
        let c = Vec3::new(1.5 * a.cos(), 1.5 * a.sin(), 0.1 * (i % 3) as f32);
        let n = positions.len() as u32;
        positions.extend([
            c,
            c + Vec3::new(size, 0.0, 0.0),
            c + Vec3::new(0.0, size, 0.0),
        ]);
        triangles.push([n, n + 1, n + 2]);
    }
    Mesh::from_triangles(positions, triangles).unwrap()
}

#[test]
fn a_sphere_with_40_specks_reaches_2_percent_by_pruning_them_and_says_so() {
    each_engine(|engine| {
        let sphere = shapes::icosphere(1.0, 4);
        let m = with_specks(&sphere, 40, 1e-3);
        let o = options(engine, Target::Ratio(0.02));
        let target = curvlod_decimate::target_triangles(Target::Ratio(0.02), m.triangle_count());
        let strict = run(&m, &o);
        // Every speck is one triangle: the last of its component.
        assert!(strict.report.triangles >= 40 + 4, "{:?}", strict.report);
        assert!(strict.report.blocked.get(Blocker::LastTriangles) > 0);
        assert!(strict.report.relaxed.is_empty());
        let out = run(&m, &o.clone().with_ladder(vec![Stage::Prune]));
        let r = &out.report;
        // The target, or one above it (a closed sphere has an even count).
        assert!(r.triangles == target || r.triangles == target + 1, "{r:?}");
        assert_eq!((r.pruned.components, r.pruned.triangles), (40, 40), "{r:?}");
        assert_eq!(r.relaxed.len(), 1);
        assert_eq!(r.relaxed[0].stage, Stage::Prune);
        // Pruned where the sphere itself was at the target: all of it is the sphere.
        let topo = out.mesh.topology_report();
        assert_eq!(topo.components, 1);
        assert!(topo.watertight && topo.genus == Some(0), "{topo:?}");
        assert!(is_manifold(&out.mesh) && faces_point_outward(&out.mesh));
        // The speck errors are far below the sphere's collapse error at 2 %.
        assert!(r.max_error < 0.2);
        // The record replays to the output, and above the prune to the specks still there.
        assert_eq!(out.record.replay(&m, r.triangles).unwrap(), out.mesh);
        let above = out.record.replay(&m, r.relaxed[0].from_triangles).unwrap();
        assert_eq!(above.triangle_count(), r.relaxed[0].from_triangles);
        assert_eq!(above.topology_report().components, 41);
        let pruned: Vec<_> = out.record.collapses().iter().filter(|c| c.pruned).collect();
        assert_eq!(pruned.len(), 40 * 2);
        // Auto's ladder prunes too.
        let auto = run(&m, &o.clone().with_seams(Seams::Auto));
        assert_eq!(auto.report.triangles, r.triangles);
        assert_eq!(auto.report.pruned.components, 40);
    });
}

#[test]
fn pruning_respects_the_error_bound() {
    each_engine(|engine| {
        let sphere = shapes::icosphere(1.0, 3);
        // Specks of 0.1 (error about 0.07 / 2.5 diagonal): above a bound of 0.01.
        let m = with_specks(&sphere, 10, 0.1);
        let o = options(engine, Target::Triangles(0))
            .with_max_error(Some(0.01))
            .with_ladder(vec![Stage::Prune]);
        let out = run(&m, &o);
        assert_eq!(out.report.pruned.components, 0, "{:?}", out.report);
        let small = with_specks(&sphere, 10, 1e-3);
        let out = run(&small, &o);
        assert_eq!(out.report.pruned.components, 10, "{:?}", out.report);
        assert!(out.record.collapses().iter().all(|c| c.error <= 0.01));
    });
}

/// How many faces of `out` face away from the input face they come from (the output keeps
/// the surviving input faces in order; which survive, the record says).
fn turned_over(input: &Mesh, out: &Simplified) -> usize {
    turned_over_at(input, out, &out.mesh, out.report.triangles)
}

/// [`turned_over`] for the level of `out`'s record at `triangles` (`level` is its replay).
fn turned_over_at(input: &Mesh, out: &Simplified, level: &Mesh, triangles: usize) -> usize {
    let mut parent: Vec<u32> = (0..input.vertex_count() as u32).collect();
    fn root(p: &[u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            x = p[x as usize];
        }
        x
    }
    let collapses = out.record.collapses();
    // Triangles a removal of bubbles took ([`Stage::Bubbles`]).
    let mut gone = vec![false; input.triangle_count()];
    for (i, c) in collapses
        .iter()
        .enumerate()
        .take_while(|(_, c)| c.triangles_after as usize >= triangles)
    {
        parent[c.removed as usize] = c.kept;
        for f in out.record.removed_faces(i) {
            gone[f] = true;
        }
    }
    let survivors: Vec<usize> = input
        .triangles()
        .iter()
        .enumerate()
        .filter(|&(f, t)| {
            let r = t.map(|v| root(&parent, v));
            !gone[f] && r[0] != r[1] && r[1] != r[2] && r[0] != r[2]
        })
        .map(|(f, _)| f)
        .collect();
    assert_eq!(survivors.len(), level.triangle_count());
    survivors
        .iter()
        .enumerate()
        .filter(|&(t, &f)| level.face_cross(t).dot(input.face_cross(f)) <= 0.0)
        .count()
}

/// A tube 100 times thinner than its ring, simplified to 24 triangles under `stage` alone:
/// at its last triangles the strict rules refuse collapses that turn the tube's faces (by
/// more than 60°, or over at their optimal position). The greedy order gets further under
/// the stage; the passes engine's order may leave it where strict stopped (BENCHMARKS.md
/// "Reaching LOD targets: the ladder"). Either way no face turns over, the torus stays a
/// closed genus-1 manifold, and the record replays both the strict level and the last.
fn thin_torus_goes_further_under(stage: Stage) {
    let m = shapes::torus(1.0, 0.01, 48, 8);
    each_engine(|engine| {
        let o = options(engine, Target::Triangles(24));
        let strict = run(&m, &o);
        assert!(strict.report.triangles > 24, "{:?}", strict.report);
        assert!(
            strict.report.blocked.get(Blocker::Flip) > 0,
            "{:?}",
            strict.report
        );
        assert_eq!(turned_over(&m, &strict), 0);
        let out = run(&m, &o.clone().with_ladder(vec![stage]));
        let r = &out.report;
        if engine == Engine::Greedy {
            assert!(r.triangles < strict.report.triangles, "{stage:?}: {r:?}");
        } else {
            assert!(r.triangles <= strict.report.triangles, "{stage:?}: {r:?}");
        }
        assert_eq!(r.relaxed[0].stage, stage);
        assert_eq!(r.relaxed[0].from_triangles, strict.report.triangles);
        assert_eq!(turned_over(&m, &out), 0, "{stage:?}: a face turned over");
        assert!(is_manifold(&out.mesh));
        let topo = out.mesh.topology_report();
        assert!(topo.watertight && topo.genus == Some(1), "{topo:?}");
        assert_eq!(
            out.record.replay(&m, strict.report.triangles).unwrap(),
            strict.mesh
        );
        assert_eq!(out.record.replay(&m, r.triangles).unwrap(), out.mesh);
    });
}

#[test]
fn a_flip_bound_thin_torus_reaches_further_with_the_wider_turn_limit_and_flips_nothing() {
    thin_torus_goes_further_under(Stage::Turn);
}

/// A bumpy grid with `holes` single-triangle holes (three-edge holes).
fn grid_with_small_holes(n: usize) -> Mesh {
    let g = shapes::grid(n, n);
    let keep: Vec<[u32; 3]> = g
        .triangles()
        .iter()
        .enumerate()
        .filter(|(t, _)| {
            let (i, j) = ((t / 2) % n, (t / 2) / n);
            !(t % 2 == 0 && i % 4 == 2 && j % 4 == 2)
        })
        .map(|(_, &t)| t)
        .collect();
    let positions = g
        .positions()
        .iter()
        .map(|p| Vec3::new(p.x, p.y, 0.05 * (3.0 * p.x).sin() * (2.0 * p.y).cos()))
        .collect();
    Mesh::from_triangles(positions, keep).unwrap()
}

#[test]
fn free_borders_close_small_holes_and_keep_the_surface_manifold() {
    each_engine(|engine| {
        let m = grid_with_small_holes(24);
        let loops = m.topology_report().boundary_loops;
        assert!(loops > 30);
        let o = options(engine, Target::Triangles(20));
        let strict = run(&m, &o);
        assert!(strict.report.triangles > 100, "{:?}", strict.report);
        let out = run(&m, &o.clone().with_ladder(vec![Stage::Border]));
        let r = &out.report;
        assert!(
            r.triangles * 2 < strict.report.triangles,
            "{r:?} against {:?}",
            strict.report
        );
        assert_eq!(r.relaxed[0].stage, Stage::Border);
        let topo = out.mesh.topology_report();
        assert!(topo.boundary_loops < loops, "{topo:?}");
        assert!(is_manifold(&out.mesh), "{topo:?}");
        // Still the one sheet, facing up.
        assert_eq!(topo.components, 1);
        assert!((0..out.mesh.triangle_count()).all(|t| out.mesh.face_cross(t).z > 0.0));
    });
}

#[test]
fn levels_the_strict_rules_reach_do_not_change() {
    each_engine(|engine| {
        for m in [
            shapes::bumpy_blob(3),
            with_specks(&shapes::icosphere(1.0, 3), 5, 1e-3),
        ] {
            for target in [Target::Ratio(0.5), Target::Ratio(0.1)] {
                let o = options(engine, target);
                let strict = run(&m, &o);
                if strict.report.stop != StopReason::TargetReached {
                    continue;
                }
                for ladder in [Stage::ALL.to_vec(), vec![Stage::Turn, Stage::Border]] {
                    let out = run(&m, &o.clone().with_ladder(ladder));
                    assert_eq!(out.mesh, strict.mesh);
                    assert_eq!(out.record, strict.record);
                    assert!(out.report.relaxed.is_empty());
                }
            }
        }
    });
}

#[test]
fn the_ladder_does_not_depend_on_the_thread_count() {
    let m = with_specks(&shapes::torus(1.0, 0.01, 48, 8), 20, 1e-3);
    for engine in [Engine::Greedy, Engine::Passes] {
        let o = options(engine, Target::Ratio(0.005)).with_seams(Seams::Auto);
        let runs: Vec<_> = [1, 4]
            .into_iter()
            .map(|threads| on_threads(threads, || run(&m, &o)))
            .collect();
        assert_eq!(runs[0], runs[1], "{engine:?}");
        assert!(!runs[0].report.relaxed.is_empty());
    }
}

#[test]
fn the_damaged_helmet_reaches_10_and_2_percent_under_auto() {
    let Some(m) = support::shared_mesh("meshlab/sample/gltf/DamagedHelmet/DamagedHelmet.gltf")
    else {
        return;
    };
    let before = m.topology_report();
    each_engine(|engine| {
        for ratio in [0.1, 0.02] {
            let o = options(engine, Target::Ratio(ratio)).with_seams(Seams::Auto);
            let seams_only = run(&m, &o.clone().with_ladder(vec![Stage::Seams])).report;
            let out = run(&m, &o);
            let r = &out.report;
            let target = r.target_triangles;
            assert!(seams_only.triangles > target + target / 100 + 1);
            assert!(
                r.triangles <= target + target / 100 + 1,
                "{engine:?} {ratio}: {r:?}"
            );
            if ratio == 0.02 {
                // Flips, seam ends on borders and UV folds stop every stage before the
                // 90° turn limit (462 triangles, greedy, when this was written). Its
                // collapses turn no face away from its input face: the faces that face away
                // (the 60° limit lets turns add up) are no more than where it began.
                let turn = r.relaxed.iter().find(|x| x.stage == Stage::Turn);
                let from = turn.expect("the turn stage").from_triangles;
                let start = out.record.replay(&m, from).unwrap();
                assert!(
                    turned_over(&m, &out) <= turned_over_at(&m, &out, &start, from),
                    "{engine:?}"
                );
            }
            assert_eq!(r.relaxed[0].stage, Stage::Seams);
            assert!(r.pruned.components > 0, "{engine:?} {ratio}: {r:?}");
            let after = out.mesh.topology_report();
            assert!(after.nonmanifold_edges <= before.nonmanifold_edges);
            assert_eq!(after.misoriented_edges, 0, "{engine:?} {ratio}");
        }
    });
}

#[test]
fn double_sided_specks_are_pruned_with_their_back_sides() {
    each_engine(|engine| {
        let m = with_specks(&shapes::icosphere(1.0, 4), 20, 1e-3);
        // Every speck also as its back side (the other winding over the same positions).
        let mut triangles = m.triangles().to_vec();
        let sphere = shapes::icosphere(1.0, 4).triangle_count();
        let backs: Vec<[u32; 3]> = triangles[sphere..]
            .iter()
            .map(|t| [t[0], t[2], t[1]])
            .collect();
        triangles.extend(backs);
        let m = Mesh::from_triangles(m.positions().to_vec(), triangles).unwrap();
        let o = options(engine, Target::Ratio(0.005)).with_seams(Seams::Auto);
        let out = run(&m, &o);
        let r = &out.report;
        assert_eq!((r.pruned.components, r.pruned.triangles), (20, 40), "{r:?}");
        assert_eq!(r.triangles, out.mesh.triangle_count());
        assert!(r.triangles <= r.target_triangles + 1, "{r:?}");
        assert_eq!(out.mesh.topology_report().components, 1);
        assert_eq!(out.record.replay(&m, r.triangles).unwrap(), out.mesh);
    });
}

/// A gently bumpy `n`×`n` sheet cut into `strips` UV charts by columns (chart `c` has u in
/// `[c, c + 1]`): every seam runs from the bottom border to the top one, and its two ends
/// are border vertices with two wedges, which the strict and the permissive rules pin.
fn sheet_with_strip_charts(n: usize, strips: usize) -> Mesh {
    let mut b = curvlod_mesh::MeshBuilder::new();
    let mut uvs = Vec::new();
    let per = n / strips;
    for c in 0..strips {
        let base = b.vertex_count() as u32;
        for j in 0..=n {
            for i in c * per..=(c + 1) * per {
                let (x, y) = (i as f32 / n as f32, j as f32 / n as f32);
                let z = 0.05 * (3.0 * x).sin() * (2.0 * y).cos();
                b.add_vertex(Vec3::new(x, y, z));
                let s = (i - c * per) as f32 / per as f32;
                uvs.push(curvlod_mesh::Vec2::new(
                    c as f32 + 0.05 + 0.9 * s,
                    0.05 + 0.9 * y,
                ));
            }
        }
        let id = |i: usize, j: usize| base + (j * (per + 1) + i) as u32;
        for j in 0..n {
            for i in 0..per {
                b.add_triangle([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                b.add_triangle([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
    }
    b.add_uv_set(uvs);
    b.build().unwrap()
}

#[test]
fn seam_ends_on_a_border_move_along_it_under_rims_and_nothing_folds() {
    each_engine(|engine| {
        let m = sheet_with_strip_charts(24, 8);
        assert!(uv_unfolded(&m));
        let o = options(engine, Target::Triangles(4)).with_seams(Seams::Auto);
        // Permissive seams alone keep every seam end: the border is a polygon of at least
        // the 14 seam ends, twelve triangles or more.
        let before = run(&m, &o.clone().with_ladder(vec![Stage::Seams]));
        assert!(before.report.triangles >= 12, "{:?}", before.report);
        let out = run(&m, &o.clone().with_ladder(vec![Stage::Seams, Stage::Rims]));
        let r = &out.report;
        assert!(
            r.triangles < before.report.triangles,
            "{r:?} against {:?}",
            before.report
        );
        let rims = r.relaxed.iter().find(|x| x.stage == Stage::Rims).unwrap();
        assert_eq!(rims.from_triangles, before.report.triangles);
        assert_eq!(
            out.record.replay(&m, before.report.triangles).unwrap(),
            before.mesh
        );
        assert_eq!(out.record.replay(&m, r.triangles).unwrap(), out.mesh);
        assert!(uv_unfolded(&out.mesh), "a UV chart folded");
        assert!(is_manifold(&out.mesh));
        let topo = out.mesh.topology_report();
        assert_eq!((topo.components, topo.boundary_loops), (1, 1), "{topo:?}");
        assert!((0..out.mesh.triangle_count()).all(|t| out.mesh.face_cross(t).z > 0.0));
        // The same at any thread count.
        let auto = o.clone().with_ladder(Stage::AUTO.to_vec());
        let runs: Vec<_> = [1, 4]
            .into_iter()
            .map(|threads| on_threads(threads, || run(&m, &auto)))
            .collect();
        assert_eq!(runs[0], runs[1], "{engine:?}");
        // Without attributes there is no rim vertex: nothing to relax.
        let plain = o
            .clone()
            .with_attributes(false)
            .with_ladder(vec![Stage::Rims]);
        assert!(run(&m, &plain).report.relaxed.is_empty());
    });
}

#[test]
fn where_the_optimal_position_flips_an_end_or_the_midpoint_takes_the_thin_torus_further() {
    // The greedy order got from 100 to 72 triangles when this was written.
    thin_torus_goes_further_under(Stage::Place);
}

/// An icosphere (4 subdivisions, 5 120 triangles) with `holes` of its triangles removed, no two
/// of them sharing a vertex: `holes` three-edge holes, the surface still a manifold.
fn sphere_with_triangle_holes(holes: usize) -> Mesh {
    let s = shapes::icosphere(1.0, 4);
    let stride = s.triangle_count() / holes;
    let mut used = vec![false; s.vertex_count()];
    let mut removed = vec![false; s.triangle_count()];
    let mut count = 0;
    for start in (0..s.triangle_count()).step_by(stride).take(holes) {
        if let Some(t) = (start..start + stride).find(|&t| {
            t < s.triangle_count() && s.triangles()[t].iter().all(|&v| !used[v as usize])
        }) {
            for &v in &s.triangles()[t] {
                used[v as usize] = true;
            }
            removed[t] = true;
            count += 1;
        }
    }
    assert_eq!(count, holes);
    let keep: Vec<[u32; 3]> = s
        .triangles()
        .iter()
        .zip(&removed)
        .filter(|(_, &r)| !r)
        .map(|(&t, _)| t)
        .collect();
    Mesh::from_triangles(s.positions().to_vec(), keep).unwrap()
}

#[test]
fn auto_closes_holes_below_the_levels_error_and_reaches_the_target() {
    each_engine(|engine| {
        // 60 holes of one triangle (about 0.02 of the diagonal across): three-edge loops
        // from the start, which border collapses cannot shrink. With every vertex on a hole
        // the surface has at least 5·60 − 4 triangles.
        let m = sphere_with_triangle_holes(60);
        let before = m.topology_report();
        assert_eq!(before.boundary_loops, 60);
        assert!(is_manifold(&m));
        let o = options(engine, Target::Ratio(0.02)).with_seams(Seams::Auto);
        let target = curvlod_decimate::target_triangles(Target::Ratio(0.02), m.triangle_count());
        let without = run(&m, &o.clone().with_ladder(vec![Stage::Seams, Stage::Prune]));
        assert!(
            without.report.triangles > 2 * target,
            "{engine:?}: {:?}",
            without.report
        );
        assert!(without.report.blocked.get(Blocker::Border) > 0);
        let out = run(&m, &o);
        let r = &out.report;
        assert!(r.triangles <= target + 1, "{engine:?}: {r:?}");
        assert!(r.closed_holes > 0, "{r:?}");
        let holes = r.relaxed.iter().find(|x| x.stage == Stage::Holes).unwrap();
        assert_eq!(holes.from_triangles, without.report.triangles);
        // No hole larger than the level's error closed: every one closed is about 0.02
        // across, the level's error is larger.
        assert!(r.max_error > 0.02, "{r:?}");
        let topo = out.mesh.topology_report();
        assert!(is_manifold(&out.mesh), "{engine:?}: {topo:?}");
        assert_eq!(topo.components, 1);
        assert!(topo.boundary_loops + r.closed_holes <= 60, "{topo:?} {r:?}");
        // Closing holes turns no face over: any face facing away from its input face was so
        // where the stage began (the strict rules' 60° turns add up on this shape).
        assert!(
            turned_over(&m, &out) <= turned_over(&m, &without),
            "{engine:?}"
        );
        // The record replays to the output, and to the level where the stage began.
        assert_eq!(out.record.replay(&m, r.triangles).unwrap(), out.mesh);
        assert_eq!(
            out.record.replay(&m, holes.from_triangles).unwrap(),
            without.mesh
        );
        // The same at any thread count.
        let single = on_threads(1, || run(&m, &o));
        assert_eq!(single, out, "{engine:?}");
    });
}

#[test]
fn holes_larger_than_the_error_bound_stay_open() {
    each_engine(|engine| {
        let m = sphere_with_triangle_holes(60);
        // A bound below the holes' size (about 0.01 of the diagonal, half across).
        let o = options(engine, Target::Ratio(0.02))
            .with_seams(Seams::Auto)
            .with_max_error(Some(0.004));
        let out = run(&m, &o);
        let r = &out.report;
        assert_eq!(r.closed_holes, 0, "{r:?}");
        assert!(r.relaxed.iter().all(|x| x.stage != Stage::Holes), "{r:?}");
        assert_eq!(out.mesh.topology_report().boundary_loops, 60);
    });
}
