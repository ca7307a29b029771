//! `curvlod lod`: one model in, one GLB out, with every mesh's levels behind `MSFT_lod`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context as _};
use clap::ArgGroup;
use curvlod_io::Scene;
use curvlod_lod::{bundle, Bundle, Coverage, Levels, LodOptions};
use curvlod_metrics::MetricsOptions;
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

use crate::importance::CurvatureArgs;
use crate::input;

/// Build a chain of levels of detail and bundle them into one glTF binary with MSFT_lod.
#[derive(clap::Args)]
#[command(
    group(ArgGroup::new("levels").args(["ratios", "max_errors"])),
    after_help = "Examples:
  curvlod lod bunny.ply -o bunny.glb
  curvlod lod helmet.gltf -o helmet-lod.glb --ratios 1,0.3,0.1 --curvature-weight 4
  curvlod lod scan.obj -o scan.glb --max-errors 0,0.0005,0.002,0.01 --split --json

Each level's error is measured against the input (symmetric Hausdorff distance, relative to
the bounding-box diagonal); its MSFT_screencoverage threshold is the share of the screen at
which the next level's error shows as --pixel-error pixels on a --resolution viewport."
)]
pub struct Args {
    /// The model (OBJ, PLY, STL, OFF, glTF, GLB) or a built-in shape (`builtin:blob`, ...).
    pub input: PathBuf,
    /// The GLB to write (never the input).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Levels as fractions of the triangles, finest first (1 is the input itself).
    #[arg(long, value_delimiter = ',', default_values_t = [1.0, 0.5, 0.25, 0.125, 0.0625])]
    pub ratios: Vec<f32>,
    /// Levels by bounds on the collapse error (fractions of the bounding-box diagonal)
    /// instead of ratios.
    #[arg(long, value_delimiter = ',')]
    pub max_errors: Option<Vec<f32>>,
    #[command(flatten)]
    pub curvature: CurvatureArgs,
    /// The collapse engine: `passes` (fast, nearly greedy quality) or `greedy` (the exact
    /// cheapest-first order).
    #[arg(long, value_enum, default_value_t = super::EngineArg::default_engine())]
    pub engine: super::EngineArg,
    /// Also write each level as its own GLB, OUT_LOD<k>.glb.
    #[arg(long)]
    pub split: bool,
    /// Viewport size in pixels for the screen-coverage hints.
    #[arg(long, default_value_t = 1080.0)]
    pub resolution: f32,
    /// Error in pixels a level may show before the next finer level takes over.
    #[arg(long, default_value_t = 1.0)]
    pub pixel_error: f32,
    /// Random surface samples per mesh for measuring each level (plus vertices and edges).
    #[arg(long, default_value_t = 50_000)]
    pub samples: usize,
    /// Print the levels as JSON.
    #[arg(long)]
    pub json: bool,
    /// With --json: the side in pixels of the image-space metric's 14 views (silhouette,
    /// depth, FLIP against the input), per level; each level is also measured at its
    /// switching size, the bounding sphere's pixels at the coverage where it is first shown
    /// (at most --screen-max-resolution). 0 skips it.
    #[arg(long, default_value_t = 256)]
    pub screen_resolution: u32,
    /// The largest view side of the switching-size measurement.
    #[arg(long, default_value_t = 512)]
    pub screen_max_resolution: u32,
}

#[derive(Serialize)]
struct Report<'a> {
    input: String,
    output: String,
    split: Vec<String>,
    curvature_weight: f32,
    engine: super::EngineArg,
    radius: &'a [f64],
    seconds: f64,
    meshes: &'a [curvlod_lod::BundleReport],
    /// Per source mesh, per level: the image-space metric (`--screen-resolution`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    screen: Vec<Vec<screen::LevelScreen>>,
}

pub fn run(ctx: &super::Context, args: Args) -> anyhow::Result<()> {
    input::check_not_input(&args.input, &args.output)?;
    if !args
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("glb"))
    {
        bail!(
            "cannot write {}: the output must end in .glb",
            args.output.display()
        );
    }
    let model = input::load(&args.input)?;
    let base_dir = args.input.parent().unwrap_or(Path::new("."));
    let (scene, warnings) = curvlod_io::scene_of(&model, base_dir)
        .with_context(|| format!("cannot make a glTF scene of {}", args.input.display()))?;
    for w in warnings {
        if !ctx.quiet {
            eprintln!("warning: {w}");
        }
    }
    let options = LodOptions {
        levels: match &args.max_errors {
            Some(e) => Levels::MaxErrors(e.clone()),
            None => Levels::Ratios(args.ratios.clone()),
        },
        simplify: curvlod_decimate::SimplifyOptions {
            curvature_weight: args.curvature.curvature_weight,
            engine: args.engine.into(),
            ..Default::default()
        },
        metrics: MetricsOptions {
            samples: args.samples,
            edge_samples: args.samples,
            ..MetricsOptions::default()
        },
        coverage: Coverage {
            resolution: args.resolution,
            pixel_error: args.pixel_error,
        },
    };
    let started = Instant::now();
    let made = build(ctx.quiet || args.json, &scene, &options, &args.curvature)?;
    let seconds = started.elapsed().as_secs_f64();
    curvlod_io::write_glb(&args.output, &made.scene)?;
    let mut split = Vec::new();
    if args.split {
        for k in 0..made.level_count() {
            let path = level_path(&args.output, k);
            curvlod_io::write_glb(&path, &made.level(&scene, k))?;
            split.push(path.display().to_string());
        }
    }
    let screen = if args.json && args.screen_resolution > 0 {
        screen::measure(&scene, &made, &args)?
    } else {
        Vec::new()
    };
    let report = Report {
        screen,
        input: args.input.display().to_string(),
        output: args.output.display().to_string(),
        split,
        curvature_weight: args.curvature.curvature_weight,
        engine: args.engine,
        radius: &args.curvature.radius,
        seconds,
        meshes: &made.reports,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else if !ctx.quiet {
        print_table(&report);
    }
    Ok(())
}

