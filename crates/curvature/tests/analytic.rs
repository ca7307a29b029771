//! The measure on shapes with known answers (section 5 of "Analysis of surface curvature for
//! polygonal models", and the oracles of docs/curvature.md).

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
        assert_eq!(s.stats.undefined, 0);
        assert!((m / expect - 1.0).abs() < 0.02, "R = {r}: {m} vs {expect}");
        assert!(sd / m < 0.02, "R = {r}: relative std {}", sd / m);
        assert!(s.stats.mean < last_gf, "GF must grow as R shrinks");
        last_gf = s.stats.mean;
    }
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// A plane patch: the vertices at least `margin` from the border.
fn interior(mesh: &Mesh, margin: f32) -> Vec<usize> {
    let b = mesh.bounding_box().unwrap();
    (0..mesh.vertex_count())
        .filter(|&v| {
            let p = mesh.positions()[v];
            let lo = p - b.min;
            let hi = b.max - p;
            lo.x >= margin && lo.y >= margin && hi.x >= margin && hi.y >= margin
        })
        .collect()
}

#[test]
fn a_plane_scores_zero_axis_aligned_and_tilted() {
    let flat = shapes::grid(24, 24);
    let field = run(&flat, &[0.1, 0.2]);
    let inner = interior(&flat, 0.21);
    assert!(inner.len() > 50);
    for s in &field.scales {
        for &v in &inner {
            assert_eq!(s.curvature[v], 0.0, "axis-aligned vertex {v}");
        }
    }
    // Tilted about an oblique axis: the points stay on the plane up to the lattice snapping.
    let axis = Vec3::new(1.0, 2.0, 3.0).normalize();
    let rot = glam::Quat::from_axis_angle(axis, 0.7);
    let mut tilted = flat.clone();
    tilted.transform(|p| rot * p, |n| rot * n);
    let field = run(&tilted, &[0.1, 0.2]);
    for s in &field.scales {
        let worst = inner
            .iter()
            .map(|&v| s.curvature[v].abs())
            .fold(0.0, f32::max);
        assert!(worst < 1e-5, "tilted plane: {worst}");
    }
    // Cell centres are not on the tilted plane: the paper's variant is not flat (the noise
    // floor docs/curvature.md measures, about 0.39·h/R).
    let centers = control_sphere(
        &tilted,
        &[0.1],
        &ControlSphereOptions::default().with_points(PointPlacement::Centers),
    )
    .unwrap();
    let (m, _) = mean(inner.iter().map(|&v| centers.scales[0].curvature[v] as f64));
    assert!(m > 0.01, "centres on a tilted plane: {m}");
}

#[test]
fn a_cylinder_gives_0_1034_r_over_r() {
    let radius = 0.3;
    let mesh = shapes::cylinder(radius, 1.0, 64, 160);
    let radii = [0.03, 0.06];
    let field = run(&mesh, &radii);
    for (s, &r) in field.scales.iter().zip(&radii) {
        let side: Vec<usize> = (0..mesh.vertex_count())
            .filter(|&v| {
                let p = mesh.positions()[v];
                let rho = (p.x * p.x + p.y * p.y).sqrt();
                (rho - radius).abs() < 1e-4 && p.z.abs() < 0.5 - r as f32 - 0.02
            })
            .collect();
        assert!(side.len() > 1000);
        let (m, _) = mean(side.iter().map(|&v| s.curvature[v] as f64));
        let expect = 0.1034 * r / radius as f64;
        assert!((m / expect - 1.0).abs() < 0.03, "R = {r}: {m} vs {expect}");
    }
}

