//! Three scales (R = 2 %, 5 %, 10 % of the longest side) on the real meshes in ../shared:
//! the 199k-triangle turbine blade and the 97k-triangle horse. Skips when they are absent.
//! The same run against pymeshlab: `peers/curvature_bench.py`.
//!
//! `guided_vs_plain`: the second speed goal, on the turbine blade at 10 %: one plain
//! simplification against the `--guided` preset's (its field, on 5 cells per radius at
//! R = 0.05, and the guided simplification), in the same run, so that their ratio is what
//! counts on a shared machine.
//!
//! `bounded`: meshes whose area over h² is large for their size, at R = 2 %, 5 % under the
//! default voxel budget: trimesh's 100-triangle `soup.stl` (skipped when absent) and a
//! generated 97 500-triangle lattice of internal faces. Their peak memory: run
//! `time_curvature` (tools/harness) on them under `/usr/bin/time -v`.

#[path = "../tests/common/heavy.rs"]
mod heavy;

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use curvlod_curvature::{control_sphere, importance, ControlSphereOptions, ImportanceOptions};
use curvlod_decimate::{simplify, Guidance, SimplifyOptions, Target};

const MESHES: [(&str, &str); 2] = [
    (
        "turbineblade",
        "/work/shared/meshes/vtk-data/Data/turbineblade.ply",
    ),
    ("horse", "/work/shared/meshes/common3d/data/horse/horse.ply"),
];

const RADII: [f64; 3] = [0.02, 0.05, 0.1];

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("control_sphere_3_scales");
    group.sample_size(10);
    for (name, path) in MESHES {
        if !Path::new(path).exists() {
            eprintln!("skipping {name}: {path} is not here");
            continue;
        }
        let mesh = curvlod_io::read(path).expect("the shared meshes read").mesh;
        let options = ControlSphereOptions::default();
        group.bench_function(name, |b| {
            b.iter(|| control_sphere(&mesh, &RADII, &options).unwrap())
        });
    }
    group.finish();
    // The fields the guidance study measured on a lattice of 5 cells per radius: three radii,
    // and the `--guided` preset's one radius (ImportanceOptions::guided).
    let mut group = c.benchmark_group("control_sphere_guidance");
    group.sample_size(10);
    let (name, path) = MESHES[0];
    if Path::new(path).exists() {
        let mesh = curvlod_io::read(path).expect("the shared meshes read").mesh;
        let coarse = ControlSphereOptions::default().with_cells_per_radius(5.0);
        group.bench_function(format!("{name}_3_radii_5_cells"), |b| {
            b.iter(|| control_sphere(&mesh, &RADII, &coarse).unwrap())
        });
        group.bench_function(format!("{name}_r0.05_5_cells"), |b| {
            b.iter(|| control_sphere(&mesh, &[0.05], &coarse).unwrap())
        });
    } else {
        eprintln!("skipping {name}: {path} is not here");
    }
    group.finish();
    let mut group = c.benchmark_group("guided_vs_plain");
    group.sample_size(10);
    if Path::new(path).exists() {
        let mesh = curvlod_io::read(path).expect("the shared meshes read").mesh;
        let plain = SimplifyOptions::default().with_target(Target::Ratio(0.1));
        group.bench_function(format!("{name}_plain_0.1"), |b| {
            b.iter(|| simplify(&mesh, &plain).unwrap())
        });
        group.bench_function(format!("{name}_guided_0.1"), |b| {
            b.iter(|| {
                let (w, _) = importance(&mesh, &ImportanceOptions::guided()).unwrap();
                let guidance = Guidance::new(curvlod_curvature::GUIDED_WEIGHT, w);
                simplify(&mesh, &plain.clone().with_guidance(Some(guidance))).unwrap()
            })
        });
    }
    group.finish();
    let mut group = c.benchmark_group("control_sphere_bounded");
    group.sample_size(10);
    let soup = "/work/shared/meshes/trimesh/models/soup.stl";
    let mut meshes = vec![("lattice25", heavy::lattice(25))];
    if Path::new(soup).exists() {
        meshes.push(("soup", curvlod_io::read(soup).expect("the soup reads").mesh));
    } else {
        eprintln!("skipping soup: {soup} is not here");
    }
    for (name, mesh) in meshes {
        let options = ControlSphereOptions::default();
        group.bench_function(name, |b| {
            b.iter(|| control_sphere(&mesh, &[0.02, 0.05], &options).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
