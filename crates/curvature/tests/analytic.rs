//! The measure on shapes with known answers (paper section 5 and CURVATURE.md's oracle).

use curvlod_curvature::{
    control_sphere, Combine, ControlSphereOptions, CurvatureError, CurvatureField, PointPlacement,
};
use curvlod_mesh::{shapes, Mesh, Vec3};

fn run(mesh: &Mesh, radii: &[f64]) -> CurvatureField {
    control_sphere(mesh, radii, &ControlSphereOptions::default()).unwrap()
}

fn mean(v: impl IntoIterator<Item = f64>) -> (f64, f64) {
    let v: Vec<f64> = v.into_iter().collect();
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / v.len() as f64;
    (m, var.sqrt())
}

#[test]
fn a_sphere_gives_r_over_8r_at_every_scale_and_gf_grows_as_r_shrinks() {
    let mesh = shapes::icosphere(0.5, 5);
    let radii = [0.05, 0.1, 0.2, 0.35, 0.5];
    let field = run(&mesh, &radii);
    let mut last_gf = f64::INFINITY;
    for (s, &r) in field.scales.iter().zip(&radii) {
        let (m, sd) = mean(s.curvature.iter().map(|&c| c as f64));
        let expect = r / (8.0 * 0.5);
        println!("R {r}: mean {m:.5} expect {expect:.5} rel {:.4} relstd {:.4} undefined {}", m / expect - 1.0, sd / m, s.stats.undefined);
        assert_eq!(s.stats.undefined, 0);
        assert!((m / expect - 1.0).abs() < 0.02, "R = {r}: {m} vs {expect}");
        assert!(sd / m < 0.02, "R = {r}: relative std {}", sd / m);
        assert!(s.stats.mean < last_gf, "GF must grow as R shrinks");
        last_gf = s.stats.mean;
    }
}