/// Builds the bundle with a progress bar per decimation run (unless `quiet`).
pub fn build(
    quiet: bool,
    scene: &Scene,
    options: &LodOptions,
    curvature: &CurvatureArgs,
) -> anyhow::Result<Bundle> {
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(0).with_style(
            ProgressStyle::with_template("{msg} {bar:40} {pos}/{len} triangles removed")
                .expect("a valid template"),
        )
    };
    let made = bundle::<anyhow::Error>(
        scene,
        options,
        &mut |m, mesh| {
            bar.set_message(format!("mesh {m}: curvature"));
            curvature.importance(mesh)
        },
        &mut |m, p| {
            bar.set_message(format!("mesh {m}: simplify"));
            bar.set_length(p.input_triangles.saturating_sub(p.target_triangles) as u64);
            bar.set_position(p.input_triangles.saturating_sub(p.triangles) as u64);
        },
    )?;
    bar.finish_and_clear();
    Ok(made)
}

/// `out.glb` → `out_LOD<k>.glb`.
fn level_path(output: &Path, k: usize) -> PathBuf {
    let stem = output
        .file_stem()
        .map_or("lod".into(), |s| s.to_string_lossy());
    output.with_file_name(format!("{stem}_LOD{k}.glb"))
}

fn print_table(report: &Report) {
    println!(
        "{} → {} ({:.2} s, curvature weight {})",
        report.input, report.output, report.seconds, report.curvature_weight
    );
    for mesh in report.meshes {
        println!(
            "mesh {}{}: simplify {:.2} s, measure {:.2} s",
            mesh.mesh,
            mesh.name
                .as_deref()
                .map(|n| format!(" ({n})"))
                .unwrap_or_default(),
            mesh.simplify_seconds,
            mesh.measure_seconds
        );
        println!(
            "  {:>5} {:>10} {:>12} {:>12} {:>12}",
            "level", "triangles", "hausdorff", "rms", "coverage"
        );
        for (k, l) in mesh.levels.iter().enumerate() {
            println!(
                "  {:>5} {:>10} {:>12.3e} {:>12.3e} {:>12.3e}",
                k, l.triangles, l.hausdorff, l.rms, l.coverage
            );
        }
    }
    for s in &report.split {
        println!("wrote {s}");
    }
}

/// `lod --json`'s image-space metric per level: at a fixed view size and at the level's own
/// switching size.
mod screen {
    use anyhow::Context as _;
    use curvlod_io::{Node, Scene, SceneMesh};
    use curvlod_metrics::screen::{
        resolution_for_diameter, ScreenOptions, ScreenReference, ScreenSummary,
    };
    use serde::Serialize;

    /// One level against its source mesh.
    #[derive(Serialize)]
    pub struct LevelScreen {
        /// At `--screen-resolution`.
        pub fixed: ScreenSummary,
        /// The bounding sphere's diameter in pixels at the coverage where this level is first
        /// shown (the previous level's threshold; the whole viewport for level 0).
        pub switching_pixels: f64,
        /// At that size (its view side capped at `--screen-max-resolution`).
        pub at_switching_size: ScreenSummary,
    }

    fn merged(mesh: &SceneMesh) -> anyhow::Result<curvlod_mesh::Mesh> {
        let single = Scene {
            nodes: vec![Node {
                mesh: Some(0),
                ..Node::default()
            }],
            roots: vec![0],
            meshes: vec![mesh.clone()],
            ..Scene::default()
        };
        single
            .merged_meshes()
            .context("cannot merge a mesh's primitives")
    }

    pub fn measure(
        scene: &Scene,
        made: &curvlod_lod::Bundle,
        args: &super::Args,
    ) -> anyhow::Result<Vec<Vec<LevelScreen>>> {
        let mut out = Vec::new();
        for (m, ids) in &made.levels {
            let coverage: Vec<f32> = made
                .reports
                .iter()
                .find(|r| r.mesh == *m)
                .map(|r| r.levels.iter().map(|l| l.coverage).collect())
                .unwrap_or_default();
            let original = merged(&scene.meshes[*m])?;
            let options = ScreenOptions {
                resolution: args.screen_resolution,
                ..ScreenOptions::default()
            };
            let fixed = ScreenReference::new(&original, &options)
                .with_context(|| format!("cannot render mesh {m}"))?;
            let mut levels = Vec::new();
            for (k, &id) in ids.iter().enumerate() {
                let level = merged(&made.scene.meshes[id])?;
                let shown_from = match k {
                    0 => 1.0,
                    _ => coverage.get(k - 1).map_or(1.0, |&c| c as f64),
                };
                let switching_pixels =
                    args.resolution as f64 * (4.0 * shown_from / std::f64::consts::PI).sqrt();
                let at = |resolution| {
                    let options = ScreenOptions {
                        resolution,
                        ..ScreenOptions::default()
                    };
                    ScreenReference::new(&original, &options)
                        .map(|r| r.compare(&level).summary())
                        .with_context(|| format!("cannot render mesh {m}"))
                };
                levels.push(LevelScreen {
                    fixed: fixed.compare(&level).summary(),
                    switching_pixels,
                    at_switching_size: at(resolution_for_diameter(switching_pixels)
                        .min(args.screen_max_resolution.max(1)))?,
                });
            }
            out.push(levels);
        }
        Ok(out)
    }
}
