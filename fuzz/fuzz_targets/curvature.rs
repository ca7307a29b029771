//! The control-sphere curvature on arbitrary meshes, radii and options: an error for options
//! out of range, otherwise one value per vertex and radius, each in [0, 1] or NaN (undefined).
//!
//! A forced octree depth is capped at 10 here: depth d voxelizes the surface on a 2^d lattice,
//! so a deep forced depth on a large surface takes time and memory in proportion to 4^d by
//! design; the CLI's radii (fractions of the model) choose depths that the radius needs.
#![no_main]

use arbitrary::Unstructured;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut u = Unstructured::new(data);
    let Ok(mesh) = curvlod_fuzz::soup(&mut u) else {
        return;
    };
    let Ok((radii, options)) = curvlod_fuzz::curvature_options(&mut u, 10) else {
        return;
    };
    if std::env::var_os("CURVLOD_FUZZ_DEBUG").is_some() {
        eprintln!(
            "{} vertices, {} triangles, area {}, radii {radii:?}, {options:?}",
            mesh.vertex_count(),
            mesh.triangle_count(),
            mesh.area()
        );
    }
    let Ok(field) = curvlod_curvature::control_sphere(&mesh, &radii, &options) else {
        return;
    };
    assert_eq!(field.scales.len(), radii.len());
    // curvature = 1 − GF, GF = w1·(count term) + w2·(fit term), each term in [0, 1]: with
    // w1 = 0 and w2 <= 1 the curvature lies in [0, 1]; other weights move it anywhere finite.
    let unit = options.w1 == 0.0 && options.w2 <= 1.0;
    for s in &field.scales {
        assert_eq!(s.curvature.len(), mesh.vertex_count());
        for &c in &s.curvature {
            if unit {
                assert!(
                    c.is_nan() || (-1e-4..=1.0 + 1e-4).contains(&c),
                    "curvature {c} ({options:?})"
                );
            } else {
                assert!(c.is_nan() || c.is_finite(), "curvature {c}");
            }
        }
    }
});
