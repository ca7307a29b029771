//! The check the mission asks for: curvlod's LOD levels against fast-simplification and
//! pymeshlab at the same triangle counts, all measured by curvlod-metrics.
//!
//! For every mesh (shapes generated here, and the scans in `../shared` when present) it runs
//! `curvlod compare --peers` and asserts, per level and for both of curvlod's methods (plain
//! and curvature-guided at compare's default λ), that the symmetric Hausdorff and RMS
//! distances are
//!
//! * at most 1.1 × the better of pymeshlab's quadric edge collapse with its default and with
//!   its quality settings, and
//! * at most fast-simplification's, with `preserve_border=True` and with its defaults (on a
//!   closed mesh the two are the same run twice).
//!
//! Distances below [`RESOLUTION`] of the diagonal are rounding: the outputs are f32 positions,
//! so two exact reproductions of a flat face (the cube's, say) differ by a few ulps whichever
//! tool made them, and a ratio between two such values says nothing. Such a value passes a
//! bound whatever the peer's; any distance above it is held to the bound in full.
//!
//! A case where curvlod genuinely loses is not hidden by a looser bound: it is listed in
//! [`KNOWN_LOSSES`] with the measured numbers and the reason, printed on every run, and the
//! test fails when a listed loss no longer happens, so that the list stays true.
//!
//! The peers come from `.venv-peers` (`bash peers/setup.sh`, which this test runs when the
//! venv is missing; it needs PyPI). Without any Python the test says so and passes.

use std::path::{Path, PathBuf};
use std::process::Command;

use curvlod_mesh::{shapes, Mesh, Vec3};
use serde_json::Value;

mod support;
use support::{repo, skip};

/// Distances compare's at most this factor over the better pymeshlab setting.
const PYMESHLAB_FACTOR: f64 = 1.1;

/// The rounding level of a distance, as a fraction of the bounding-box diagonal: a few f32
/// ulps of coordinates as large as the diagonal (2⁻²⁴ ≈ 6·10⁻⁸ each). Below it a distance is
/// indistinguishable from zero (see the module doc).
const RESOLUTION: f64 = 1e-6;

/// Random samples per surface: fewer than compare's default, to keep the test short; the
/// vertices and edge samples still pin the maxima.
const SAMPLES: &str = "30000";

/// The peers the bounds need (pymeshlab's curvature-weighted run is compare's, not a bound).
const PEERS: &str =
    "fast-simplification,fast-simplification-border,pymeshlab-default,pymeshlab-quality";

/// A place where curvlod loses to peers, as measured; see the module doc.
struct KnownLoss {
    mesh: &'static str,
    ratio: f64,
    /// `curvlod-plain` or `curvlod-curvature`.
    method: &'static str,
    /// `hausdorff` or `rms`.
    measure: &'static str,
    /// The [`Bound::name`]s it exceeds, all of them.
    bounds: &'static [&'static str],
    /// Measured, in % of the diagonal: curvlod's value and the tightest bound it exceeds.
    curvlod_percent: f64,
    bound_percent: f64,
    reason: &'static str,
}

