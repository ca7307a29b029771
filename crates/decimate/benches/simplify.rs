//! Simplification of the shared scans (turbine blade, horse, bunny) at ratios 0.5, 0.1 and
//! 0.02. Skipped when ../shared is absent. Throughput and the peer comparison are in
//! BENCHMARKS.md.

use std::path::Path;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use curvlod_decimate::{simplify, SimplifyOptions, Target};

const MESHES: [(&str, &str); 3] = [
    (
        "turbineblade",
        "/work/shared/meshes/vtk-data/Data/turbineblade.ply",
    ),
    ("horse", "/work/shared/meshes/common3d/data/horse/horse.ply"),
    ("bunny", "/work/shared/meshes/draco/testdata/bun_zipper.ply"),
];

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("simplify");
    group.sample_size(10);
    for (name, path) in MESHES {
        if !Path::new(path).exists() {
            eprintln!("skipping {name}: {path} not found");
            continue;
        }
        let mesh = curvlod_io::read(path).expect("readable mesh").mesh;
        for ratio in [0.5f32, 0.1, 0.02] {
            let options = SimplifyOptions::default().with_target(Target::Ratio(ratio));
            let removed = simplify(&mesh, &options).expect("valid options");
            let removed = removed.report.input_triangles - removed.report.triangles;
            group.throughput(Throughput::Elements(removed as u64));
            group.bench_with_input(BenchmarkId::new(name, ratio), &options, |b, o| {
                b.iter(|| simplify(&mesh, o).expect("valid options"))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
