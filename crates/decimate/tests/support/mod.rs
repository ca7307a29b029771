//! What the decimate crate's test files share: the engine each test runs with, the skip that
//! fails under CI, the meshes of ../shared, and the check that a new ladder stage leaves the
//! levels the ladder reached without it alone.
// Each test file compiles this module on its own and uses a part of it.
#![allow(dead_code)]

use std::cell::Cell;

use curvlod_decimate::{simplify, Engine, SimplifyOptions};
use curvlod_mesh::Mesh;

thread_local! {
    /// The engine the options of this thread's test use (see [`each_engine`]).
    pub static ENGINE: Cell<Engine> = const { Cell::new(Engine::Greedy) };
}

/// Runs `test` once with each engine, [`ENGINE`] set to it: what is tested holds for both.
pub fn each_engine(test: impl Fn()) {
    for engine in [Engine::Greedy, Engine::Passes] {
        ENGINE.set(engine);
        test();
    }
}

/// A test that cannot run here skips with `why`; under CI (`CI=true`) that is a failure.
pub fn skip(why: &str) {
    assert!(
        std::env::var("CI").as_deref() != Ok("true"),
        "CI=true, but this test cannot run: {why}"
    );
    eprintln!("{why}");
}

/// The mesh `name` of ../shared/meshes (`CURVLOD_SHARED` overrides the folder), or `None`
/// after a [`skip`] when it is not there.
pub fn shared_mesh(name: &str) -> Option<Mesh> {
    let shared = match std::env::var_os("CURVLOD_SHARED") {
        Some(d) => std::path::PathBuf::from(d),
        None => std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared"),
    };
    let path = shared.join("meshes").join(name);
    if !path.exists() {
        skip(&format!("skipping: {} not found", path.display()));
        return None;
    }
    Some(curvlod_io::read(&path).unwrap().mesh)
}

/// Whether every triangle keeps a counter-clockwise UV triangle (no chart folded).
pub fn uv_unfolded(m: &Mesh) -> bool {
    let uv = &m.attributes().uvs[0];
    m.corners().iter().all(|c| {
        let [a, b, d] = c.map(|w| uv[w as usize]);
        (b - a).perp_dot(d - a) >= 0.0
    })
}

/// `f`'s result on a pool of `threads` threads: the determinism tests compare 1 with 4.
pub fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// For every mesh, engine and target of `targets` triangles: where the options `without`
/// makes of `with`'s (the ladder without a stage) reach the target, `with`'s give the same
/// mesh, record and report, bit for bit.
pub fn unchanged_where_reached(
    meshes: &[Mesh],
    targets: &[usize],
    with: impl Fn(Engine, usize) -> SimplifyOptions,
    without: impl Fn(&SimplifyOptions) -> SimplifyOptions,
) {
    for m in meshes {
        for engine in [Engine::Greedy, Engine::Passes] {
            for &target in targets {
                let o = with(engine, target);
                let old = simplify(m, &without(&o)).unwrap();
                if old.report.triangles > target {
                    continue;
                }
                let out = simplify(m, &o).unwrap();
                assert_eq!(out.mesh, old.mesh, "{engine:?} {target}");
                assert_eq!(out.record, old.record);
                assert_eq!(out.report, old.report);
            }
        }
    }
}