/// A cube on [0, 1]³ whose top face (z = 1) is split by its centre and its 4 edge midpoints
/// (the paper's "cube with 5 extra vertices"); the side faces take the midpoints too, so the
/// mesh stays watertight. Returns the mesh, the 8 corners, the centre and the 4 midpoints.
fn subdivided_cube() -> (Mesh, Vec<u32>, u32, [u32; 4]) {
    let mut p = Vec::new();
    for k in 0..8 {
        p.push(Vec3::new(
            (k & 1) as f32,
            ((k >> 1) & 1) as f32,
            ((k >> 2) & 1) as f32,
        ));
    }
    // Top corners 4 (0,0,1), 5 (1,0,1), 7 (1,1,1), 6 (0,1,1); midpoints between them.
    p.push(Vec3::new(0.5, 0.5, 1.0)); // 8: centre
    p.push(Vec3::new(0.5, 0.0, 1.0)); // 9: 4-5
    p.push(Vec3::new(1.0, 0.5, 1.0)); // 10: 5-7
    p.push(Vec3::new(0.5, 1.0, 1.0)); // 11: 7-6
    p.push(Vec3::new(0.0, 0.5, 1.0)); // 12: 6-4
    let mut t: Vec<[u32; 3]> = vec![
        // bottom z = 0
        [0, 2, 3],
        [0, 3, 1],
    ];
    // Top: a fan around the centre through corners and midpoints, counter-clockwise from +z.
    let ring = [4, 9, 5, 10, 7, 11, 6, 12];
    for i in 0..8 {
        t.push([8, ring[i], ring[(i + 1) % 8]]);
    }
    // Sides, each a fan from its top midpoint: (bottom a, bottom b, top b, mid, top a).
    for (a, b, ta, tb, m) in [
        (0, 1, 4, 5, 9),
        (1, 3, 5, 7, 10),
        (3, 2, 7, 6, 11),
        (2, 0, 6, 4, 12),
    ] {
        t.push([m, ta, a]);
        t.push([m, a, b]);
        t.push([m, b, tb]);
    }
    let mesh = Mesh::from_triangles(p, t).unwrap();
    assert!(mesh.topology_report().watertight);
    (mesh, (0..8).collect(), 8, [9, 10, 11, 12])
}

#[test]
fn a_cubes_corners_agree_bit_for_bit_and_its_face_centres_are_flat() {
    let cube = shapes::cube(1.0, 2);
    let corners: Vec<usize> = (0..cube.vertex_count())
        .filter(|&v| cube.positions()[v].abs().cmpeq(Vec3::splat(0.5)).all())
        .collect();
    let centres: Vec<usize> = (0..cube.vertex_count())
        .filter(|&v| {
            let a = cube.positions()[v].abs();
            a.cmpeq(Vec3::ZERO).bitmask().count_ones() == 2
        })
        .collect();
    assert_eq!((corners.len(), centres.len()), (8, 6));
    for r in [0.1, 0.25] {
        let s = &run(&cube, &[r]).scales[0];
        let c0 = s.curvature[corners[0]];
        assert!(c0 > 0.05);
        for &v in &corners {
            assert_eq!(
                s.curvature[v].to_bits(),
                c0.to_bits(),
                "R = {r}, corner {v}"
            );
        }
        for &v in &centres {
            assert_eq!(s.curvature[v], 0.0, "R = {r}, face centre {v}");
        }
    }
    // docs/curvature.md's numbers at R = 0.1: an edge 0.160, a corner 0.150 (w1 = 0); with the
    // count term a corner (N/OptPlane 0.433) ranks above an edge (0.707).
    let edge = (0..cube.vertex_count())
        .find(|&v| {
            cube.positions()[v]
                .abs()
                .cmpeq(Vec3::ZERO)
                .bitmask()
                .count_ones()
                == 1
        })
        .unwrap();
    let s = &run(&cube, &[0.1]).scales[0];
    assert!(
        (s.curvature[edge] - 0.160).abs() < 0.005,
        "edge {}",
        s.curvature[edge]
    );
    assert!(
        (s.curvature[corners[0]] - 0.150).abs() < 0.005,
        "corner {}",
        s.curvature[corners[0]]
    );
    let counted = control_sphere(
        &cube,
        &[0.1],
        &ControlSphereOptions::default().with_w1(0.5).with_w2(0.5),
    )
    .unwrap();
    let c = &counted.scales[0].curvature;
    assert!(
        c[corners[0]] > c[edge],
        "corner {} edge {}",
        c[corners[0]],
        c[edge]
    );
}

#[test]
fn a_cube_with_one_face_subdivided_keeps_its_corners_and_its_flat_centre() {
    let (mesh, corners, centre, mids) = subdivided_cube();
    let s = &run(&mesh, &[0.1]).scales[0];
    assert_eq!(s.curvature[centre as usize], 0.0);
    let c0 = s.curvature[0];
    for &v in &corners {
        assert_eq!(
            s.curvature[v as usize].to_bits(),
            c0.to_bits(),
            "corner {v}"
        );
    }
    // Mirror images agree bit for bit; the x ↔ y swap reorders a few sums, so to rounding.
    let m = mids.map(|v| s.curvature[v as usize]);
    assert_eq!(m[0].to_bits(), m[2].to_bits());
    assert_eq!(m[1].to_bits(), m[3].to_bits());
    assert!((m[0] - m[1]).abs() < 1e-6, "{m:?}");
}

