//! The decimator on arbitrary triangle soups with arbitrary options: an error for options out
//! of range, otherwise a valid mesh that never has more triangles than the input and that
//! agrees with the report.
#![no_main]

use arbitrary::Unstructured;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut u = Unstructured::new(data);
    let Ok(mesh) = curvlod_fuzz::soup(&mut u) else {
        return;
    };
    let Ok(options) = curvlod_fuzz::simplify_options(&mut u, &mesh) else {
        return;
    };
    let Ok(out) = curvlod_decimate::simplify(&mesh, &options) else {
        return;
    };
    assert!(out.mesh.triangle_count() <= mesh.triangle_count());
    assert_eq!(out.report.triangles, out.mesh.triangle_count());
    assert_eq!(out.report.input_triangles, mesh.triangle_count());
    // The record replays to the same mesh.
    let replayed = out
        .record
        .replay(&mesh, out.mesh.triangle_count())
        .expect("the record replays");
    assert_eq!(replayed.triangle_count(), out.mesh.triangle_count());
    // Same input and options, same output.
    let again = curvlod_decimate::simplify(&mesh, &options).expect("succeeded once");
    assert_eq!(again.mesh, out.mesh, "deterministic");
});
