//! `Stage::Handles`: a closed surface whose edges all go around handles stops at its genus
//! floor under every other rule; handles thinner than the level's error are cut there. The
//! shapes: a thin torus (one handle, its tube far thinner than the torus), a fat torus (its
//! tube as thick as its hole), the same thin torus with normals and UVs (the cut copies
//! wedges), and a CAD part of genus 9 from ../shared.

use curvlod_decimate::{simplify, Engine, Seams, Simplified, SimplifyOptions, Stage, Target};
use curvlod_mesh::{shapes, Mesh, MeshBuilder, Vec2};

mod support;
use support::{on_threads, shared_mesh, unchanged_where_reached};

const ENGINES: [Engine; 2] = [Engine::Greedy, Engine::Passes];

fn options(engine: Engine, target: Target) -> SimplifyOptions {
    SimplifyOptions::default()
        .with_engine(engine)
        .with_seams(Seams::Auto)
        .with_target(target)
}

/// The default ladder without the handles stage: what the ladder did before it.
fn without_handles(o: &SimplifyOptions) -> SimplifyOptions {
    let stages = Stage::AUTO
        .into_iter()
        .filter(|&s| s != Stage::Handles)
        .collect();
    o.clone().with_ladder(stages)
}

fn run(m: &Mesh, o: &SimplifyOptions) -> Simplified {
    simplify(m, o).unwrap()
}

/// A torus of tube radius 0.04 around a circle of radius 1: 384 triangles, genus 1.
fn thin_torus() -> Mesh {
    shapes::torus(1.0, 0.04, 32, 6)
}

/// What cuts leave: a closed manifold (every edge of two triangles, every vertex one fan,
/// consistently oriented) with the input's components and its genus lower by the handles the
/// report says were cut, and a record that replays to the output, bit for bit.
fn cut_cleanly(input: &Mesh, out: &Simplified) {
    let (a, b) = (input.topology_report(), out.mesh.topology_report());
    assert!(b.watertight, "{b:?}");
    assert_eq!(
        b.nonmanifold_edges + b.nonmanifold_vertices + b.misoriented_edges,
        0,
        "{b:?}"
    );
    // χ = 2·components − 2·genus: a cut splits no component, so χ rises by twice the
    // handles it removed.
    let handles = out.report.handles as i64;
    assert!(handles > 0);
    assert_eq!(b.components, a.components, "{b:?}");
    assert_eq!(
        b.euler_characteristic,
        a.euler_characteristic + 2 * handles,
        "{a:?} {b:?}"
    );
    assert_eq!(
        out.record.replay(input, out.report.triangles).unwrap(),
        out.mesh
    );
}

/// Without the stage the thin torus stops at its genus floor, the link condition refusing
/// every edge left; with it the greedy engine cuts the tube, and the sphere it becomes goes
/// down to the target. Every level above where the stage began is what the ladder made
/// before. The passes engine gets to the 7-vertex torus (14 triangles, the fewest of genus
/// 1), where every edge's ends share three neighbours off its triangles and a cut through
/// them would split the torus in two: it stops there, at the floor it reports.
#[test]
fn a_thin_torus_reaches_below_its_genus_floor_by_cutting_its_tube() {
    let m = thin_torus();
    assert_eq!(m.topology_report().genus, Some(1));
    for engine in ENGINES {
        let o = options(engine, Target::Triangles(8));
        let old = run(&m, &without_handles(&o));
        assert!(old.report.triangles > 8, "{engine:?}: {:?}", old.report);
        assert_eq!(old.report.handles, 0);
        let blocked = old.report.blocked.named();
        assert!(
            blocked.iter().any(|&(name, _)| name == "link_condition"),
            "{engine:?}: {blocked:?}"
        );
        let floor = old.report.topology_floor.expect("short of the target");
        assert_eq!(floor.genus, 1, "{engine:?}");
        let new = run(&m, &o);
        if engine == Engine::Passes {
            assert_eq!(new.report.triangles, 14);
            assert_eq!(new.report.topology_floor.map(|f| f.triangles), Some(14));
            assert_eq!(new.mesh, old.mesh);
            continue;
        }
        assert!(new.report.triangles <= 8, "{engine:?}: {:?}", new.report);
        cut_cleanly(&m, &new);
        assert_eq!(new.report.handles, 1);
        assert_eq!(new.mesh.topology_report().genus, Some(0), "{engine:?}");
        let began = new
            .report
            .relaxed
            .iter()
            .find(|r| r.stage == Stage::Handles)
            .expect("the stage ran")
            .from_triangles;
        assert_eq!(began, old.report.triangles, "{engine:?}");
        assert_eq!(new.record.replay(&m, began).unwrap(), old.mesh);
    }
}

/// A handle wider than the level's error stays: the fat torus under a bound of 1 % of the
/// diagonal keeps its genus, and the stage cuts nothing.
#[test]
fn a_handle_wider_than_the_error_bound_stays() {
    let m = shapes::torus(1.0, 0.5, 24, 12);
    for engine in ENGINES {
        let o = options(engine, Target::Triangles(8)).with_max_error(Some(0.01));
        let out = run(&m, &o);
        assert_eq!(out.report.handles, 0, "{engine:?}");
        assert_eq!(out.mesh.topology_report().genus, Some(1), "{engine:?}");
        assert!(out.report.max_error <= 0.01, "{engine:?}");
    }
}

