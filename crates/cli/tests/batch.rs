//! `curvlod batch` end to end: folders and globs, outputs and records, resuming, failures,
//! the summary, and the same bytes at any --jobs.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn curvlod(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_curvlod"))
        .args(args)
        .output()
        .expect("the curvlod binary runs")
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "curvlod failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A small asset library: three built-in shapes in nested folders (as PLY and OBJ), one file
/// that is not a mesh, and one that no folder walk should pick up (a PNG).
fn library(root: &Path) {
    std::fs::create_dir_all(root.join("props/round")).unwrap();
    for (shape, path) in [
        ("builtin:torus", "props/round/torus.ply"),
        ("builtin:cube", "props/cube.obj"),
        ("builtin:cylinder", "cylinder.ply"),
    ] {
        let out = root.join(path);
        ok(&curvlod(&[
            "simplify",
            shape,
            "-o",
            out.to_str().unwrap(),
            "--ratio",
            "0.5",
            "--quiet",
        ]));
    }
    std::fs::write(root.join("props/broken.obj"), "v 0 0 0\nf 1 2 3\n").unwrap();
    std::fs::write(root.join("props/notes.png"), b"not a mesh").unwrap();
}

/// The flags every test batch uses: few samples and three levels, for speed.
const FAST: &[&str] = &["--samples", "2000", "--ratios", "1,0.5,0.2", "--quiet"];

