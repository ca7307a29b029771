//! The swap stage (`Stage::Swap`): where a closed surface of higher genus runs out of collapses
//! on the link condition above its topology's floor, edge swaps within the level's error let
//! collapses through; genus, components, manifoldness and facing stay, the output is within
//! the level's error of the input, and levels the ladder reached before do not change.

use curvlod_decimate::{
    simplify, Blocker, Engine, Seams, Simplified, SimplifyOptions, Stage, Target,
};
use curvlod_mesh::{shapes, Mesh, Vec3};

mod support;
use support::{on_threads, unchanged_where_reached};

/// The closed surface of the cells of an `nx × ny × 1` slab minus `holes` (cells `(x, y)`),
/// each cell face cut into `k × k` quads of two triangles, wound outward: a plate with one
/// tunnel per hole (genus = the number of holes when they are apart).
fn holed_plate(nx: usize, ny: usize, holes: &[(usize, usize)], k: usize) -> Mesh {
    let filled = |x: i64, y: i64, z: i64| {
        z == 0
            && (0..nx as i64).contains(&x)
            && (0..ny as i64).contains(&y)
            && !holes.contains(&(x as usize, y as usize))
    };
    let mut index = std::collections::HashMap::new();
    let mut positions = Vec::new();
    let mut vertex = |p: [i64; 3]| -> u32 {
        *index.entry(p).or_insert_with(|| {
            positions.push(Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32) / k as f32);
            positions.len() as u32 - 1
        })
    };
    let mut triangles = Vec::new();
    let k = k as i64;
    for x in 0..nx as i64 {
        for y in 0..ny as i64 {
            if !filled(x, y, 0) {
                continue;
            }
            for axis in 0..3 {
                for dir in [-1i64, 1] {
                    let mut n = [x, y, 0];
                    n[axis] += dir;
                    if filled(n[0], n[1], n[2]) {
                        continue;
                    }
                    // The face's corner and its two in-plane axes, ordered so that u × v
                    // points along the outward normal.
                    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                    let (u, v) = if dir > 0 { (u, v) } else { (v, u) };
                    let mut base = [x * k, y * k, 0];
                    if dir > 0 {
                        base[axis] += k;
                    }
                    for i in 0..k {
                        for j in 0..k {
                            let at = |di: i64, dj: i64| {
                                let mut p = base;
                                p[u] += i + di;
                                p[v] += j + dj;
                                p
                            };
                            let [a, b, c, d] =
                                [at(0, 0), at(1, 0), at(1, 1), at(0, 1)].map(&mut vertex);
                            triangles.push([a, b, c]);
                            triangles.push([a, c, d]);
                        }
                    }
                }
            }
        }
    }
    Mesh::from_triangles(positions, triangles).unwrap()
}

/// The default ladder up to the swap stage: the stages after it (the cutting of handles
/// changes the genus, which every test here asserts the swaps keep) stay out.
fn up_to_swaps() -> Vec<Stage> {
    let end = Stage::AUTO.iter().position(|&s| s == Stage::Swap).unwrap();
    Stage::AUTO[..=end].to_vec()
}

fn options(engine: Engine, triangles: usize) -> SimplifyOptions {
    SimplifyOptions::default()
        .with_engine(engine)
        .with_seams(Seams::Auto)
        .with_target(Target::Triangles(triangles))
        .with_ladder(up_to_swaps())
}

/// That ladder without the swap stage: what the ladder did before it.
fn without_swaps(o: &SimplifyOptions) -> SimplifyOptions {
    let stages = up_to_swaps()
        .into_iter()
        .filter(|&s| s != Stage::Swap)
        .collect();
    o.clone().with_ladder(stages)
}

fn run(m: &Mesh, o: &SimplifyOptions) -> Simplified {
    simplify(m, o).unwrap()
}

/// The symmetric Hausdorff distance between `a` and `b`, relative to `a`'s diagonal.
fn hausdorff(a: &Mesh, b: &Mesh) -> f64 {
    curvlod_metrics::Comparison::new(a, b, &Default::default())
        .unwrap()
        .distances()
        .symmetric_relative()
        .max
}

/// How many output faces face away from the input face they come from (the record says
/// which input faces the output keeps; a swap re-points a face's corners but keeps the face).
fn facing_away(input: &Mesh, out: &Simplified) -> usize {
    let faces = out.record.input_faces(input, out.report.triangles);
    assert_eq!(faces.len(), out.mesh.triangle_count());
    faces
        .iter()
        .enumerate()
        .filter(|&(t, &f)| out.mesh.face_cross(t).dot(input.face_cross(f)) <= 0.0)
        .count()
}

/// What every run of the stage keeps: one closed manifold component of the input's genus
/// (the Euler characteristic of a closed orientable surface is 2 − 2g), no more faces facing
/// away from their input faces than `old` (the run without swaps: turns below the normal
/// limit add up over collapses, so the strict rules can leave such faces; a swap never turns
/// one away), and a record that replays to the output.
fn keeps_the_surface(input: &Mesh, out: &Simplified, old: &Simplified) {
    let (a, b) = (input.topology_report(), out.mesh.topology_report());
    assert!(b.watertight, "{b:?}");
    assert_eq!(
        b.nonmanifold_edges + b.nonmanifold_vertices + b.misoriented_edges,
        0,
        "{b:?}"
    );
    assert_eq!(b.components, a.components, "{b:?}");
    assert_eq!(b.euler_characteristic, a.euler_characteristic, "{b:?}");
    assert_eq!(b.genus, a.genus, "{b:?}");
    assert!(facing_away(input, out) <= facing_away(input, old));
    assert_eq!(
        out.record.replay(input, out.report.triangles).unwrap(),
        out.mesh
    );
}

