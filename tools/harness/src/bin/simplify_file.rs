//! Simplifies one mesh file and prints what happened as one JSON line: the numbers
//! `peers/decimate_bench.py` puts next to the peers'.
//!
//! ```text
//! cargo run --release -p curvlod-harness --bin simplify_file -- IN RATIO [OUT.ply] [--repeat K] [--no-attributes] [--engine passes|greedy]
//! ```
//! "seconds" is the median over K runs of the `simplify` call alone (no reading or writing).
//! `--no-attributes` simplifies the geometry only (normals, UVs and seams dropped), as the peers
//! do.

use std::time::Instant;

use curvlod_decimate::{simplify, Engine, SimplifyOptions, Target};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let flag = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .map(|i| args[i + 1].clone())
    };
    let free: Vec<&String> = args
        .iter()
        .enumerate()
        .filter(|(i, a)| {
            !a.starts_with("--")
                && (*i == 0 || !args[i - 1].starts_with("--") || args[i - 1] == "--no-attributes")
        })
        .map(|(_, a)| a)
        .collect();
    let (input, ratio) = match free.as_slice() {
        [input, ratio, ..] => (
            input.as_str(),
            ratio.parse::<f32>().expect("RATIO is a number"),
        ),
        _ => {
            eprintln!("usage: simplify_file IN RATIO [OUT.ply] [--repeat K] [--no-attributes] [--engine passes|greedy]");
            std::process::exit(2);
        }
    };
    let repeat: usize = flag("--repeat").map_or(1, |k| k.parse().expect("K is a count"));
    let mesh = curvlod_io::read(input).expect("readable mesh").mesh;
    let options = SimplifyOptions::default()
        .with_target(Target::Ratio(ratio))
        .with_attributes(!args.iter().any(|a| a == "--no-attributes"))
        .with_engine(match flag("--engine").as_deref() {
            None | Some("greedy") => Engine::Greedy,
            Some("passes") => Engine::Passes,
            Some(other) => {
                eprintln!("unknown engine {other}: greedy or passes");
                std::process::exit(2);
            }
        });
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..repeat.max(1) {
        let start = Instant::now();
        let out = simplify(&mesh, &options).expect("valid options");
        times.push(start.elapsed().as_secs_f64());
        last = Some(out);
    }
    times.sort_by(f64::total_cmp);
    let seconds = times[times.len() / 2];
    let out = last.expect("at least one run");
    if let Some(path) = free.get(2) {
        curvlod_io::write_ply(path.as_str(), &out.mesh).expect("writable output");
    }
    let r = &out.report;
    println!(
        "{{\"input\": \"{input}\", \"ratio\": {ratio}, \"input_triangles\": {}, \"triangles\": {}, \
         \"seconds\": {seconds:.6}, \"throughput\": {:.0}, \"max_error\": {:.6e}, \"stop\": \"{:?}\", \
         \"boundary_edges_in\": {}, \"boundary_edges_out\": {}}}",
        r.input_triangles,
        r.triangles,
        (r.input_triangles - r.triangles) as f64 / seconds,
        r.max_error,
        r.stop,
        mesh.topology_report().boundary_edges,
        out.mesh.topology_report().boundary_edges,
    );
}
