//! The attribute weights' price in geometry: one mesh simplified to one triangle count with
//! each of several `AttributeWeights` (strict seams unless `--seams auto|permissive`, the
//! greedy engine), every output measured against the input as `glb_error` measures files
//! (symmetric Hausdorff and RMS relative to the diagonal, the full sample set; with UVs also
//! the texture deviation's RMS). Prints a Markdown table.
//!
//! ```text
//! cargo run --release -p curvlod-harness --bin attribute_weights -- [--seams S] IN TRIANGLES N,UV,C [N,UV,C ...]
//! ```
//! `none` instead of a triple simplifies without attributes.

use std::process::ExitCode;

use curvlod_decimate::{simplify, AttributeWeights, Seams, SimplifyOptions, Target};
use curvlod_metrics::{Comparison, MetricsOptions};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        eprintln!("usage: attribute_weights IN TRIANGLES N,UV,C|none ...");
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
    let (seams, args) = match args {
        [flag, s, rest @ ..] if flag == "--seams" => (
            match s.as_str() {
                "strict" => Seams::Strict,
                "permissive" => Seams::Permissive,
                "auto" => Seams::Auto,
                _ => anyhow::bail!("--seams {s}: strict, permissive or auto"),
            },
            rest,
        ),
        _ => (Seams::Strict, args),
    };
    anyhow::ensure!(
        args.len() >= 3,
        "usage: attribute_weights [--seams S] IN TRIANGLES N,UV,C|none ..."
    );
    let mesh = curvlod_io::read(&args[0])?.mesh;
    let triangles: usize = args[1].parse()?;
    println!("| weights (normal, uv, color) | seams | triangles | Hausdorff | RMS | texture RMS |");
    println!("|---|---|---|---|---|---|");
    for spec in &args[2..] {
        let mut options = SimplifyOptions::default()
            .with_target(Target::Triangles(triangles))
            .with_seams(seams);
        if spec == "none" {
            options = options.with_attributes(false);
        } else {
            let w: Vec<f32> = spec.split(',').map(str::parse).collect::<Result<_, _>>()?;
            anyhow::ensure!(w.len() == 3, "{spec}: three weights, normal,uv,color");
            options = options.with_attribute_weights(
                AttributeWeights::default()
                    .with_normal(w[0])
                    .with_uv(w[1])
                    .with_color(w[2]),
            );
        }
        let out = simplify(&mesh, &options)?;
        let metrics = MetricsOptions::default();
        let d = Comparison::new(&mesh, &out.mesh, &metrics)?
            .distances()
            .symmetric_relative();
        let texture = curvlod_metrics::texture_deviation(&mesh, &out.mesh, &metrics)
            .map_or("-".to_string(), |t| {
                format!("{:.4} %", t.distances.rms * 100.0)
            });
        println!(
            "| {spec} | {seams:?} | {} | {:.3} % | {:.4} % | {texture} |",
            out.mesh.triangle_count(),
            d.max * 100.0,
            d.rms * 100.0
        );
    }
    Ok(())
}