#[test]
fn a_bottles_flat_base_and_straight_neck_score_below_its_shoulder() {
    // Profile: body radius 0.3 up to z = 0.5, a shoulder (a half-cosine) down to the neck
    // radius 0.15 by z = 0.62, a straight neck to z = 1. At R = 0.1 the neck alone would score
    // 0.1034 · R/r = 0.069.
    let profile = |z: f32| {
        if z <= 0.5 {
            0.3
        } else if z >= 0.62 {
            0.15
        } else {
            let t = (z - 0.5) / 0.12;
            0.15 + 0.15 * (0.5 + 0.5 * (std::f32::consts::PI * t).cos())
        }
    };
    let mesh = shapes::revolution(profile, 0.0, 1.0, 200, 96);
    let r = 0.1;
    let s = &run(&mesh, &[r]).scales[0];
    let class = |pick: &dyn Fn(Vec3) -> bool| {
        let v: Vec<f64> = (0..mesh.vertex_count())
            .filter(|&v| pick(mesh.positions()[v]))
            .map(|v| s.curvature[v] as f64)
            .collect();
        assert!(!v.is_empty());
        mean(v).0
    };
    let base = class(&|p| p.z == 0.0 && p.truncate().length() < 0.3 - r as f32 - 0.02);
    let neck = class(&|p| p.z > 0.62 + r as f32 + 0.02 && p.z < 1.0 - r as f32 - 0.02);
    let shoulder = class(&|p| p.z > 0.5 && p.z < 0.62);
    assert!(
        base < shoulder && neck < shoulder,
        "base {base} neck {neck} shoulder {shoulder}"
    );
}

/// g(k1, k2): the mean over the unit disc of |k1 x² + k2 y² − (k1 + k2)/4| / 2, by a polar
/// midpoint rule.
fn g(k1: f64, k2: f64) -> f64 {
    let (nr, nt) = (200, 256);
    let mut sum = 0.0;
    for i in 0..nr {
        let rho = (i as f64 + 0.5) / nr as f64;
        for j in 0..nt {
            let t = std::f64::consts::TAU * (j as f64 + 0.5) / nt as f64;
            let (x, y) = (rho * t.cos(), rho * t.sin());
            sum += (k1 * x * x + k2 * y * y - (k1 + k2) / 4.0).abs() / 2.0 * rho;
        }
    }
    sum / (nr * nt) as f64 * 2.0
}

fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && v[idx[j + 1]] == v[idx[i]] {
            j += 1;
        }
        for &k in &idx[i..=j] {
            r[k] = (i + j) as f64 / 2.0;
        }
        i = j + 1;
    }
    r
}

fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let (ma, _) = mean(a.iter().copied());
    let (mb, _) = mean(b.iter().copied());
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma) * (x - ma)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb) * (y - mb)).sum();
    cov / (va * vb).sqrt()
}

#[test]
fn on_a_torus_the_ranking_follows_r_times_g() {
    let (major, minor) = (0.35f64, 0.15f64);
    let mesh = shapes::torus(major as f32, minor as f32, 160, 64);
    let r = 0.03;
    let s = &run(&mesh, &[r]).scales[0];
    let mut measured = Vec::new();
    let mut predicted = Vec::new();
    for (v, p) in mesh.positions().iter().enumerate() {
        let rho = (p.x as f64).hypot(p.y as f64);
        let cos_v = (rho - major) / minor;
        let k1 = 1.0 / minor;
        let k2 = cos_v / (major + minor * cos_v);
        measured.push(s.curvature[v] as f64);
        predicted.push(r * g(k1, k2));
    }
    let rho = pearson(&ranks(&measured), &ranks(&predicted));
    assert!(rho >= 0.75, "Spearman {rho}");
}

#[test]
fn g_reproduces_the_sphere_and_cylinder_constants() {
    assert!((g(2.0, 2.0) - 0.25).abs() < 1e-3);
    assert!((g(1.0, 0.0) - 0.1034).abs() < 1e-3);
}

#[test]
fn bad_input_is_a_clear_error() {
    let cube = shapes::cube(1.0, 1);
    let o = ControlSphereOptions::default();
    for r in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            control_sphere(&cube, &[r], &o),
            Err(CurvatureError::BadRadius(_))
        ));
    }
    assert_eq!(
        control_sphere(&cube, &[], &o),
        Err(CurvatureError::NoRadius)
    );
    let points = Mesh::from_triangles(vec![Vec3::ZERO, Vec3::X], vec![]).unwrap();
    assert_eq!(
        control_sphere(&points, &[0.1], &o),
        Err(CurvatureError::NoTriangles)
    );
    let flat = Mesh::from_triangles(
        vec![Vec3::ZERO, Vec3::X, Vec3::new(2.0, 0.0, 0.0), Vec3::Y],
        vec![[0, 1, 2], [3, 3, 0]],
    )
    .unwrap();
    assert_eq!(
        control_sphere(&flat, &[0.1], &o),
        Err(CurvatureError::AllDegenerate(2))
    );
    assert!(matches!(
        control_sphere(&cube, &[1e-6], &o),
        Err(CurvatureError::TooDeep { .. })
    ));
    let bad_w = ControlSphereOptions::default().with_w1(-1.0);
    assert!(matches!(
        control_sphere(&cube, &[0.1], &bad_w),
        Err(CurvatureError::BadWeights { .. })
    ));
}

