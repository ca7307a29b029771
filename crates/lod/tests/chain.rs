//! LOD chains and their glTF bundle, on generated shapes.

use curvlod_decimate::{simplify, Engine, SimplifyOptions, Target};
use curvlod_io::{Node, Scene};
use curvlod_lod::{bundle, Levels, LodChain, LodError, LodOptions, Measure};
use curvlod_mesh::shapes;
use curvlod_metrics::MetricsOptions;
use serde_json::json;

fn quick() -> LodOptions {
    LodOptions::default().with_metrics(
        MetricsOptions::default()
            .with_samples(5_000)
            .with_edge_samples(5_000),
    )
}

#[test]
fn a_chain_from_one_run_has_every_level_finest_first() {
    let mesh = shapes::bumpy_blob(4);
    let chain = LodChain::build(&mesh, &quick(), &|_| {}).unwrap();
    let n = mesh.triangle_count();
    let counts: Vec<usize> = chain
        .levels
        .iter()
        .map(|l| l.mesh.triangle_count())
        .collect();
    assert_eq!(counts[0], n);
    assert_eq!(chain.levels[0].mesh, mesh, "LOD0 is the input, untouched");
    assert_eq!(chain.levels[0].error.max, 0.0);
    for (level, ratio) in chain.levels.iter().zip([1.0, 0.5, 0.25, 0.125, 0.0625]) {
        assert_eq!(level.target_triangles, (ratio * n as f64).round() as usize);
        // Collapses remove one or two triangles, so a level lands on its target or one above.
        let t = level.mesh.triangle_count();
        assert!(
            t >= level.target_triangles && t <= level.target_triangles + 1,
            "{t}"
        );
    }
    assert!(counts.windows(2).all(|w| w[0] > w[1]), "{counts:?}");
    // Coarser levels stray further from the input, and their coverage hints shrink.
    let errors: Vec<f64> = chain.levels.iter().map(|l| l.error.max).collect();
    assert!(errors.windows(2).all(|w| w[0] < w[1]), "{errors:?}");
    let coverage: Vec<f32> = chain.levels.iter().map(|l| l.coverage).collect();
    assert!(coverage.windows(2).all(|w| w[0] > w[1]), "{coverage:?}");
    for level in &chain.levels {
        let r = level.mesh.topology_report();
        assert!(
            r.watertight && r.genus == Some(0),
            "level {}: {r:?}",
            level.mesh.triangle_count()
        );
    }
}

#[test]
fn every_level_equals_a_direct_run_to_its_count() {
    let mesh = shapes::bumpy_blob(3);
    for engine in [Engine::Greedy, Engine::Passes] {
        let mut options = quick();
        options.simplify.engine = engine;
        let chain = LodChain::build(&mesh, &options, &|_| {}).unwrap();
        for level in &chain.levels[1..] {
            let direct = simplify(
                &mesh,
                &SimplifyOptions::default()
                    .with_target(Target::Triangles(level.target_triangles))
                    .with_engine(engine),
            )
            .unwrap();
            assert_eq!(
                direct.mesh, level.mesh,
                "{engine:?}: level at {} triangles",
                level.target_triangles
            );
        }
    }
}

#[test]
fn error_bounded_levels_respect_their_bounds() {
    let mesh = shapes::bumpy_blob(3);
    let options = quick().with_levels(Levels::MaxErrors(vec![0.0, 0.0005, 0.002, 0.01]));
    let chain = LodChain::build(&mesh, &options, &|_| {}).unwrap();
    assert_eq!(chain.levels.len(), 4);
    // Bound 0 keeps the collapses that cost nothing: the blob's flat base loses triangles, the
    // shape does not move.
    assert!(chain.levels[0].mesh.triangle_count() < mesh.triangle_count());
    assert!(
        chain.levels[0].error.max < 1e-6,
        "{:?}",
        chain.levels[0].error
    );
    for (level, bound) in chain.levels.iter().zip([0.0, 0.0005, 0.002, 0.01]) {
        assert!(
            level.collapse_error <= bound + 1e-9,
            "{} > {bound}",
            level.collapse_error
        );
    }
    let counts: Vec<usize> = chain
        .levels
        .iter()
        .map(|l| l.mesh.triangle_count())
        .collect();
    assert!(counts.windows(2).all(|w| w[0] > w[1]), "{counts:?}");
}

