//! Plain against curvature-guided decimation of one model at 10 % and 2 %, measured alike
//! (distances, normals, triangle quality, and the image-space metric at 128 pixels), with the
//! report, plot and pictures written to a folder: `curvlod compare` as a library call.
//!
//! ```text
//! cargo run --release --example plain_vs_guided -- [MODEL] [OUT_DIR]
//! ```

use curvlod::compare::{self, CompareOptions};
use curvlod::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let input = args.next();
    let out = std::path::PathBuf::from(args.next().unwrap_or_else(|| "plain-vs-guided".into()));
    let mesh = match &input {
        Some(path) => read(path)?.mesh,
        None => shapes::bumpy_blob(4),
    };
    let mut options = CompareOptions::default();
    options.ratios = vec![0.1, 0.02];
    options.curvature_weight = 1.0;
    options.screen_resolution = 128;
    let name = input.as_deref().unwrap_or("builtin:blob");
    let made = compare::run(&mesh, name, &options, &|_| {})?;
    print!("{}", compare::table(&made.report));
    std::fs::create_dir_all(&out)?;
    made.write(&out)?;
    println!("wrote the report and pictures to {}", out.display());
    Ok(())
}
