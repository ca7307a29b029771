//! The LOD bundle on arbitrary scenes (meshes, primitives, node transforms, children with
//! cycles and out-of-range indices) and levels: an error, or a scene whose GLB reads back.
#![no_main]

use arbitrary::Unstructured;
use curvlod_lod::{bundle, Levels, LodError, LodOptions};
use curvlod_metrics::MetricsOptions;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut u = Unstructured::new(data);
    let Ok(scene) = curvlod_fuzz::scene(&mut u) else {
        return;
    };
    let Ok(levels) = (|| -> arbitrary::Result<Levels> {
        let n = u.int_in_range(0..=4u8)?;
        let values = (0..n)
            .map(|_| Ok(f32::from(u.int_in_range(0..=255u8)?) / 200.0))
            .collect::<arbitrary::Result<Vec<f32>>>()?;
        Ok(if u.arbitrary::<bool>()? {
            Levels::Ratios(values)
        } else {
            Levels::MaxErrors(values.iter().map(|v| v / 10.0).collect())
        })
    })() else {
        return;
    };
    // Few samples: the target is about robustness, not the error values.
    let options = LodOptions::default().with_levels(levels).with_metrics(
        MetricsOptions::default()
            .with_samples(500)
            .with_edge_samples(500),
    );
    let Ok(out) = bundle::<LodError>(&scene, &options, &mut |_, _| Ok(None), &|_| {})
    else {
        return;
    };
    let glb = curvlod_io::glb_bytes(&out.scene);
    if out.scene.flatten().is_ok_and(|m| m.triangle_count() > 0) {
        curvlod_io::read_bytes("lod.glb", &glb).expect("the bundle's GLB reads back");
    }
});
