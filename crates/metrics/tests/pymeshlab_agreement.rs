//! Our one-sided distances against pymeshlab's `get_hausdorff_distance` on the Stanford bunny
//! decimated to a tenth of its triangles: max, mean and RMS within 2 %, both ways.
//!
//! Needs the shared meshes (`../shared` beside the repository) and the peers' venv
//! (`bash peers/setup.sh`); skips with a message when either is missing.

use std::path::{Path, PathBuf};
use std::process::Command;

use curvlod_mesh::{Mesh, Vec3};
use curvlod_metrics::{Comparison, DistanceStats, MetricsOptions};

/// A test that cannot run here skips with `why` on a user's machine; under CI (`CI=true`),
/// which has every tool and ../shared, what is missing is a failure instead.
fn skip(why: &str) {
    assert!(
        std::env::var("CI").as_deref() != Ok("true"),
        "CI=true, but this test cannot run: {why}"
    );
    eprintln!("{why}");
}

/// The exit code with which peers.py says that Python or a package is missing.
const PEERS_MISSING: i32 = 3;

/// A minimal PLY reader for this test: x, y, z as the first three float vertex properties, and
/// triangles as `uchar int` lists, in ascii (the bunny) or binary little-endian (what peers.py
/// writes). It stands in until the test can use curvlod-io's reader.
fn read_ply(path: &Path) -> Mesh {
    let bytes = std::fs::read(path).unwrap();
    let end = b"end_header\n";
    let body_start = bytes.windows(end.len()).position(|w| w == end).unwrap() + end.len();
    let header = std::str::from_utf8(&bytes[..body_start]).unwrap();
    let (mut vertices, mut faces, mut vertex_properties, mut binary) = (0, 0, 0, false);
    let mut element = "";
    for line in header.lines() {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            ["format", format, ..] => binary = *format == "binary_little_endian",
            ["element", "vertex", n] => (element, vertices) = ("vertex", n.parse().unwrap()),
            ["element", "face", n] => (element, faces) = ("face", n.parse().unwrap()),
            ["property", "float", _] if element == "vertex" => vertex_properties += 1,
            _ => {}
        }
    }
    let mut positions = Vec::with_capacity(vertices);
    let mut triangles = Vec::with_capacity(faces);
    let body = &bytes[body_start..];
    if binary {
        let float = |at: usize| f32::from_le_bytes(body[at..at + 4].try_into().unwrap());
        for v in 0..vertices {
            let at = v * 4 * vertex_properties;
            positions.push(Vec3::new(float(at), float(at + 4), float(at + 8)));
        }
        let faces_at = vertices * 4 * vertex_properties;
        let index = |at: usize| u32::from_le_bytes(body[at..at + 4].try_into().unwrap());
        for f in 0..faces {
            let at = faces_at + f * 13;
            assert_eq!(body[at], 3, "only triangles");
            triangles.push([index(at + 1), index(at + 5), index(at + 9)]);
        }
    } else {
        let mut lines = std::str::from_utf8(body).unwrap().lines();
        for line in lines.by_ref().take(vertices) {
            let p: Vec<f32> = line
                .split_whitespace()
                .take(3)
                .map(|x| x.parse().unwrap())
                .collect();
            positions.push(Vec3::new(p[0], p[1], p[2]));
        }
        for line in lines.take(faces) {
            let i: Vec<u32> = line
                .split_whitespace()
                .map(|x| x.parse().unwrap())
                .collect();
            assert_eq!(i[0], 3, "only triangles");
            triangles.push([i[1], i[2], i[3]]);
        }
    }
    Mesh::from_triangles(positions, triangles).unwrap()
}

fn theirs(side: &serde_json::Value) -> DistanceStats {
    let number = |key: &str| side[key].as_f64().unwrap();
    DistanceStats {
        max: number("max"),
        mean: number("mean"),
        rms: number("rms"),
        samples: side["samples"].as_u64().unwrap() as usize,
    }
}

#[test]
fn one_sided_distances_agree_with_pymeshlab_within_two_percent_on_the_bunny() {
    // Canonical, so that the venv's python sees its own real path and finds its packages.
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap();
    let bunny = root.join("../shared/meshes/draco/testdata/bun_zipper.ply");
    let python = root.join(".venv-peers/bin/python");
    if !bunny.exists() {
        skip(&format!(
            "skipping: {} is missing (the shared meshes)",
            bunny.display()
        ));
        return;
    }
    if !python.exists() {
        skip(&format!(
            "skipping: {} is missing (run `bash peers/setup.sh`)",
            python.display()
        ));
        return;
    }
    let out = tempfile::tempdir().unwrap();
    let samples = 100_000;
    let status = Command::new(&python)
        .arg(root.join("peers/peers.py"))
        .arg(&bunny)
        .args([
            "--ratios",
            "0.1",
            "--methods",
            "pymeshlab-quality",
            "--hausdorff",
            "--quiet",
        ])
        .args(["--samples", &samples.to_string()])
        .arg("--out")
        .arg(out.path())
        .status()
        .unwrap();
    if status.code() == Some(PEERS_MISSING) {
        skip("skipping: the peers' packages are missing (run `bash peers/setup.sh`)");
        return;
    }
    assert!(status.success(), "peers.py failed: {status}");
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.path().join("peers.json")).unwrap()).unwrap();
    let result = &report["results"][0];
    let original = read_ply(&bunny);
    let simplified = read_ply(&out.path().join(result["output"].as_str().unwrap()));
    assert_eq!(
        simplified.triangle_count() as u64,
        result["triangles"].as_u64().unwrap()
    );

    let options = MetricsOptions::default().with_samples(samples);
    let ours = Comparison::new(&original, &simplified, &options)
        .unwrap()
        .distances();
    let hausdorff = &result["hausdorff"];
    for (name, ours, theirs) in [
        (
            "original to result",
            ours.original_to_simplified,
            theirs(&hausdorff["original_to_result"]),
        ),
        (
            "result to original",
            ours.simplified_to_original,
            theirs(&hausdorff["result_to_original"]),
        ),
    ] {
        eprintln!("{name}: ours {ours:?}\n{:>20}theirs {theirs:?}", "");
        for (what, a, b) in [
            ("max", ours.max, theirs.max),
            ("mean", ours.mean, theirs.mean),
            ("rms", ours.rms, theirs.rms),
        ] {
            let off = (a - b).abs() / b;
            assert!(
                off < 0.02,
                "{name} {what}: ours {a}, pymeshlab {b}: {:.2} % apart",
                off * 100.0
            );
        }
    }
}