fn batch(inputs: &[&Path], out: &Path, extra: &[&str]) -> Output {
    let mut args: Vec<String> = vec!["batch".into()];
    args.extend(inputs.iter().map(|p| p.display().to_string()));
    args.extend(["--out".into(), out.display().to_string()]);
    args.extend(FAST.iter().map(|s| s.to_string()));
    args.extend(extra.iter().map(|s| s.to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    curvlod(&args)
}

fn summary(out: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json written");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

fn statuses(s: &serde_json::Value) -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = s["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            let file = PathBuf::from(r["file"].as_str().unwrap());
            (
                file.file_name().unwrap().to_string_lossy().into_owned(),
                r["status"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    v.sort();
    v
}

fn pairs(v: &[(&str, &str)]) -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = v
        .iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect();
    v.sort();
    v
}

#[test]
fn a_folder_is_walked_failures_are_recorded_and_the_exit_status_counts_them() {
    let dir = tempfile::tempdir().unwrap();
    let lib = dir.path().join("lib");
    library(&lib);
    let out = dir.path().join("out");
    let o = batch(&[&lib], &out, &["--jobs", "2"]);
    assert_eq!(o.status.code(), Some(1), "one file is broken");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("1 of 4 files failed"), "{err}");
    let s = summary(&out);
    assert_eq!(
        statuses(&s),
        pairs(&[
            ("broken.obj", "failed"),
            ("cube.obj", "made"),
            ("cylinder.ply", "made"),
            ("torus.ply", "made"),
        ])
    );
    assert_eq!(
        (s["made"].as_u64(), s["failed"].as_u64()),
        (Some(3), Some(1))
    );
    let broken = s["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["status"] == "failed")
        .unwrap();
    let message = broken["message"].as_str().unwrap();
    assert!(
        message.contains("broken.obj") && message.contains("out of range"),
        "{message}"
    );
    // The outputs mirror the library's folders, each GLB with its record.
    for rel in ["props/round/torus.ply", "props/cube.obj", "cylinder.ply"] {
        let glb = out.join(format!("{rel}.glb"));
        let info = curvlod(&["info", glb.to_str().unwrap(), "--json"]);
        ok(&info);
        let record: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join(format!("{rel}.json"))).unwrap())
                .unwrap();
        assert_eq!(record["input_sha256"].as_str().unwrap().len(), 64);
        assert_eq!(
            record["options"]["ratios"],
            serde_json::json!([1.0, 0.5, 0.2])
        );
        let levels = record["level_triangles"].as_array().unwrap();
        assert_eq!(levels.len(), 3);
        assert!(levels[2].as_u64() < levels[0].as_u64(), "{record}");
    }
    // The CSV has a header and one line per file.
    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(csv.starts_with("file,status,triangles,levels,level_triangles,errors,seconds"));
    assert_eq!(csv.lines().count(), 5, "{csv}");
}

#[test]
fn a_second_run_skips_what_is_current_and_remakes_what_changed() {
    let dir = tempfile::tempdir().unwrap();
    let lib = dir.path().join("lib");
    library(&lib);
    std::fs::remove_file(lib.join("props/broken.obj")).unwrap();
    let out = dir.path().join("out");
    ok(&batch(&[&lib], &out, &[]));
    let first = std::fs::read(out.join("cylinder.ply.glb")).unwrap();

    ok(&batch(&[&lib], &out, &[]));
    assert_eq!(
        statuses(&summary(&out)),
        pairs(&[
            ("cube.obj", "skipped"),
            ("cylinder.ply", "skipped"),
            ("torus.ply", "skipped")
        ])
    );

    // New bytes for one input: only that one is made again.
    ok(&curvlod(&[
        "simplify",
        "builtin:cylinder",
        "-o",
        lib.join("cylinder.ply").to_str().unwrap(),
        "--ratio",
        "0.4",
        "--quiet",
    ]));
    ok(&batch(&[&lib], &out, &[]));
    assert_eq!(
        statuses(&summary(&out)),
        pairs(&[
            ("cube.obj", "skipped"),
            ("cylinder.ply", "made"),
            ("torus.ply", "skipped")
        ])
    );
    assert_ne!(std::fs::read(out.join("cylinder.ply.glb")).unwrap(), first);

    // A record made when the default ladder had other stages: made again.
    let record = out.join("props/round/torus.ply.json");
    let text = std::fs::read_to_string(&record).unwrap();
    assert!(text.contains("\"auto_ladder\""), "{text}");
    std::fs::write(&record, text.replacen("\"swap\"", "\"border\"", 1)).unwrap();
    ok(&batch(&[&lib], &out, &[]));
    assert_eq!(
        statuses(&summary(&out)),
        pairs(&[
            ("cube.obj", "skipped"),
            ("cylinder.ply", "skipped"),
            ("torus.ply", "made")
        ])
    );

    // Other options: everything is made again. A deleted output too.
    ok(&batch(&[&lib], &out, &["--pixel-error", "2"]));
    assert!(statuses(&summary(&out)).iter().all(|(_, s)| s == "made"));
    std::fs::remove_file(out.join("props/cube.obj.glb")).unwrap();
    ok(&batch(&[&lib], &out, &["--pixel-error", "2"]));
    assert_eq!(
        statuses(&summary(&out)),
        pairs(&[
            ("cube.obj", "made"),
            ("cylinder.ply", "skipped"),
            ("torus.ply", "skipped")
        ])
    );
}

#[test]
fn outputs_are_the_same_bytes_at_any_jobs() {
    let dir = tempfile::tempdir().unwrap();
    let lib = dir.path().join("lib");
    library(&lib);
    std::fs::remove_file(lib.join("props/broken.obj")).unwrap();
    let (one, two) = (dir.path().join("one"), dir.path().join("two"));
    ok(&batch(
        &[&lib],
        &one,
        &["--jobs", "1", "--curvature-weight", "2"],
    ));
    ok(&batch(
        &[&lib],
        &two,
        &["--jobs", "2", "--curvature-weight", "2"],
    ));
    for rel in ["props/round/torus.ply", "props/cube.obj", "cylinder.ply"] {
        let a = std::fs::read(one.join(format!("{rel}.glb"))).unwrap();
        let b = std::fs::read(two.join(format!("{rel}.glb"))).unwrap();
        assert!(a == b, "{rel}: --jobs 1 and --jobs 2 differ");
    }
}

#[test]
fn globs_name_outputs_below_their_fixed_part_and_the_output_folder_is_never_an_input() {
    let dir = tempfile::tempdir().unwrap();
    let lib = dir.path().join("lib");
    library(&lib);
    // The output folder inside the library: its GLBs must not become inputs on a second run.
    let out = lib.join("lods");
    let pattern = format!("{}/**/*.ply", lib.display());
    for _ in 0..2 {
        let o = curvlod(&[
            "batch",
            &pattern,
            lib.join("props/cube.obj").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--samples",
            "2000",
            "--json",
        ]);
        ok(&o);
        let s: serde_json::Value = serde_json::from_slice(&o.stdout).expect("--json prints JSON");
        assert_eq!(s["files"], 3, "{s}");
    }
    assert!(out.join("props/round/torus.ply.glb").is_file());
    assert!(out.join("cylinder.ply.glb").is_file());
    assert!(out.join("cube.obj.glb").is_file());
    assert_eq!(summary(&out)["skipped"], 3);
}

#[test]
fn inputs_that_name_nothing_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let missing = dir.path().join("nothing-here");
    let o = batch(&[&missing], &out, &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no such file or folder"));
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let o = batch(&[&empty], &out, &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("holds no mesh file"));
    let o = curvlod(&["batch", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "no inputs is a usage error");
    let o = curvlod(&["batch", "x.ply", "--out", "o", "--jobs", "0"]);
    assert_eq!(o.status.code(), Some(2), "--jobs 0 is a usage error");
}

/// Real assets: every small mesh of ../shared/meshes/trimesh/models (skipped without it).
#[test]
fn a_batch_of_real_assets_accounts_for_every_file() {
    let shared = std::env::var_os("CURVLOD_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared"));
    let models = shared.join("meshes/trimesh/models");
    if !models.is_dir() {
        eprintln!("skipped: {} is absent", models.display());
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = batch(&[&models], &out, &["--jobs", "2"]);
    let s = summary(&out);
    let rows = s["rows"].as_array().unwrap();
    let failed = rows.iter().filter(|r| r["status"] == "failed").count();
    assert_eq!(o.status.success(), failed == 0);
    assert!(rows.len() >= 10, "{} files", rows.len());
    for r in rows {
        if r["status"] == "made" {
            let glb = Path::new(r["output"].as_str().unwrap());
            assert!(glb.is_file(), "{r}");
            assert!(r["levels"].as_u64().unwrap() == 3, "{r}");
            assert!(r["triangles"].as_u64().unwrap() > 0, "{r}");
        } else {
            assert!(r["message"].as_str().is_some_and(|m| !m.is_empty()), "{r}");
        }
    }
}
