//! End-to-end tests of the `curvlod` binary: exit codes, error messages, JSON output, and the
//! rule that an output never overwrites its input.

use std::path::Path;
use std::process::{Command, Output};

fn curvlod(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_curvlod"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn info_on_a_builtin_shape_reports_its_topology_as_json() {
    let o = curvlod(&["info", "builtin:torus", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let info: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(info["triangles"], 9216);
    assert_eq!(info["genus"], 1);
    assert_eq!(info["euler_characteristic"], 0);
    assert_eq!(info["watertight"], true);
    assert_eq!(info["boundary_edges"], 0);
    // The 7-vertex torus: no simplification keeping the handle goes below 14 triangles.
    assert_eq!(info["triangle_floor"], 14);
}

#[test]
fn usage_errors_exit_with_2() {
    assert_eq!(curvlod(&[]).status.code(), Some(2));
    assert_eq!(curvlod(&["info"]).status.code(), Some(2));
    assert_eq!(curvlod(&["frobnicate"]).status.code(), Some(2));
    assert_eq!(
        curvlod(&["simplify", "builtin:blob", "-o", "x.ply"])
            .status
            .code(),
        Some(2),
        "simplify needs a target"
    );
}

#[test]
fn a_bad_file_exits_with_1_and_names_the_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.obj");
    std::fs::write(&path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n").unwrap();
    let o = curvlod(&["info", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("bad.obj") && e.contains("line 4"), "{e}");
    let missing = curvlod(&["info", "/nonexistent/mesh.ply"]);
    assert_eq!(missing.status.code(), Some(1));
    assert!(stderr(&missing).contains("/nonexistent/mesh.ply"));
    let unknown = curvlod(&["info", "builtin:teapot"]);
    assert_eq!(unknown.status.code(), Some(1));
    assert!(stderr(&unknown).contains("blob"), "lists the built-ins");
}

#[test]
fn an_output_never_overwrites_the_input() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("sphere.ply");
    let o = curvlod(&[
        "simplify",
        "builtin:sphere",
        "-o",
        input.to_str().unwrap(),
        "--ratio",
        "0.5",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let before = std::fs::read(&input).unwrap();
    for args in [
        vec![
            "simplify",
            input.to_str().unwrap(),
            "-o",
            input.to_str().unwrap(),
            "--ratio",
            "0.5",
        ],
        vec![
            "lod",
            input.to_str().unwrap(),
            "-o",
            input.to_str().unwrap(),
        ],
    ] {
        let o = curvlod(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        assert!(stderr(&o).contains("overwrite"), "{}", stderr(&o));
    }
    assert_eq!(std::fs::read(&input).unwrap(), before);
}

#[test]
fn simplify_reaches_its_target_and_writes_every_format() {
    let dir = tempfile::tempdir().unwrap();
    for ext in ["ply", "obj", "glb"] {
        let out = dir.path().join(format!("blob.{ext}"));
        let o = curvlod(&[
            "simplify",
            "builtin:blob",
            "-o",
            out.to_str().unwrap(),
            "--triangles",
            "2000",
            "--json",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(report["triangles"], 2000, "{report}");
        let back = curvlod(&["info", out.to_str().unwrap(), "--json"]);
        let info: serde_json::Value = serde_json::from_slice(&back.stdout).unwrap();
        assert_eq!(info["triangles"], 2000);
        assert_eq!(info["genus"], 0, "the blob stays a closed sphere");
    }
    // No temporary files are left beside the outputs.
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.iter().all(|n| Path::new(n)
            .extension()
            .is_some_and(|e| e == "ply" || e == "obj" || e == "glb" || e == "mtl")),
        "{names:?}"
    );
}

#[test]
fn outputs_are_readable_by_others() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("grid.ply");
    let o = curvlod(&[
        "simplify",
        "builtin:grid",
        "-o",
        out.to_str().unwrap(),
        "--ratio",
        "0.5",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(&out).unwrap().permissions().mode();
        assert_eq!(
            mode & 0o044,
            0o044,
            "mode {mode:o}: a mesh file is not a secret"
        );
    }
}

#[test]
fn quiet_prints_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cube.glb");
    let o = curvlod(&[
        "lod",
        "builtin:cube",
        "-o",
        out.to_str().unwrap(),
        "--quiet",
        "--ratios",
        "1,0.5",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o.stdout.is_empty() && o.stderr.is_empty());
}

#[test]
fn a_mesh_of_degenerate_triangles_only_is_refused_alike_by_every_command() {
    // draco's degenerate_mesh.obj: three coincident vertices, one triangle.
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("degenerate.obj");
    std::fs::write(&input, "v 0 0 0\nv 0 0 0\nv 0 0 0\nf 3 2 1\n").unwrap();
    let input = input.to_str().unwrap();
    let out = dir.path().join("out.glb");
    let out = out.to_str().unwrap();
    let ply = dir.path().join("out.ply");
    let ply = ply.to_str().unwrap();
    let runs = [
        curvlod(&["simplify", input, "-o", out, "--ratio", "0.1"]),
        curvlod(&["lod", input, "-o", out]),
        curvlod(&["curvature", input, "--radius", "0.05", "-o", ply]),
    ];
    let messages: Vec<String> = runs
        .iter()
        .map(|o| {
            assert_eq!(o.status.code(), Some(1), "{}", stderr(o));
            stderr(o)
        })
        .collect();
    assert!(messages[0].contains("degenerate.obj"), "{}", messages[0]);
    assert!(
        messages[0].contains("degenerate (zero area)"),
        "{}",
        messages[0]
    );
    assert!(messages.iter().all(|m| m == &messages[0]), "{messages:?}");
    assert!(!Path::new(out).exists() && !Path::new(ply).exists());
    // `info` still describes it.
    let o = curvlod(&["info", input, "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn the_guided_preset_runs_on_simplify_lod_and_compare_and_refuses_its_own_settings() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("blob.ply");
    let o = curvlod(&[
        "simplify",
        "builtin:blob",
        "-o",
        out.to_str().unwrap(),
        "--triangles",
        "2000",
        "--guided",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["triangles"], 2000, "{report}");
    assert_eq!(report["curvature_weight"], 4.0, "{report}");
    let glb = dir.path().join("blob.glb");
    let o = curvlod(&[
        "lod",
        "builtin:blob",
        "-o",
        glb.to_str().unwrap(),
        "--ratios",
        "1,0.25",
        "--guided",
        "--samples",
        "2000",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let cmp = dir.path().join("cmp");
    let o = curvlod(&[
        "compare",
        "builtin:blob",
        "--ratio",
        "0.1",
        "--guided",
        "--samples",
        "2000",
        "--screen-resolution",
        "32",
        "--out",
        cmp.to_str().unwrap(),
        "--json",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // The preset's λ, radius and lattice, as the report states them.
    assert_eq!(report["curvature_weight"], 4.0, "{report}");
    assert_eq!(report["radii"], serde_json::json!([0.05]), "{report}");
    let guidance = report["guidance"].as_str().unwrap();
    assert!(guidance.starts_with("cost"), "{guidance}");
    assert!(guidance.contains("5 cells per radius"), "{guidance}");
    let methods: Vec<&str> = report["results"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["method"].as_str().unwrap())
        .collect();
    assert_eq!(methods, ["curvlod-plain", "curvlod-curvature"]);
    // The preset is its own λ and radii: given with them, it is a usage error.
    for extra in [["--curvature-weight", "2"], ["--radius", "0.1"]] {
        let mut args = vec![
            "simplify",
            "builtin:blob",
            "-o",
            out.to_str().unwrap(),
            "--triangles",
            "2000",
            "--guided",
        ];
        args.extend(extra);
        assert_eq!(curvlod(&args).status.code(), Some(2), "{extra:?}");
    }
}

#[test]
fn guidance_options_out_of_range_or_out_of_place_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("blob.ply");
    let o = curvlod(&[
        "simplify",
        "builtin:blob",
        "-o",
        out.to_str().unwrap(),
        "--ratio",
        "0.5",
        "--curvature-weight",
        "1",
        "--lock-curved",
        "200",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--lock-curved"), "{}", stderr(&o));
    let glb = dir.path().join("blob.glb");
    let o = curvlod(&[
        "lod",
        "builtin:blob",
        "-o",
        glb.to_str().unwrap(),
        "--curvature-weight",
        "1",
        "--guidance",
        "quadric",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--guidance"), "{}", stderr(&o));
    assert!(!glb.exists());
}

#[test]
fn a_curvature_glb_shows_its_colours_on_a_matte_material() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sphere.glb");
    let o = curvlod(&[
        "curvature",
        "builtin:sphere",
        "--radius",
        "0.1",
        "-o",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(&out).unwrap();
    // GLB: a 12-byte header, then the JSON chunk's length, its type, and the JSON.
    let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let json: serde_json::Value = serde_json::from_slice(&bytes[20..20 + len]).unwrap();
    let materials = json["materials"].as_array().unwrap();
    assert_eq!(materials.len(), 1, "{json}");
    assert_eq!(
        materials[0]["pbrMetallicRoughness"]["metallicFactor"], 0.0,
        "glTF's default material is fully metallic and shows vertex colours black: {json}"
    );
    for primitive in json["meshes"][0]["primitives"].as_array().unwrap() {
        assert_eq!(primitive["material"], 0, "{json}");
        assert!(primitive["attributes"]["COLOR_0"].is_number(), "{json}");
    }
    // And it reads back.
    let o = curvlod(&["info", out.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// The unit sphere with 30 separate triangles of side 1e-3 beside it, as OBJ in `dir`.
fn sphere_with_specks(dir: &std::path::Path) -> std::path::PathBuf {
    let sphere = dir.join("sphere.obj");
    let o = curvlod(&[
        "simplify",
        "builtin:sphere",
        "-o",
        sphere.to_str().unwrap(),
        "--ratio",
        "1",
        "--no-attributes",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // 30 separate triangles of side 1e-3 beside the unit sphere.
    let mut text = std::fs::read_to_string(&sphere).unwrap();
    let vertices = text.lines().filter(|l| l.starts_with("v ")).count();
    for i in 0..30 {
        let x = 2.0 + 0.1 * i as f32;
        text += &format!("v {x} 0 0\nv {} 0 0\nv {x} 0.001 0\n", x + 0.001);
        let n = vertices + 3 * i;
        text += &format!("f {} {} {}\n", n + 1, n + 2, n + 3);
    }
    let specks = dir.join("specks.obj");
    std::fs::write(&specks, text).unwrap();
    specks
}

#[test]
fn the_ladder_prunes_specks_says_which_stages_it_used_and_refuses_unknown_stages() {
    let dir = tempfile::tempdir().unwrap();
    let specks = sphere_with_specks(dir.path());
    let out = dir.path().join("out.obj");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "simplify",
            specks.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--ratio",
            "0.01",
            "--json",
        ];
        args.extend_from_slice(extra);
        let o = curvlod(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let strict = run(&[]);
    assert_eq!(strict["relaxed"], serde_json::json!([]), "{strict}");
    assert_eq!(strict["pruned"]["components"], 0);
    // Stopped short: a sphere and 30 lone triangles need at least 2 + 30 triangles.
    let floor = &strict["topology_floor"];
    assert_eq!(floor["components"], 31, "{strict}");
    assert_eq!(floor["holes"], 30, "{strict}");
    assert_eq!(floor["triangles"], 32, "{strict}");
    let text = curvlod(&[
        "simplify",
        specks.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--ratio",
        "0.01",
    ]);
    assert!(
        String::from_utf8_lossy(&text.stdout).contains("needs at least 32 triangles"),
        "{}",
        String::from_utf8_lossy(&text.stdout)
    );
    let auto = run(&["--seams", "auto"]);
    let target = auto["target_triangles"].as_u64().unwrap();
    assert!(auto["triangles"].as_u64().unwrap() <= target + 1, "{auto}");
    assert_eq!(auto["pruned"]["components"], 30, "{auto}");
    assert_eq!(auto["relaxed"][0]["stage"], "prune", "{auto}");
    // Within one triangle of the target (a two-triangle collapse would overshoot): the floor
    // is the pruned output's, the sphere alone.
    assert_eq!(auto["topology_floor"]["components"], 1, "{auto}");
    let back = curvlod(&["info", out.to_str().unwrap(), "--json"]);
    let info: serde_json::Value = serde_json::from_slice(&back.stdout).unwrap();
    assert_eq!(info["components"], 1, "{info}");
    // An explicit ladder without pruning keeps the specks.
    let turn = run(&["--ladder", "turn,border"]);
    assert_eq!(turn["pruned"]["components"], 0, "{turn}");
    let o = curvlod(&[
        "simplify",
        specks.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--ratio",
        "0.1",
        "--ladder",
        "sloppy",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn lod_takes_the_ladder_too_and_its_coarsest_level_says_which_stages_it_needed() {
    let dir = tempfile::tempdir().unwrap();
    let specks = sphere_with_specks(dir.path());
    let out = dir.path().join("chain.glb");
    // The coarsest level's stages, and its components as `info` reads them back.
    let run = |extra: &[&str]| {
        let mut args = vec![
            "lod",
            specks.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--ratios",
            "1,0.01",
            "--split",
            "--json",
            "--quiet",
        ];
        args.extend_from_slice(extra);
        let o = curvlod(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let level = report["meshes"][0]["levels"][1].clone();
        let coarsest = dir.path().join("chain_LOD1.glb");
        let o = curvlod(&["info", coarsest.to_str().unwrap(), "--json"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let info: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let run = report["meshes"][0]["run"].clone();
        (level, info["components"].as_u64().unwrap(), run)
    };
    // The default (`--seams auto`) climbs seams, prune: the specks go.
    let (level, components, _) = run(&[]);
    assert_eq!(level["relaxed"], serde_json::json!(["prune"]), "{level}");
    assert_eq!(components, 1, "{level}");
    // A ladder without pruning keeps them, and says it needed no stage; the run stops short
    // and says what the 31 pieces need at least.
    let (level, components, summary) = run(&["--ladder", "seams,turn"]);
    assert_eq!(level["relaxed"], serde_json::json!([]), "{level}");
    assert_eq!(components, 31, "{level}");
    assert_eq!(summary["topology_floor"]["components"], 31, "{summary}");
    assert_eq!(summary["swaps"], 0, "{summary}");
    assert_eq!(summary["closed_holes"], 0, "{summary}");
    let o = curvlod(&[
        "lod",
        specks.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--ladder",
        "sloppy",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// A 16 × 16 grid of the unit square with a ribbon of 12 flat closed tetrahedra, 0.02 high,
/// zipped along its middle row (tests/bubbles.rs of the decimate crate builds the same).
fn grid_with_ribbon(dir: &std::path::Path) -> std::path::PathBuf {
    let n = 17;
    let mut text = String::new();
    for j in 0..n {
        for i in 0..n {
            text += &format!("v {} {} 0\n", i as f32 / 16.0, j as f32 / 16.0);
        }
    }
    let spine = |i: usize| 8 * n + i + 1;
    for i in 2..=14 {
        text += &format!("v {} 0.5 0.02\n", i as f32 / 16.0);
    }
    let top = |i: usize| n * n + (i - 2) + 1;
    for j in 0..16 {
        for i in 0..16 {
            let (a, b, c, d) = (
                j * n + i + 1,
                j * n + i + 2,
                (j + 1) * n + i + 2,
                (j + 1) * n + i + 1,
            );
            text += &format!("f {a} {b} {c}\nf {a} {c} {d}\n");
        }
    }
    for i in 2..14 {
        let (a, b, c, d) = (spine(i), spine(i + 1), top(i + 1), top(i));
        text += &format!("f {a} {c} {b}\nf {a} {b} {d}\nf {a} {d} {c}\nf {b} {c} {d}\n");
    }
    let path = dir.join("ribbon.obj");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn the_ladder_removes_a_ribbon_of_flat_tetrahedra_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let ribbon = grid_with_ribbon(dir.path());
    let out = dir.path().join("out.obj");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "simplify",
            ribbon.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--ratio",
            "0.02",
            "--max-error",
            "0.05",
            "--json",
        ];
        args.extend_from_slice(extra);
        let o = curvlod(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let auto = run(&["--seams", "auto"]);
    assert_eq!(auto["bubbles"]["sheets"], 12, "{auto}");
    assert_eq!(auto["bubbles"]["triangles"], 48, "{auto}");
    let stages: Vec<&str> = auto["relaxed"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["stage"].as_str().unwrap())
        .collect();
    assert!(stages.contains(&"bubbles"), "{auto}");
    let target = auto["target_triangles"].as_u64().unwrap();
    assert!(auto["triangles"].as_u64().unwrap() <= target + 1, "{auto}");
    let back = curvlod(&["info", out.to_str().unwrap(), "--json"]);
    let info: serde_json::Value = serde_json::from_slice(&back.stdout).unwrap();
    assert_eq!(info["nonmanifold_edges"], 0, "{info}");
    // A ladder without the stage keeps the ribbon.
    let kept = run(&["--ladder", "seams,prune,turn"]);
    assert_eq!(kept["bubbles"]["sheets"], 0, "{kept}");
    assert!(kept["triangles"].as_u64().unwrap() > 48, "{kept}");
}