#[test]
fn bad_levels_are_refused() {
    let mesh = shapes::icosphere(1.0, 2);
    for levels in [
        Levels::Ratios(vec![]),
        Levels::Ratios(vec![1.0, 0.0]),
        Levels::Ratios(vec![1.5]),
        Levels::Ratios(vec![f32::NAN]),
        Levels::MaxErrors(vec![-0.1]),
    ] {
        let options = quick().with_levels(levels.clone());
        assert!(
            LodChain::build(&mesh, &options, &|_| {}).is_err(),
            "{levels:?}"
        );
    }
}

#[test]
fn the_bundle_marks_lod0_and_keeps_lower_levels_out_of_the_tree() {
    let mesh = shapes::bumpy_blob(3);
    let material =
        json!({"name": "clay", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.5, 0.3, 1.0]}});
    let mut scene = Scene::from_mesh(&mesh, vec![material]).unwrap();
    scene.nodes[0].name = Some("blob".into());
    let made = bundle::<LodError>(&scene, &quick(), &mut |_, _| Ok(None), &|_| {}).unwrap();
    let (out, reports) = (&made.scene, &made.reports);
    assert_eq!(reports.len(), 1);
    assert_eq!(reports[0].levels.len(), 5);
    assert_eq!(out.extensions_used, vec!["MSFT_lod".to_string()]);
    assert!(out.extensions_required.is_empty());
    assert_eq!(out.roots, vec![0]);
    let lod0 = &out.nodes[0];
    let ids: Vec<usize> = lod0.extensions.as_ref().unwrap()["MSFT_lod"]["ids"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as usize)
        .collect();
    assert_eq!(ids, vec![1, 2, 3, 4]);
    let coverage = lod0.extras.as_ref().unwrap()["MSFT_screencoverage"]
        .as_array()
        .unwrap();
    assert_eq!(coverage.len(), 5);
    let mut previous = usize::MAX;
    for &id in std::iter::once(&0).chain(&ids) {
        let node = &out.nodes[id];
        let triangles: usize = out.meshes[node.mesh.unwrap()]
            .primitives
            .iter()
            .map(|p| {
                assert_eq!(
                    p.material,
                    Some(0),
                    "the material comes through every level"
                );
                p.mesh.triangle_count()
            })
            .sum();
        assert!(triangles < previous);
        previous = triangles;
        assert_eq!(node.transform, scene.nodes[0].transform);
    }
    // The GLB round-trips, and a reader without MSFT_lod sees LOD0 alone.
    // --split's levels: the input scene with each level in place of the mesh.
    assert_eq!(made.level_count(), 5);
    let coarsest = made.level(&scene, 4);
    assert_eq!(coarsest.nodes, scene.nodes);
    assert!(coarsest.meshes[0].primitives[0].mesh.triangle_count() < mesh.triangle_count() / 10);
    let glb = curvlod_io::glb_bytes(out);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("blob.glb");
    std::fs::write(&path, glb).unwrap();
    let back = curvlod_io::read(&path).unwrap();
    assert_eq!(back.mesh.triangle_count(), mesh.triangle_count());
    assert_eq!(back.scene.unwrap().nodes.len(), 5);
}

#[test]
fn a_mesh_node_with_children_hands_its_mesh_to_a_new_child() {
    let mesh = shapes::icosphere(1.0, 3);
    let mut scene = Scene::from_mesh(&mesh, Vec::new()).unwrap();
    scene.nodes.push(Node {
        name: Some("child".into()),
        ..Node::default()
    });
    scene.nodes[0].children.push(1);
    let options = quick().with_levels(Levels::Ratios(vec![1.0, 0.25]));
    let out = bundle::<LodError>(&scene, &options, &mut |_, _| Ok(None), &|_| {})
        .unwrap()
        .scene;
    assert_eq!(out.nodes[0].mesh, None);
    assert_eq!(out.nodes[0].children, vec![1, 2]);
    let carrier = &out.nodes[2];
    assert_eq!(carrier.mesh, Some(0));
    assert!(carrier.extensions.as_ref().unwrap()["MSFT_lod"]["ids"] == json!([3]));
}

