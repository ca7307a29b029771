//! The voxel budget: memory bounded by the mesh, coarsening explicit, and no change at all
//! where the budget allows the paper's lattice.

#[path = "common/heavy.rs"]
mod heavy;

use curvlod_curvature::{
    control_sphere, default_max_voxels, ControlSphereOptions, CurvatureError, CurvatureField,
};
use curvlod_mesh::shapes;

fn bits(field: &CurvatureField) -> Vec<(Vec<u32>, Vec<u32>)> {
    field
        .scales
        .iter()
        .map(|s| {
            (
                s.curvature.iter().map(|c| c.to_bits()).collect(),
                s.count.clone(),
            )
        })
        .collect()
}

fn with_budget(max_voxels: Option<u64>) -> ControlSphereOptions {
    ControlSphereOptions::default().with_max_voxels(max_voxels)
}

#[test]
fn the_default_budget_grows_with_the_mesh_and_is_capped() {
    assert_eq!(default_max_voxels(0), 1 << 20);
    assert_eq!(default_max_voxels(100), (1 << 20) + 102_400);
    assert_eq!(default_max_voxels(1_000_000), 1 << 22);
    assert!(default_max_voxels(2000) < default_max_voxels(3000));
}

#[test]
fn within_the_budget_nothing_changes() {
    let mesh = shapes::bumpy_blob(3);
    let radii = [0.05, 0.1];
    let default = control_sphere(&mesh, &radii, &ControlSphereOptions::default()).unwrap();
    let unbounded = control_sphere(&mesh, &radii, &with_budget(Some(u64::MAX))).unwrap();
    assert_eq!(default.coarsened, None);
    assert!(default.scales.iter().all(|s| !s.coarsened));
    assert_eq!(default.warning(), None);
    assert_eq!(bits(&default), bits(&unbounded));
    assert_eq!(default.scales[0].planes, unbounded.scales[0].planes);
    // The budget exactly at the estimate still fits.
    let exact = with_budget(Some(default.estimated_voxels + 1));
    assert_eq!(
        control_sphere(&mesh, &radii, &exact).unwrap().coarsened,
        None
    );
}

#[test]
fn over_the_budget_the_lattice_is_coarsened_explicitly() {
    let mesh = heavy::lattice(8);
    let radii = [0.05, 0.2];
    let wanted = control_sphere(&mesh, &radii, &with_budget(Some(u64::MAX))).unwrap();
    assert_eq!(wanted.coarsened, None);
    assert_eq!(wanted.scales[0].depth, Some(8));
    let budget = 200_000;
    let field = control_sphere(&mesh, &radii, &with_budget(Some(budget))).unwrap();
    let c = field
        .coarsened
        .expect("the lattice needs more than the budget");
    assert_eq!((c.wanted_depth, c.depth), (8, 6));
    assert_eq!(c.wanted_voxels, wanted.estimated_voxels);
    assert!(field.estimated_voxels <= budget);
    assert_eq!(field.max_voxels, budget);
    assert_eq!(field.scales[0].depth, Some(6));
    assert!(field.scales[0].coarsened);
    // R = 0.2 wants depth 6 anyway (h <= 0.02): untouched.
    assert_eq!(field.scales[1].depth, Some(6));
    assert!(!field.scales[1].coarsened);
    let warning = field.warning().expect("a coarsened field warns");
    assert!(
        warning.contains("R = 0.05") && !warning.contains("R = 0.2"),
        "{warning}"
    );
    assert!(
        warning.contains("depth 8") && warning.contains("depth 6"),
        "{warning}"
    );
    // Coarsened is the same as asking for that depth: the same lattice, the same numbers.
    let asked = ControlSphereOptions::default().with_depth(Some(6));
    let at6 = control_sphere(&mesh, &radii[..1], &asked).unwrap();
    let budgeted = control_sphere(&mesh, &radii[..1], &with_budget(Some(budget))).unwrap();
    assert_eq!(bits(&at6), bits(&budgeted));
}

#[test]
fn the_estimate_tracks_the_pieces_made() {
    for (name, mesh, radii) in [
        ("lattice", heavy::lattice(6), [0.05, 0.1]),
        ("soup", heavy::soup(40, 7), [0.05, 0.1]),
        ("blob", shapes::bumpy_blob(3), [0.05, 0.1]),
    ] {
        let f = control_sphere(&mesh, &radii, &ControlSphereOptions::default()).unwrap();
        let ratio = f.estimated_voxels as f64 / f.voxels as f64;
        assert!(
            (0.95..1.3).contains(&ratio),
            "{name}: estimate/actual {ratio}"
        );
    }
}

#[test]
fn a_soup_stays_within_the_default_budget() {
    let mesh = heavy::soup(100, 11);
    let field = control_sphere(&mesh, &[0.02, 0.05], &ControlSphereOptions::default()).unwrap();
    let budget = default_max_voxels(100);
    assert_eq!(field.max_voxels, budget);
    assert!(field.coarsened.is_some());
    assert!(field.estimated_voxels <= budget);
    assert!((field.voxels as u64) < budget + budget / 10);
    assert!(field
        .scales
        .iter()
        .all(|s| s.stats.undefined < s.curvature.len()));
}

#[test]
fn an_impossible_budget_is_a_clear_error() {
    let mesh = shapes::cube(1.0, 2);
    assert!(matches!(
        control_sphere(&mesh, &[0.1], &with_budget(Some(10))),
        Err(CurvatureError::BudgetTooSmall { max_voxels: 10, .. })
    ));
    let deep = ControlSphereOptions::default()
        .with_depth(Some(9))
        .with_max_voxels(Some(100_000));
    let err = control_sphere(&mesh, &[0.1], &deep).unwrap_err();
    assert!(
        matches!(err, CurvatureError::OverBudget { depth: 9, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("budget of 100000"), "{err}");
}

/// A fuzz find (fuzz/regressions/curvature/crash-0ab60a81…): a model whose area underflows f32
/// (sides of 1e-20), far smaller than its balls (radius 1 in model units), with a tiny
/// `cells_per_radius` and a budget, once shifted a row index by more than 63 bits, and then
/// overflowed the AVX2 kernels' integer sums (a ball that wide reached the padding). Every
/// value must be defined or NaN, and nothing may panic.
#[test]
fn a_ball_far_wider_than_a_degenerate_model_is_measured() {
    let mesh = curvlod_mesh::Mesh::from_triangles(
        vec![
            curvlod_mesh::Vec3::new(0.0, 0.0, 0.0),
            curvlod_mesh::Vec3::new(1.0e-20, 0.0, 0.0),
            curvlod_mesh::Vec3::new(0.0, 1.0e-20, 0.0),
        ],
        vec![[0, 1, 2]],
    )
    .expect("a tiny triangle is a valid mesh");
    let options = ControlSphereOptions::default()
        .with_w1(1.63)
        .with_w2(2.35e-38)
        .with_cells_per_radius(2.1e-41)
        .with_absolute(true)
        .with_max_voxels(Some(38_808));
    let field = control_sphere(&mesh, &[1.076, 0.113], &options).expect("valid options");
    for s in &field.scales {
        assert!(s.curvature.iter().all(|c| c.is_nan() || c.is_finite()));
    }
}