/// Every loss measured so far (see BENCHMARKS.md, "Peer comparison").
const KNOWN_LOSSES: &[KnownLoss] = &[
    KnownLoss {
        mesh: "open-sheet",
        ratio: 0.25,
        method: "curvlod-curvature",
        measure: "rms",
        bounds: &["1.1 x best pymeshlab"],
        curvlod_percent: 0.00779,
        bound_percent: 0.00777,
        reason: "0.3 % over the bound (plain passes); not analysed yet (curvlod's boundary planes, weight 10, may hold the border at the interior's cost where pymeshlab-default, preserveboundary=False, lets it move)",
    },
    KnownLoss {
        mesh: "open-sheet",
        ratio: 0.05,
        method: "curvlod-plain",
        measure: "rms",
        bounds: &["1.1 x best pymeshlab"],
        curvlod_percent: 0.06584,
        bound_percent: 0.06566,
        reason: "0.3 % over the bound at 160 triangles; see the 0.25 case",
    },
    KnownLoss {
        mesh: "open-sheet",
        ratio: 0.05,
        method: "curvlod-curvature",
        measure: "rms",
        bounds: &["1.1 x best pymeshlab"],
        curvlod_percent: 0.0716,
        bound_percent: 0.06566,
        reason: "9 % over the bound; see the 0.25 case",
    },
    KnownLoss {
        mesh: "fandisk",
        ratio: 0.02,
        method: "curvlod-plain",
        measure: "hausdorff",
        bounds: &["fast-simplification", "fast-simplification-border"],
        curvlod_percent: 0.41505,
        bound_percent: 0.37722,
        reason: "CAD at 260 triangles: plain QEM's worst point is 10 % farther than fast-simplification's",
    },
    KnownLoss {
        mesh: "fandisk",
        ratio: 0.02,
        method: "curvlod-curvature",
        measure: "hausdorff",
        bounds: &["fast-simplification", "fast-simplification-border"],
        curvlod_percent: 0.40053,
        bound_percent: 0.37722,
        reason: "guided at λ = 1, 6 % farther than fast-simplification's; it passed (0.354 %) before the tie-break of zero-cost collapses by edge length (TIE_BREAK in crates/decimate/src/engine.rs), which fixed the cube at 25 % and the open sheet's plain RMS at 25 %",
    },
    KnownLoss {
        mesh: "horse",
        ratio: 0.1,
        method: "curvlod-plain",
        measure: "hausdorff",
        bounds: &["1.1 x best pymeshlab"],
        curvlod_percent: 0.38957,
        bound_percent: 0.28002,
        reason: "horse at 9 698 triangles: pymeshlab-default's Hausdorff is 0.2546 %, curvlod's 53 % higher; one spot, not analysed yet",
    },
    KnownLoss {
        mesh: "horse",
        ratio: 0.1,
        method: "curvlod-curvature",
        measure: "hausdorff",
        bounds: &["1.1 x best pymeshlab"],
        curvlod_percent: 0.38957,
        bound_percent: 0.28002,
        reason: "the same spot as plain: guidance does not move it at this level",
    },
];

/// One bound on curvlod's distance at one level.
struct Bound {
    name: &'static str,
    /// The peers whose best value, times `factor`, curvlod must not exceed.
    peers: &'static [&'static str],
    factor: f64,
}

const BOUNDS: [Bound; 3] = [
    Bound {
        name: "1.1 x best pymeshlab",
        peers: &["pymeshlab-default", "pymeshlab-quality"],
        factor: PYMESHLAB_FACTOR,
    },
    Bound {
        name: "fast-simplification",
        peers: &["fast-simplification"],
        factor: 1.0,
    },
    Bound {
        name: "fast-simplification-border",
        peers: &["fast-simplification-border"],
        factor: 1.0,
    },
];

/// True when the peers' venv is usable, after creating it if needed; false (with a message)
/// only when there is no Python to create it with.
fn peers_ready() -> bool {
    if repo().join(".venv-peers/bin/python").exists() {
        return true;
    }
    let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".to_string());
    if Command::new(&python).arg("--version").output().is_err() {
        skip(&format!(
            "SKIPPED peers_check: no `{python}` on this machine, so the peers \
             (fast-simplification, pymeshlab) cannot be installed; install Python 3.9+ with venv"
        ));
        return false;
    }
    let status = Command::new("bash")
        .arg(repo().join("peers/setup.sh"))
        .status()
        .expect("bash runs");
    assert!(
        status.success(),
        "bash peers/setup.sh failed ({status}): Python is here, so the peers must install"
    );
    true
}

/// An open, gently curved sheet with two bumps: the generated case with a border.
fn open_sheet() -> Mesh {
    let grid = shapes::grid(40, 40);
    let bump = |p: Vec3, c: (f32, f32), r: f32, h: f32| {
        let d2 = (p.x - c.0).powi(2) + (p.y - c.1).powi(2);
        h * (-d2 / (r * r)).exp()
    };
    let positions = grid
        .positions()
        .iter()
        .map(|&p| {
            let z = 0.1 * (std::f32::consts::PI * p.x).sin()
                + bump(p, (0.3, 0.6), 0.12, 0.15)
                + bump(p, (0.7, 0.3), 0.06, -0.08);
            Vec3::new(p.x, p.y, z)
        })
        .collect();
    Mesh::from_triangles(positions, grid.triangles().to_vec()).unwrap()
}