#[test]
fn too_few_points_are_undefined_not_perfect() {
    // A tiny triangle far from the rest: with R below its size nothing else is near.
    let mut p = shapes::grid(4, 4).positions().to_vec();
    let base = p.len() as u32;
    p.extend([
        Vec3::new(3.0, 3.0, 3.0),
        Vec3::new(3.001, 3.0, 3.0),
        Vec3::new(3.0, 3.001, 3.0),
    ]);
    let mut t = shapes::grid(4, 4).triangles().to_vec();
    t.push([base, base + 1, base + 2]);
    let mesh = Mesh::from_triangles(p, t).unwrap();
    let s = &run(&mesh, &[0.02]).scales[0];
    let v = base as usize;
    assert!(s.count[v] < 3);
    assert!(s.is_undefined(v) && s.curvature[v].is_nan() && s.gf[v].is_nan());
    assert_eq!(s.stats.undefined, 3);
}

#[test]
fn the_output_is_the_same_bit_for_bit_on_one_and_three_threads() {
    let mesh = shapes::bumpy_blob(3);
    let radii = [0.05, 0.1];
    let on = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| run(&mesh, &radii))
    };
    let (a, b) = (on(1), on(3));
    for (x, y) in a.scales.iter().zip(&b.scales) {
        assert_eq!(bits(&x.curvature), bits(&y.curvature));
        assert_eq!(x.count, y.count);
        assert_eq!(x.planes, y.planes);
    }
}

#[test]
fn voxel_mode_converges_to_exact_mode_as_h_shrinks() {
    let mesh = shapes::bumpy_blob(3);
    let r = 0.1;
    let exact = control_sphere(
        &mesh,
        &[r],
        &ControlSphereOptions::default().with_exact(true),
    )
    .unwrap();
    let e = &exact.scales[0].curvature;
    let mut errors = Vec::new();
    for cells in [4.0, 8.0, 16.0, 32.0] {
        let o = ControlSphereOptions::default().with_cells_per_radius(cells);
        let v = &control_sphere(&mesh, &[r], &o).unwrap().scales[0].curvature;
        let err = v
            .iter()
            .zip(e)
            .map(|(a, b)| (a - b).abs() as f64)
            .sum::<f64>()
            / e.iter().map(|&b| b as f64).sum::<f64>();
        errors.push(err);
    }
    assert!(errors.windows(2).all(|w| w[1] < w[0]), "{errors:?}");
    assert!(errors[3] < 0.02, "{errors:?}");
}

#[test]
fn exact_mode_gives_r_over_8r_on_a_sphere() {
    let mesh = shapes::icosphere(0.5, 4);
    let o = ControlSphereOptions::default().with_exact(true);
    let field = control_sphere(&mesh, &[0.1, 0.3], &o).unwrap();
    for s in &field.scales {
        let (m, _) = mean(s.curvature.iter().map(|&c| c as f64));
        let expect = s.relative_radius / 4.0;
        assert!(
            (m / expect - 1.0).abs() < 0.02,
            "R = {}: {m} vs {expect}",
            s.relative_radius
        );
    }
}

#[test]
fn importance_spans_zero_to_one_and_ignores_undefined_vertices() {
    let mesh = shapes::cube(1.0, 4);
    let field = run(&mesh, &[0.05, 0.2]);
    for combine in [Combine::Max, Combine::Mean] {
        let w = field.importance(combine);
        assert_eq!(w.len(), mesh.vertex_count());
        assert!(w.iter().all(|&x| (0.0..=1.0).contains(&x)));
        let top = w.iter().cloned().fold(0.0, f32::max);
        assert!((top - 1.0).abs() < 1e-6 || combine == Combine::Mean);
        // Face interiors are flat at every scale.
        let centre = (0..mesh.vertex_count())
            .find(|&v| {
                mesh.positions()[v]
                    .abs()
                    .cmpeq(Vec3::ZERO)
                    .bitmask()
                    .count_ones()
                    == 2
            })
            .unwrap();
        assert_eq!(w[centre], 0.0);
    }
}
