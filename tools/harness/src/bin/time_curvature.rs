//! Times `control_sphere` (3 scales, default options) on meshes given on the command line and
//! prints a hash of every output bit, so that a faster build can be checked to compute the
//! same thing.
//!
//! Run: `cargo run --release -p curvlod-harness --bin time_curvature -- MESH... [--repeat N]
//! [--radius R,R,...] [--cells-per-radius C]` (C = 5 with `--radius 0.05` is the `--guided`
//! preset's field). `lattice:N` is the lattice of internal faces of an N³ grid of cubes
//! (6 N² (N + 1) triangles), generated.

use std::time::Instant;

use curvlod_curvature::{control_sphere, ControlSphereOptions, CurvatureField};

#[path = "../../../../crates/curvature/tests/common/heavy.rs"]
mod heavy;

/// FNV-1a over every per-vertex output of every scale.
fn digest(field: &CurvatureField) -> u64 {
    let mut h = 0xcbf29ce484222325u64;
    let mut eat = |x: u32| {
        for b in x.to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x100000001b3);
        }
    };
    for s in &field.scales {
        for v in 0..s.curvature.len() {
            eat(s.curvature[v].to_bits());
            eat(s.gf[v].to_bits());
            eat(s.count[v]);
            match s.planes[v] {
                Some(p) => {
                    for x in p.normal.to_array().into_iter().chain(p.point.to_array()) {
                        eat(x.to_bits());
                    }
                }
                None => eat(u32::MAX),
            }
        }
    }
    h
}

fn main() {
    let mut repeat = 5usize;
    let mut radii = vec![0.02, 0.05, 0.1];
    let mut cells_per_radius = None;
    let mut paths = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--repeat" {
            repeat = args
                .next()
                .and_then(|n| n.parse().ok())
                .expect("--repeat N");
        } else if a == "--radius" {
            radii = args
                .next()
                .and_then(|r| r.split(',').map(|x| x.parse().ok()).collect())
                .expect("--radius R,R,...");
        } else if a == "--cells-per-radius" {
            cells_per_radius = Some(
                args.next()
                    .and_then(|c| c.parse().ok())
                    .expect("--cells-per-radius C"),
            );
        } else {
            paths.push(a);
        }
    }
    let mut options = ControlSphereOptions::default();
    if let Some(c) = cells_per_radius {
        options = options.with_cells_per_radius(c);
    }
    for path in paths {
        let mesh = match path.strip_prefix("lattice:") {
            Some(n) => heavy::lattice(n.parse().expect("lattice:N")),
            None => curvlod_io::read(&path).expect("the mesh reads").mesh,
        };
        let mut times = Vec::new();
        let mut octree = Vec::new();
        let mut scales = vec![Vec::new(); radii.len()];
        let mut hash = 0;
        let mut voxels = String::new();
        for _ in 0..repeat {
            let start = Instant::now();
            let field = control_sphere(&mesh, &radii, &options).expect("the mesh is valid");
            times.push(start.elapsed().as_secs_f64());
            octree.push(field.octree_seconds);
            for (k, s) in field.scales.iter().enumerate() {
                scales[k].push(s.stats.seconds);
            }
            hash = digest(&field);
            voxels = format!(
                "{} voxels (estimate {}, budget {}){}",
                field.voxels,
                field.estimated_voxels,
                field.max_voxels,
                field
                    .warning()
                    .map(|w| format!("; {w}"))
                    .unwrap_or_default()
            );
        }
        let median = |v: &mut Vec<f64>| {
            v.sort_by(|a, b| a.total_cmp(b));
            v[v.len() / 2]
        };
        let per_scale: Vec<String> = scales
            .iter_mut()
            .map(|s| format!("{:.3}", median(s)))
            .collect();
        println!(
            "{path} ({} triangles): median {:.3} s (min {:.3}) over {repeat}; octree {:.3} s, scales {} s; digest {hash:016x}; {voxels}",
            mesh.triangle_count(),
            median(&mut times),
            times[0],
            median(&mut octree),
            per_scale.join(" / "),
        );
    }
}
