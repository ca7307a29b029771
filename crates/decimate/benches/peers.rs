//! Both engines against meshoptimizer 1.3 (the `meshopt` crate's bundled copy), call against
//! call in one process: the turbine blade, horse and bunny of ../shared at ratios 0.5, 0.1 and
//! 0.02 (skipped when ../shared is absent), and displaced icospheres of 1.3M and 5.2M triangles
//! at 0.01 when `CURVLOD_BENCH_LARGE=1`. Geometry only (`attributes: false`), as meshoptimizer's
//! `simplify` sees it. Throughput is removed triangles per second. `curvlod-passes-1t` runs the
//! passes engine on one thread; the others on rayon's default pool.
//!
//! ```text
//! cargo bench -p curvlod-decimate --bench peers
//! CURVLOD_BENCH_LARGE=1 cargo bench -p curvlod-decimate --bench peers -- icosphere
//! ```

use std::path::Path;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use curvlod_decimate::{simplify, Engine, SimplifyOptions, Target};
use curvlod_mesh::{shapes, Mesh, Vec3};

const MESHES: [(&str, &str); 3] = [
    ("turbineblade", "vtk-data/Data/turbineblade.ply"),
    ("horse", "common3d/data/horse/horse.ply"),
    ("bunny", "draco/testdata/bun_zipper.ply"),
];

fn shared() -> std::path::PathBuf {
    std::env::var_os("CURVLOD_SHARED")
        .map(Into::into)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared"))
        .join("meshes")
}

/// An icosphere of `20·4^subdivisions` triangles with a smooth radial displacement, so that
/// collapse costs vary across the surface as on a scan.
fn displaced_icosphere(subdivisions: u32) -> Mesh {
    let s = shapes::icosphere(1.0, subdivisions);
    let positions: Vec<Vec3> = s
        .positions()
        .iter()
        .map(|&p| {
            let d = 0.05 * (7.0 * p.x).sin() * (5.0 * p.y).cos()
                + 0.02 * (23.0 * p.z).sin() * (19.0 * p.x).cos();
            p * (1.0 + d)
        })
        .collect();
    Mesh::from_triangles(positions, s.triangles().to_vec()).expect("a valid sphere")
}

fn meshopt_simplify(mesh: &Mesh, target: usize) -> usize {
    let indices: Vec<u32> = mesh.triangles().iter().flatten().copied().collect();
    let bytes = meshopt::utilities::typed_to_bytes(mesh.positions());
    let adapter = meshopt::VertexDataAdapter::new(bytes, 12, 0).expect("positions");
    let out = meshopt::simplify(
        &indices,
        &adapter,
        3 * target,
        f32::MAX,
        meshopt::SimplifyOptions::empty(),
        None,
    );
    out.len() / 3
}

fn run(c: &mut Criterion, name: &str, mesh: &Mesh, ratio: f32) {
    let target = (ratio as f64 * mesh.triangle_count() as f64).round() as usize;
    let mut group = c.benchmark_group(format!("{name}/{ratio}"));
    group.sample_size(10);
    let options = |engine| {
        SimplifyOptions::default()
            .with_target(Target::Ratio(ratio))
            .with_attributes(false)
            .with_engine(engine)
    };
    let one_thread = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a pool");
    let removed = |left: usize| (mesh.triangle_count() - left) as u64;
    let large = mesh.triangle_count() > 1_000_000;
    for (label, engine) in [
        ("curvlod-passes", Engine::Passes),
        ("curvlod-greedy", Engine::Greedy),
    ] {
        if large && engine == Engine::Greedy && std::env::var_os("CURVLOD_BENCH_GREEDY").is_none() {
            continue;
        }
        let o = options(engine);
        let left = simplify(mesh, &o).expect("valid options").report.triangles;
        group.throughput(Throughput::Elements(removed(left)));
        group.bench_function(BenchmarkId::from_parameter(label), |b| {
            b.iter(|| simplify(mesh, &o).expect("valid options"))
        });
    }
    let o = options(Engine::Passes);
    let left = simplify(mesh, &o).expect("valid options").report.triangles;
    group.throughput(Throughput::Elements(removed(left)));
    group.bench_function(BenchmarkId::from_parameter("curvlod-passes-1t"), |b| {
        b.iter(|| one_thread.install(|| simplify(mesh, &o).expect("valid options")))
    });
    let left = meshopt_simplify(mesh, target);
    group.throughput(Throughput::Elements(removed(left)));
    group.bench_function(BenchmarkId::from_parameter("meshoptimizer-1.3"), |b| {
        b.iter(|| meshopt_simplify(mesh, target))
    });
    group.finish();
}

fn bench(c: &mut Criterion) {
    for (name, path) in MESHES {
        let path = shared().join(path);
        if !path.exists() {
            eprintln!("skipping {name}: {} not found", path.display());
            continue;
        }
        let mesh = curvlod_io::read(&path).expect("readable mesh").mesh;
        for ratio in [0.5f32, 0.1, 0.02] {
            run(c, name, &mesh, ratio);
        }
    }
    if std::env::var_os("CURVLOD_BENCH_LARGE").is_some() {
        for subdivisions in [8, 9] {
            let mesh = displaced_icosphere(subdivisions);
            run(
                c,
                &format!("icosphere-{}", mesh.triangle_count()),
                &mesh,
                0.01,
            );
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
