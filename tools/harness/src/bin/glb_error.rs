//! How far model files stray from an original, as curvlod's metrics measure it: every file is
//! read as curvlod reads it (glTF node transforms applied, so quantized and compressed GLBs
//! too), and its scene's surface (the nodes' meshes; `MSFT_lod` levels other than LOD0 are not
//! in the scene tree) is compared with the original's: symmetric Hausdorff, RMS and mean
//! distance relative to the original's bounding-box diagonal, the full sample set.
//!
//! When both have texture coordinates, also the texture deviation (`curvlod_metrics::
//! texture_deviation`: how far each texel of the file lies from where the original shows it,
//! relative to the diagonal; `texture_max`, `texture_rms`, and `off_atlas`, the share of the
//! file's samples whose UV the original's atlas does not cover). UVs are compared as stored:
//! for quantized files (KHR_texture_transform) the numbers mean nothing, so compare
//! unquantized ones.
//!
//! `cargo run --release -p curvlod-harness --bin glb_error -- ORIGINAL FILE...` prints one JSON object per
//! FILE, one per line. Used by peers/gltfpack_bench.py.

use std::process::ExitCode;

use curvlod_metrics::{Comparison, MetricsOptions};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 2 {
        eprintln!("usage: glb_error ORIGINAL FILE...");
        return ExitCode::from(2);
    }
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}

fn run(args: &[String]) -> anyhow::Result<()> {
    let original = curvlod_io::read(&args[0])?.mesh;
    let options = MetricsOptions::default();
    for file in &args[1..] {
        let mesh = curvlod_io::read(file)?.mesh;
        let d = Comparison::new(&original, &mesh, &options)?
            .distances()
            .symmetric_relative();
        let texture = curvlod_metrics::texture_deviation(&original, &mesh, &options);
        let line = serde_json::json!({
            "texture_max": texture.map(|t| t.distances.max),
            "texture_rms": texture.map(|t| t.distances.rms),
            "off_atlas": texture.map(|t| t.off_atlas as f64 / t.samples.max(1) as f64),
            "file": file,
            "bytes": std::fs::metadata(file)?.len(),
            "triangles": mesh.triangle_count(),
            "hausdorff": d.max,
            "rms": d.rms,
            "mean": d.mean,
        });
        println!("{line}");
    }
    Ok(())
}
