//! Section 5 of "Analysis of surface curvature for polygonal models": its sphere experiment, beside
//! its Table 5.1.
//!
//! A sphere of radius 0.5 (bounded by the unit cube, as in the paper), w1 = 0, w2 = 1, mean
//! and standard deviation of GF over the vertices at R = 0.1, 0.01 and 0.001. The two small
//! radii need exact mode: voxels with h ≤ R/10 would need depth 14 and 17. Voxel mode at the
//! same R = 0.1 and the prediction 1 − R/(8r) are printed too.
//!
//! Run: `cargo run --release -p curvlod-harness --bin paper_section5`

use curvlod_curvature::{control_sphere, ControlSphereOptions};
use curvlod_mesh::shapes;

fn main() {
    // 5 subdivisions: 10 242 vertices, edges about 0.017 long.
    let sphere = shapes::icosphere(0.5, 5);
    let paper = [
        (0.1, 0.4780, 0.0166),
        (0.01, 0.9998, 0.0005),
        (0.001, 1.0, 0.0),
    ];
    let radii: Vec<f64> = paper.iter().map(|p| p.0).collect();
    let exact = control_sphere(
        &sphere,
        &radii,
        &ControlSphereOptions::default().with_exact(true),
    )
    .expect("the sphere is a valid mesh");
    let voxels = control_sphere(&sphere, &[0.1], &ControlSphereOptions::default())
        .expect("the sphere is a valid mesh");
    println!("Table 5.1: mean GF (1 - curvature) on a sphere of radius 0.5, w1 = 0, w2 = 1");
    println!(
        "{:>7} | {:>9} {:>9} | {:>9} {:>9} {:>9} | {:>9} {:>9} | {:>11}",
        "R", "paper", "std", "exact", "std", "undef", "voxels", "std", "1 - R/(8r)"
    );
    for (k, &(r, p_mean, p_std)) in paper.iter().enumerate() {
        let e = &exact.scales[k].stats;
        let (v_mean, v_std) = if k == 0 {
            let v = &voxels.scales[0].stats;
            (format!("{:.4}", v.mean), format!("{:.4}", v.std))
        } else {
            ("-".into(), "-".into())
        };
        println!(
            "{:>7} | {:>9.4} {:>9.4} | {:>9.4} {:>9.4} {:>9} | {:>9} {:>9} | {:>11.4}",
            r,
            p_mean,
            p_std,
            e.mean,
            e.std,
            e.undefined,
            v_mean,
            v_std,
            1.0 - r / (8.0 * 0.5)
        );
    }
    println!();
    println!(
        "The R = 0.1 row differs because on-surface points on a sphere give 1 - GF = R/(8r) \
         = 0.025 exactly, so no voxel size reproduces the paper's 0.478; its smaller rows \
         come from voxels coarser than R (N < 3), which curvlod reports as undefined rather \
         than as a perfect fit, and below the edge length (0.017 here) the measure sees the \
         polyhedral cone at each vertex, not the sphere."
    );
}