/// `plain` with a normal and a UV per position (one wedge each, no seam: the UV is a
/// continuous function of the position, `(|z|, |atan2(x, y)|)`).
fn with_attributes(plain: &Mesh) -> Mesh {
    let normals = plain.vertex_normals();
    let mut b = MeshBuilder::new();
    b.add_vertices(plain.positions());
    let uvs: Vec<Vec2> = plain
        .positions()
        .iter()
        .map(|p| Vec2::new(p.z.abs(), p.x.atan2(p.y).abs()))
        .collect();
    for t in plain.triangles() {
        b.add_triangle(*t);
    }
    b.set_normals(normals);
    b.add_uv_set(uvs);
    b.build().unwrap()
}

/// The thin torus with normals and UVs: both engines cut its tube and reach the target; the
/// cut copies the pinched vertices' wedges, and the replay gives the run's attributes.
#[test]
fn a_cut_copies_wedges_and_replays_their_attributes() {
    let m = with_attributes(&thin_torus());
    assert!(m.attributes().normals.is_some());
    for engine in ENGINES {
        let out = run(&m, &options(engine, Target::Triangles(8)));
        assert!(out.report.triangles <= 8, "{engine:?}: {:?}", out.report);
        cut_cleanly(&m, &out);
        // One wedge per position, as in the input: each copy has a wedge of its own.
        assert_eq!(
            out.mesh.wedge_count(),
            out.mesh.vertex_count(),
            "{engine:?}"
        );
    }
}

/// Levels the ladder reaches without the stage are the same, bit for bit, with it.
#[test]
fn levels_reached_without_cuts_do_not_change() {
    unchanged_where_reached(
        &[thin_torus(), shapes::torus(1.0, 0.4, 24, 12)],
        &[20, 40, 120],
        |engine, target| options(engine, Target::Triangles(target)),
        without_handles,
    );
}

/// The same outputs on one and on four threads.
#[test]
fn cuts_do_not_depend_on_the_thread_count() {
    let m = with_attributes(&thin_torus());
    for engine in ENGINES {
        let o = options(engine, Target::Triangles(8));
        let one = on_threads(1, || run(&m, &o));
        let four = on_threads(4, || run(&m, &o));
        assert!(one.report.handles > 0);
        assert_eq!(one.mesh, four.mesh, "{engine:?}");
        assert_eq!(one.record, four.record, "{engine:?}");
    }
}

/// A CAD part of genus 9 (3 714 triangles) stops at 94 triangles of its 74 at 2 % under the
/// other stages, every edge left on a 3-cycle around a handle; with cuts it reaches 74,
/// manifold, its record replaying to it.
#[test]
fn a_genus_nine_part_reaches_two_percent() {
    let Some(m) = shared_mesh("cgal-data/data/meshes/couplingdown.off") else {
        return;
    };
    let o = options(Engine::Greedy, Target::Ratio(0.02));
    let old = run(&m, &without_handles(&o));
    assert!(old.report.triangles > old.report.target_triangles);
    let new = run(&m, &o);
    assert_eq!(new.report.triangles, new.report.target_triangles);
    cut_cleanly(&m, &new);
}

/// Pins of ../shared (genus 10, 3 408 triangles) at 0.5 %: some 3-cycles left around its
/// bars separate the surface; a cut there cuts off a piece within the level's error, which is
/// pruned at once, and the run reaches 18 triangles (each collapse removes two, so the count
/// next above the 17 asked), where the stages before stop at 98.
#[test]
fn a_cut_may_cut_off_a_small_piece_which_goes() {
    let Some(m) = shared_mesh("trimesh/models/pins.glb") else {
        return;
    };
    let o = options(Engine::Greedy, Target::Ratio(0.005));
    let old = run(&m, &without_handles(&o));
    let new = run(&m, &o);
    assert_eq!(old.report.triangles, 98);
    assert!(
        new.report.triangles <= new.report.target_triangles + 1,
        "{:?}",
        new.report
    );
    assert!(new.report.handles > 0);
    assert!(
        new.report.pruned.components > old.report.pruned.components,
        "{:?} {:?}",
        old.report.pruned,
        new.report.pruned
    );
    let b = new.mesh.topology_report();
    assert!(b.watertight, "{b:?}");
    assert_eq!(
        b.nonmanifold_edges + b.nonmanifold_vertices + b.misoriented_edges,
        0
    );
    assert_eq!(
        new.record.replay(&m, new.report.triangles).unwrap(),
        new.mesh
    );
}

/// Every level a run's record replays, those between cuts included, is a closed manifold of
/// the input's pieces: a cut's collapse and its splits come back together, and so do a cut
/// that cuts off a piece and its pruning (a step of several triangles, so a level may hold
/// more than asked).
#[test]
fn levels_between_cuts_replay_as_manifolds() {
    let mut cases = vec![
        (
            thin_torus(),
            Engine::Greedy,
            8,
            vec![30, 20, 16, 14, 12, 10],
        ),
        (
            with_attributes(&thin_torus()),
            Engine::Passes,
            8,
            vec![30, 20, 16, 14, 12, 10],
        ),
    ];
    if let Some(m) = shared_mesh("cgal-data/data/meshes/couplingdown.off") {
        cases.push((m, Engine::Greedy, 20, vec![94, 90, 80, 74, 60, 40, 30]));
    }
    for (m, engine, target, counts) in cases {
        let deep = run(&m, &options(engine, Target::Triangles(target)));
        assert!(deep.report.handles > 0, "{engine:?}");
        let levels = deep.record.levels(&m, &counts).unwrap();
        for (level, &t) in levels.iter().zip(&counts) {
            assert!(level.triangle_count() >= t, "{engine:?}");
            let r = level.topology_report();
            assert!(r.watertight, "{engine:?} {t}: {r:?}");
            assert_eq!(
                r.nonmanifold_edges + r.nonmanifold_vertices,
                0,
                "{engine:?} {t}"
            );
            assert_eq!(
                r.components,
                m.topology_report().components,
                "{engine:?} {t}"
            );
        }
    }
}
