//! The two engines side by side on the same meshes: time of the `simplify` call (median of K
//! runs, every run of both engines interleaved), triangles, symmetric Hausdorff and RMS distance
//! (curvlod-metrics, % of the bounding-box diagonal) and slivers. Prints a Markdown table and
//! the medians the engine goals are stated in.
//!
//! ```text
//! cargo run --release -p curvlod-harness --bin engines -- MESH... [--ratios 0.1,0.02] [--repeat 3] [--no-attributes]
//! ```
#![forbid(unsafe_code)]

use std::time::Instant;

use curvlod_decimate::{simplify, Engine, Simplified, SimplifyOptions, Target};
use curvlod_metrics::{compare, MetricsOptions};

struct Row {
    mesh: String,
    ratio: f32,
    input: usize,
    /// Per engine (greedy, passes): triangles, seconds, H %, RMS %, slivers %.
    cells: [(usize, f64, f64, f64, f64); 2],
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1).cloned())
    };
    let ratios: Vec<f32> = value("--ratios")
        .unwrap_or_else(|| "0.1,0.02".into())
        .split(',')
        .map(|r| r.parse().expect("ratios are numbers"))
        .collect();
    let repeat: usize = value("--repeat").map_or(3, |k| k.parse().expect("K is a count"));
    let attributes = !args.iter().any(|a| a == "--no-attributes");
    let meshes: Vec<&String> = args
        .iter()
        .enumerate()
        .filter(|(i, a)| {
            !a.starts_with("--")
                && (*i == 0 || !["--ratios", "--repeat"].contains(&args[i - 1].as_str()))
        })
        .map(|(_, a)| a)
        .collect();
    if meshes.is_empty() {
        eprintln!("usage: engines MESH... [--ratios 0.1,0.02] [--repeat 3] [--no-attributes]");
        std::process::exit(2);
    }
    let engines = [Engine::Greedy, Engine::Passes];
    let mut rows = Vec::new();
    for path in meshes {
        let mesh = curvlod_io::read(path.as_str()).expect("readable mesh").mesh;
        let name = std::path::Path::new(path.as_str())
            .file_stem()
            .map_or(path.clone(), |s| s.to_string_lossy().into_owned());
        for &ratio in &ratios {
            let options = |engine| {
                SimplifyOptions::default()
                    .with_target(Target::Ratio(ratio))
                    .with_attributes(attributes)
                    .with_engine(engine)
            };
            let mut times = [Vec::new(), Vec::new()];
            let mut outs: [Option<Simplified>; 2] = [None, None];
            for _ in 0..repeat.max(1) {
                for (e, &engine) in engines.iter().enumerate() {
                    let start = Instant::now();
                    let out = simplify(&mesh, &options(engine)).expect("valid options");
                    times[e].push(start.elapsed().as_secs_f64());
                    outs[e] = Some(out);
                }
            }
            let mut cells = [(0, 0.0, 0.0, 0.0, 0.0); 2];
            for e in 0..2 {
                let out = outs[e].take().expect("one run");
                let f = compare(&mesh, &out.mesh, &MetricsOptions::default())
                    .expect("comparable meshes");
                let d = f.distances.symmetric_relative();
                cells[e] = (
                    out.report.triangles,
                    median(times[e].clone()),
                    100.0 * d.max,
                    100.0 * d.rms,
                    100.0 * f.quality.sliver_share,
                );
            }
            let row = Row {
                mesh: name.clone(),
                ratio,
                input: mesh.triangle_count(),
                cells,
            };
            eprintln!(
                "{} {}: greedy {:?} passes {:?}",
                row.mesh, row.ratio, row.cells[0], row.cells[1]
            );
            rows.push(row);
        }
    }
    println!(
        "| mesh | ratio | triangles in | greedy tri | passes tri | greedy s | passes s | speed-up | greedy H % | passes H % | greedy RMS % | passes RMS % | greedy slivers % | passes slivers % |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in &rows {
        let [g, p] = r.cells;
        println!(
            "| {} | {} | {} | {} | {} | {:.4} | {:.4} | {:.2}x | {:.4} | {:.4} | {:.5} | {:.5} | {:.2} | {:.2} |",
            r.mesh,
            r.ratio,
            r.input,
            g.0,
            p.0,
            g.1,
            p.1,
            g.1 / p.1,
            g.2,
            p.2,
            g.3,
            p.3,
            g.4,
            p.4
        );
    }
    let col = |e: usize, f: fn(&(usize, f64, f64, f64, f64)) -> f64| {
        median(rows.iter().map(|r| f(&r.cells[e])).collect())
    };
    let ratio_of = |f: fn(&(usize, f64, f64, f64, f64)) -> f64| {
        median(
            rows.iter()
                .map(|r| f(&r.cells[1]) / f(&r.cells[0]))
                .collect(),
        )
    };
    println!();
    println!(
        "Over {} cases: median H greedy {:.4} %, passes {:.4} % ({:+.1} %); median RMS greedy {:.5} %, passes {:.5} % ({:+.1} %); median per-case ratio passes/greedy: H {:.3}, RMS {:.3}; median slivers greedy {:.2} %, passes {:.2} %; median speed-up {:.2}x",
        rows.len(),
        col(0, |c| c.2),
        col(1, |c| c.2),
        100.0 * (col(1, |c| c.2) / col(0, |c| c.2) - 1.0),
        col(0, |c| c.3),
        col(1, |c| c.3),
        100.0 * (col(1, |c| c.3) / col(0, |c| c.3) - 1.0),
        ratio_of(|c| c.2),
        ratio_of(|c| c.3),
        col(0, |c| c.4),
        col(1, |c| c.4),
        median(rows.iter().map(|r| r.cells[0].1 / r.cells[1].1).collect()),
    );
}