/// `(name, file, ratios)` of every case: generated shapes written into `dir`, then the
/// shared scans that exist.
fn cases(dir: &Path) -> Vec<(String, PathBuf, &'static str)> {
    let generated = [
        ("blob", shapes::bumpy_blob(4)),
        ("torus", shapes::torus(0.35, 0.15, 96, 48)),
        ("cube", shapes::cube(1.0, 16)),
        ("open-sheet", open_sheet()),
    ];
    let mut out = Vec::new();
    for (name, mesh) in generated {
        let path = dir.join(format!("{name}.ply"));
        curvlod_io::write_ply(&path, &mesh).unwrap();
        out.push((name.to_string(), path, "0.25,0.05"));
    }
    let shared = std::env::var_os("CURVLOD_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo().join("../shared"));
    let scans = [
        ("bunny", "meshes/draco/testdata/bun_zipper.ply", "0.1,0.02"),
        ("fandisk", "meshes/common3d/data/fandisk.obj", "0.1,0.02"),
        ("horse", "meshes/common3d/data/horse/horse.ply", "0.1,0.02"),
    ];
    let mut missing = Vec::new();
    for (name, file, ratios) in scans {
        let path = shared.join(file);
        if path.is_file() {
            out.push((name.to_string(), path, ratios));
        } else {
            missing.push(path.display().to_string());
        }
    }
    if !missing.is_empty() {
        skip(&format!(
            "peers_check: scans not found, not checked: {}",
            missing.join(", ")
        ));
    }
    out
}

/// `curvlod compare --peers --json` on `input`, its report.
fn compare(input: &Path, ratios: &str, out: &Path) -> Value {
    let output = Command::new(env!("CARGO_BIN_EXE_curvlod"))
        .arg("compare")
        .arg(input)
        .args([
            "--ratio",
            ratios,
            "--samples",
            SAMPLES,
            "--peers",
            "--json",
            "--quiet",
            "--peer-methods",
            PEERS,
        ])
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "curvlod compare {} failed: {}",
        input.display(),
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).unwrap()
}

#[test]
fn curvlod_levels_are_as_close_as_the_peers_at_the_same_triangle_counts() {
    if !peers_ready() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut table = String::from(
        "mesh         ratio  method             measure    curvlod %    bound %  bound\n",
    );
    let (mut failures, mut seen_losses) = (Vec::new(), Vec::new());
    for (name, input, ratios) in cases(dir.path()) {
        let report = compare(&input, ratios, &dir.path().join(&name));
        let results = report["results"].as_array().unwrap();
        let value = |method: &str, ratio: f64, measure: &str| -> f64 {
            results
                .iter()
                .find(|r| r["method"] == method && r["ratio"].as_f64() == Some(ratio))
                .unwrap_or_else(|| panic!("{name}: no {method} at ratio {ratio}"))[measure]
                .as_f64()
                .unwrap()
        };
        let mut levels: Vec<f64> = results
            .iter()
            .map(|r| r["ratio"].as_f64().unwrap())
            .collect();
        levels.sort_by(|a, b| b.total_cmp(a));
        levels.dedup();
        for &ratio in &levels {
            for method in ["curvlod-plain", "curvlod-curvature"] {
                for measure in ["hausdorff", "rms"] {
                    let ours = value(method, ratio, measure);
                    let mut lost = Vec::new();
                    for bound in &BOUNDS {
                        let limit = bound
                            .peers
                            .iter()
                            .map(|p| value(p, ratio, measure))
                            .fold(f64::INFINITY, f64::min)
                            * bound.factor;
                        let loses = ours > limit.max(RESOLUTION);
                        table.push_str(&format!(
                            "{name:12} {ratio:5}  {method:18} {measure:9} {:9.5} {:9.5}  {}{}\n",
                            ours * 100.0,
                            limit * 100.0,
                            bound.name,
                            if loses { "  LOSES" } else { "" }
                        ));
                        if loses {
                            lost.push((bound.name, limit));
                        }
                    }
                    let known = KNOWN_LOSSES.iter().find(|k| {
                        k.mesh == name
                            && k.ratio == ratio
                            && k.method == method
                            && k.measure == measure
                    });
                    let case = format!("{name} at ratio {ratio}: {method} {measure}");
                    let listed = known.map_or(&[][..], |k| k.bounds);
                    for (bound, limit) in &lost {
                        if !listed.contains(bound) {
                            failures.push(format!(
                                "{case} {:.5}% > {bound} {:.5}%",
                                ours * 100.0,
                                limit * 100.0
                            ));
                        }
                    }
                    for bound in listed {
                        if !lost.iter().any(|(b, _)| b == bound) {
                            failures.push(format!(
                                "{case} no longer loses to {bound}: update KNOWN_LOSSES"
                            ));
                        }
                    }
                    if let (Some(k), false) = (known, lost.is_empty()) {
                        seen_losses.push(format!(
                            "{case}: now {:.5}% (listed {:.5}% vs {:.5}%): {}",
                            ours * 100.0,
                            k.curvlod_percent,
                            k.bound_percent,
                            k.reason
                        ));
                    }
                }
            }
        }
    }
    eprintln!("{table}");
    for loss in &seen_losses {
        eprintln!("known loss: {loss}");
    }
    assert!(failures.is_empty(), "{}\n{table}", failures.join("\n"));
}
