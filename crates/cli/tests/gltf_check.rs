//! The GLBs `curvlod lod` writes, checked by real tools: the Khronos glTF-Validator (zero
//! errors) and Babylon.js, which implements MSFT_lod, in headless Chromium (every level
//! loads, coarsest to finest). Both live in tools/gltf-check (`npm ci` there; Chromium from
//! Debian's `chromium` package); `.ci/run` sets them up. Without them the test says what is
//! missing and passes, so that a fresh clone's `cargo test` works offline.

use std::path::Path;
use std::process::Command;

mod support;
use support::{missing_browser_tools, repo, shared, skip};

fn lod(input: &str, output: &Path, extra: &[&str]) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_curvlod"))
        .args(["lod", input, "-o"])
        .arg(output)
        .args(["--json", "--samples", "20000", "--screen-resolution", "0"])
        .args(extra)
        .output()
        .expect("curvlod runs");
    assert!(
        out.status.success(),
        "curvlod lod {input} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("--json prints JSON")
}

fn node(script: &str, args: &[&Path]) -> (bool, serde_json::Value, String) {
    let out = Command::new("node")
        .arg(repo().join("tools/gltf-check").join(script))
        .args(args)
        .output()
        .expect("node runs");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let first = stdout.lines().next().unwrap_or("null");
    let json = serde_json::from_str(first).unwrap_or(serde_json::Value::Null);
    (
        out.status.success(),
        json,
        format!("{stdout}{}", String::from_utf8_lossy(&out.stderr)),
    )
}

/// Checks one GLB with both tools; `levels` is the chain length of every LOD node.
fn check(glb: &Path, levels: usize, materials: usize) {
    let (ok, report, text) = node("validate.mjs", &[glb]);
    assert!(
        ok,
        "glTF-Validator found errors in {}: {text}",
        glb.display()
    );
    assert_eq!(report["errors"], 0, "{text}");

    let (ok, report, text) = node("babylon.mjs", &[glb]);
    assert!(ok, "Babylon.js failed on {}: {text}", glb.display());
    assert_eq!(
        report["msftLod"], true,
        "Babylon did not use MSFT_lod: {text}"
    );
    assert_eq!(
        report["levelsLoaded"].as_array().map(Vec::len),
        Some(levels),
        "Babylon reported other levels than the file holds: {text}"
    );
    let per_level: Vec<u64> = report["perLevel"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["triangles"].as_u64().unwrap())
        .collect();
    assert_eq!(per_level.len(), levels, "{text}");
    assert!(
        per_level.windows(2).all(|w| w[0] < w[1]),
        "each level Babylon loads must be finer than the last: {per_level:?}"
    );
    assert!(
        report["materials"].as_array().unwrap().len() >= materials,
        "materials lost: {text}"
    );
}

#[test]
fn lod_glbs_pass_the_validator_and_load_every_level_in_babylon() {
    if let Some(why) = missing_browser_tools(&[
        "gltf-validator",
        "babylonjs",
        "babylonjs-loaders",
        "playwright-core",
    ]) {
        skip(&format!(
            "skipping the glTF-Validator and Babylon.js check: {why}"
        ));
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let blob = dir.path().join("blob.glb");
    let report = lod("builtin:blob", &blob, &["--curvature-weight", "4"]);
    assert_eq!(report["meshes"][0]["levels"].as_array().unwrap().len(), 5);
    check(&blob, 5, 1);

    let split = dir.path().join("grid.glb");
    lod(
        "builtin:grid",
        &split,
        &["--ratios", "1,0.25,0.05", "--split"],
    );
    check(&split, 3, 1);
    for k in 0..3 {
        let level = dir.path().join(format!("grid_LOD{k}.glb"));
        let (ok, _, text) = node("validate.mjs", &[&level]);
        assert!(ok, "{text}");
    }

    let Some(shared) = shared() else {
        skip("skipping the textured glTF and OBJ inputs: ../shared/meshes not found");
        return;
    };
    let meshes = shared.join("meshes");
    for (input, materials) in [
        ("meshlab/sample/gltf/DamagedHelmet/DamagedHelmet.gltf", 1),
        ("trimesh/models/Duck.glb", 1),
        ("trimesh/models/CesiumMilkTruck.glb", 2),
        ("meshlab/sample/bunny10k_textured.obj", 1),
    ] {
        let path = meshes.join(input);
        let out = dir.path().join(format!(
            "{}.glb",
            Path::new(input).file_stem().unwrap().to_string_lossy()
        ));
        lod(path.to_str().unwrap(), &out, &["--ratios", "1,0.5,0.1"]);
        check(&out, 3, materials);
    }
}

/// `curvlod info FILE` reads the file back (whatever curvlod writes it reads).
fn reads_back(glb: &Path) {
    let out = Command::new(env!("CARGO_BIN_EXE_curvlod"))
        .arg("info")
        .arg(glb)
        .output()
        .expect("curvlod runs");
    assert!(
        out.status.success(),
        "curvlod cannot read back {}: {}",
        glb.display(),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn quantized_and_compressed_glbs_pass_the_validator_and_load_every_level() {
    if let Some(why) = missing_browser_tools(&[
        "gltf-validator",
        "babylonjs",
        "babylonjs-loaders",
        "playwright-core",
    ]) {
        skip(&format!(
            "skipping the glTF-Validator and Babylon.js check: {why}"
        ));
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for (name, flags) in [
        ("q", &["--quantize"][..]),
        ("c", &["--compress"][..]),
        ("qc", &["--quantize", "--compress"][..]),
    ] {
        let out = dir.path().join(format!("blob-{name}.glb"));
        let report = lod("builtin:blob", &out, flags);
        assert_eq!(report["quantized"], flags.contains(&"--quantize"));
        assert_eq!(report["compressed"], flags.contains(&"--compress"));
        check(&out, 5, 1);
        reads_back(&out);
        // The simplified GLB too.
        let simplified = dir.path().join(format!("blob-simplified-{name}.glb"));
        let status = Command::new(env!("CARGO_BIN_EXE_curvlod"))
            .args([
                "simplify",
                "builtin:blob",
                "--ratio",
                "0.2",
                "--quiet",
                "-o",
            ])
            .arg(&simplified)
            .args(flags)
            .status()
            .unwrap();
        assert!(status.success());
        let (ok, report, text) = node("validate.mjs", &[&simplified]);
        assert!(ok && report["errors"] == 0, "{text}");
        reads_back(&simplified);
    }

    let Some(shared) = shared() else {
        skip("skipping the textured glTF and OBJ inputs: ../shared/meshes not found");
        return;
    };
    let meshes = shared.join("meshes");
    for (input, materials) in [
        ("meshlab/sample/gltf/DamagedHelmet/DamagedHelmet.gltf", 1),
        ("trimesh/models/CesiumMilkTruck.glb", 2),
        ("meshlab/sample/bunny10k_textured.obj", 1),
    ] {
        let path = meshes.join(input);
        let out = dir.path().join(format!(
            "{}-qc.glb",
            Path::new(input).file_stem().unwrap().to_string_lossy()
        ));
        lod(
            path.to_str().unwrap(),
            &out,
            &[
                "--ratios",
                "1,0.5,0.1",
                "--quantize",
                "--compress",
                "--split",
            ],
        );
        check(&out, 3, materials);
        reads_back(&out);
    }
}