fn genus_two_plate() -> Mesh {
    holed_plate(5, 3, &[(1, 1), (3, 1)], 2)
}

fn genus_three_plate() -> Mesh {
    holed_plate(7, 3, &[(1, 1), (3, 1), (5, 1)], 2)
}

/// The plate of genus 2 (400 triangles, fewest its genus allows: 18) at 28 triangles: the
/// ladder without swaps runs out on the link condition above it, swaps reach it; the stage
/// applies from where the ladder stopped, whose level the record still replays.
#[test]
fn a_genus_two_plate_reaches_28_triangles_only_with_swaps() {
    let m = genus_two_plate();
    assert_eq!(m.topology_report().genus, Some(2));
    for engine in [Engine::Greedy, Engine::Passes] {
        let o = options(engine, 28);
        let old = run(&m, &without_swaps(&o));
        assert!(old.report.triangles > 28, "{engine:?} {:?}", old.report);
        assert!(
            old.report.blocked.get(Blocker::LinkCondition) > 0,
            "{:?}",
            old.report
        );
        let out = run(&m, &o);
        let r = &out.report;
        assert_eq!(r.triangles, 28, "{engine:?} {r:?}");
        assert!(r.swaps > 0, "{r:?}");
        assert_eq!(out.record.swaps(), r.swaps);
        let last = r.relaxed.last().unwrap();
        assert_eq!(
            (last.stage, last.from_triangles),
            (Stage::Swap, old.report.triangles)
        );
        keeps_the_surface(&m, &out, &old);
        assert_eq!(
            out.record.replay(&m, old.report.triangles).unwrap(),
            old.mesh
        );
        // Without a bound the level's error is the largest collapse error: the swaps and the
        // collapses they let through move the surface by about that much at most.
        let (before, after) = (hausdorff(&m, &old.mesh), hausdorff(&m, &out.mesh));
        assert!(
            after <= before + r.max_error,
            "{engine:?}: {before} -> {after}, {r:?}"
        );
    }
}

/// Under an error bound of 1e-6 of the diagonal only collapses and swaps within the plate's
/// flat faces and along its straight edges are allowed: the output is the input's surface
/// (within the bound), with fewer triangles than without swaps. A swap across one of the
/// plate's 90° edges would move the surface by a tenth of the diagonal.
#[test]
fn under_a_tight_error_bound_swaps_keep_the_surface_within_it() {
    let m = genus_three_plate();
    assert_eq!(m.topology_report().genus, Some(3));
    let bound = 1e-6;
    for engine in [Engine::Greedy, Engine::Passes] {
        let o = options(engine, 0).with_max_error(Some(bound));
        let old = run(&m, &without_swaps(&o));
        let out = run(&m, &o);
        let r = &out.report;
        assert!(r.swaps > 0, "{engine:?} {r:?}");
        assert!(r.triangles < old.report.triangles, "{engine:?} {r:?}");
        keeps_the_surface(&m, &out, &old);
        let d = hausdorff(&m, &out.mesh);
        assert!(d <= bound as f64, "{engine:?}: {d} > {bound}");
    }
}

/// Levels the ladder reached without swaps are the same, bit for bit, with them.
#[test]
fn levels_reached_without_swaps_do_not_change() {
    unchanged_where_reached(
        &[genus_two_plate(), shapes::torus(1.0, 0.4, 24, 12)],
        &[20, 32, 40, 60, 120],
        options,
        without_swaps,
    );
}

#[test]
fn swaps_do_not_depend_on_the_thread_count() {
    for m in [genus_two_plate(), genus_three_plate()] {
        for engine in [Engine::Greedy, Engine::Passes] {
            let o = options(engine, 28);
            let runs: Vec<_> = [1, 4]
                .into_iter()
                .map(|threads| on_threads(threads, || run(&m, &o)))
                .collect();
            assert_eq!(runs[0], runs[1], "{engine:?}");
        }
    }
}

/// Under an error bound, the stage's output is within the bound of the level where it began,
/// on shapes where that holds for the collapses it lets through (a collapse's error bounds
/// its quadric error, not the Hausdorff distance, so it does not hold everywhere): on a fat
/// torus at 7 % one swap lets a collapse through and the output moves 6.7 % of the diagonal
/// (with the height check left out, a higher swap goes through instead, the output moves 9.7 % and
/// this test fails); on the genus-3 plate at 1e-6 the swaps lie in its flat faces.
#[test]
fn under_an_error_bound_the_stage_stays_within_it_of_where_it_began() {
    for (m, bound) in [
        (shapes::torus(1.0, 0.5, 16, 8), 0.07),
        (genus_three_plate(), 1e-6),
    ] {
        for engine in [Engine::Greedy, Engine::Passes] {
            let o = options(engine, 0).with_max_error(Some(bound));
            let old = run(&m, &without_swaps(&o));
            let out = run(&m, &o);
            keeps_the_surface(&m, &out, &old);
            assert!(out.report.swaps > 0, "{engine:?} {:?}", out.report);
            let d = hausdorff(&old.mesh, &out.mesh);
            assert!(
                d <= bound as f64,
                "{engine:?}: {d} > {bound}, {:?}",
                out.report
            );
        }
    }
}
