//! Read-and-weld throughput on real meshes from the shared collection (skipped when absent):
//! the 69k-triangle Stanford bunny as binary PLY (converted from the ascii original by our own
//! writer), the 199k-triangle turbine blade as binary PLY and as OBJ text (written by our OBJ
//! writer), and the weld alone. Goals: 5 M triangles/s for binary PLY, 1 M/s for OBJ.

use std::path::PathBuf;

use criterion::{BenchmarkId, Criterion, Throughput};
use curvlod_mesh::MeshBuilder;

fn shared_dir() -> PathBuf {
    match std::env::var_os("CURVLOD_SHARED") {
        Some(d) => PathBuf::from(d),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared"),
    }
}

fn main() {
    let meshes = shared_dir().join("meshes");
    let bunny_ascii = meshes.join("draco/testdata/bun_zipper.ply");
    let blade = meshes.join("vtk-data/Data/turbineblade.ply");
    if !bunny_ascii.exists() || !blade.exists() {
        println!("skipping: {} not found", meshes.display());
        return;
    }
    let dir = tempfile::tempdir().expect("a temporary directory");
    let bunny = dir.path().join("bunny.ply");
    curvlod_io::write_ply(&bunny, &curvlod_io::read(&bunny_ascii).expect("bunny").mesh)
        .expect("write bunny");
    let blade_model = curvlod_io::read(&blade).expect("turbine blade");
    let blade_obj = dir.path().join("turbineblade.obj");
    curvlod_io::write_obj(&blade_obj, &blade_model.mesh, &[]).expect("write blade obj");

    let mut c = Criterion::default()
        .sample_size(20)
        .measurement_time(std::time::Duration::from_secs(4))
        .configure_from_args();
    let mut group = c.benchmark_group("read+weld");
    for (name, path) in [
        ("bunny binary ply", &bunny),
        ("turbineblade binary ply", &blade),
        ("turbineblade obj", &blade_obj),
    ] {
        let bytes = std::fs::read(path).expect("mesh bytes");
        let triangles = curvlod_io::read(path).expect("mesh").mesh.triangle_count();
        group.throughput(Throughput::Elements(triangles as u64));
        group.bench_function(BenchmarkId::from_parameter(name), |b| {
            b.iter(|| curvlod_io::read_bytes(path, &bytes).expect("read"))
        });
    }
    // The weld alone: the blade's corners as a triangle soup, welded back bit-exactly.
    let mesh = &blade_model.mesh;
    let soup: Vec<_> = mesh
        .triangles()
        .iter()
        .flat_map(|t| t.map(|i| mesh.positions()[i as usize]))
        .collect();
    group.throughput(Throughput::Elements(mesh.triangle_count() as u64));
    group.bench_function(BenchmarkId::from_parameter("weld turbineblade soup"), |b| {
        b.iter(|| {
            let mut builder = MeshBuilder::new();
            builder.add_vertices(&soup);
            for t in 0..mesh.triangle_count() as u32 {
                builder.add_triangle([3 * t, 3 * t + 1, 3 * t + 2]);
            }
            builder.build().expect("weld")
        })
    });
    group.finish();
    c.final_summary();
}