/// A fuzz find (fuzz/regressions/lod_bundle/crash-b000a0af…): a node transform holding NaN
/// was written as JSON `null`, so the bundle did not read back. It is refused, naming the node.
#[test]
fn a_non_finite_node_transform_is_refused() {
    let mut scene = Scene::from_mesh(&shapes::bumpy_blob(2), Vec::new()).unwrap();
    scene.nodes[0].transform = curvlod_io::Transform::Trs {
        translation: [0.0, f32::NAN, 0.0],
        rotation: [0.0, 0.0, 0.0, 1.0],
        scale: [1.0; 3],
    };
    let err = bundle::<LodError>(&scene, &quick(), &mut |_, _| Ok(None), &|_| {})
        .expect_err("a NaN transform is refused");
    assert!(matches!(err, LodError::Node { node: 0, .. }), "{err}");
    let dir = tempfile::tempdir().unwrap();
    let written = curvlod_io::write_glb(dir.path().join("nan.glb"), &scene);
    assert!(written.is_err(), "the writer refuses it too");
}

#[test]
fn levels_measure_the_same_at_any_thread_count() {
    // The levels are measured in parallel, each level's queries in parallel too.
    let mesh = shapes::bumpy_blob(4);
    for measure in [Measure::default(), Measure::Full] {
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| {
                    let chain =
                        LodChain::build(&mesh, &quick().with_measure(measure), &|_| {}).unwrap();
                    chain
                        .levels
                        .iter()
                        .map(|l| (l.mesh.triangle_count(), l.error))
                        .collect::<Vec<_>>()
                })
        };
        let one = run(1);
        assert!(one.iter().skip(1).all(|(_, e)| e.max > 0.0), "{one:?}");
        assert_eq!(one, run(3), "{measure:?}");
    }
}

/// A sphere with `count` separate triangles of side 1e-3 beside it.
fn sphere_with_specks(count: usize) -> curvlod_mesh::Mesh {
    let s = shapes::icosphere(1.0, 4);
    let mut positions = s.positions().to_vec();
    let mut triangles = s.triangles().to_vec();
    for i in 0..count {
        let c = curvlod_mesh::Vec3::new(2.0 + 0.1 * i as f32, 0.0, 0.0);
        let n = positions.len() as u32;
        positions.extend([
            c,
            c + curvlod_mesh::Vec3::X * 1e-3,
            c + curvlod_mesh::Vec3::Y * 1e-3,
        ]);
        triangles.push([n, n + 1, n + 2]);
    }
    curvlod_mesh::Mesh::from_triangles(positions, triangles).unwrap()
}

#[test]
fn a_chain_whose_coarsest_level_needs_pruning_replays_it_and_says_which_levels_needed_it() {
    let mesh = sphere_with_specks(40);
    let options = quick()
        .with_levels(Levels::Ratios(vec![1.0, 0.1, 0.005]))
        .with_simplify(SimplifyOptions::default().with_seams(curvlod_decimate::Seams::Auto));
    let chain = LodChain::build(&mesh, &options, &|_| {}).unwrap();
    let summaries = chain.summaries();
    let components: Vec<usize> = chain
        .levels
        .iter()
        .map(|l| l.mesh.topology_report().components)
        .collect();
    // The 10 % level is reached with the specks still there; the 0.5 % one only without them.
    assert_eq!(components, [41, 41, 1], "{summaries:?}");
    let last = &chain.levels[2];
    assert!(last.mesh.triangle_count() <= last.target_triangles + 1);
    assert_eq!(chain.report.pruned.components, 40);
    assert!(summaries[1].relaxed.is_empty(), "{summaries:?}");
    assert_eq!(summaries[2].relaxed, ["prune"], "{summaries:?}");
    // The replayed coarsest level is the run's own output.
    let run = simplify(
        &mesh,
        &options.simplify.clone().with_target(Target::Ratio(0.005)),
    )
    .unwrap();
    assert_eq!(last.mesh, run.mesh);
}
