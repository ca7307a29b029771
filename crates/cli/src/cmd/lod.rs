//! `curvlod lod`: one model in, one GLB out, with every mesh's levels behind `MSFT_lod`.

use std::path::PathBuf;

use clap::ArgGroup;
use curvlod_batch::{lod_model_then, LodJob, LodReport};
use indicatif::{ProgressBar, ProgressStyle};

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
    #[command(flatten)]
    pub lod: LodFlags,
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

/// `lod --json`: the chain's report and, per source mesh and level, the image-space metric.
#[derive(serde::Serialize)]
struct JsonReport<'a> {
    #[serde(flatten)]
    report: &'a LodReport,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    screen: Vec<Vec<screen::LevelScreen>>,
}

/// What decides a LOD chain: shared by `lod` and `batch`.
#[derive(clap::Args, Clone, Debug)]
pub struct LodFlags {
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
    /// How seams constrain the collapses: `auto` keeps them (and every other rule) for every
    /// level it can, then climbs the escalation ladder for the coarser levels (permissive
    /// seams, then pruning of small pieces; the report's `relaxed` says where).
    #[arg(long, value_enum, default_value_t = super::SeamsArg::Auto)]
    pub seams: super::SeamsArg,
    /// The escalation ladder for the levels the rules so far cannot reach, stages separated
    /// by commas, tried in order (default: `seams,prune,holes,place,rims,turn,swap,bubbles,handles` under
    /// `--seams auto`, none otherwise; `seams,prune,holes,place,rims,turn,swap,bubbles,handles,border` is
    /// every stage).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub ladder: Vec<super::StageArg>,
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
    /// How each level is measured: `scaled` (a sample budget per level, fast) or `full`
    /// (every sample at every level; see BENCHMARKS.md for the difference).
    #[arg(long, value_enum, default_value_t = MeasureArg::Scaled)]
    pub measure: MeasureArg,
    /// Quantize the geometry (KHR_mesh_quantization at gltfpack's default precisions:
    /// positions 14 bits, normals 8, UVs 12); the levels are measured as quantized.
    #[arg(long)]
    pub quantize: bool,
    /// Compress the geometry (EXT_meshopt_compression, required by the file).
    #[arg(long)]
    pub compress: bool,
}

/// `--measure`.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum MeasureArg {
    /// A sample budget per level, refined near the largest distance.
    Scaled,
    /// Every sample at every level.
    Full,
}

impl LodFlags {
    /// The options as plain data, for the pipeline the CLI shares with the Python package.
    pub fn job(&self) -> LodJob {
        let job = LodJob {
            ratios: self.ratios.clone(),
            max_errors: self.max_errors.clone(),
            curvature_weight: self.curvature.curvature_weight,
            engine: self.engine.into(),
            seams: self.seams.into(),
            ladder: self.ladder.iter().map(|&s| s.into()).collect(),
            radius: self.curvature.radius.clone(),
            absolute: self.curvature.absolute,
            split: self.split,
            resolution: self.resolution,
            pixel_error: self.pixel_error,
            samples: self.samples,
            measure: match self.measure {
                MeasureArg::Scaled => curvlod_batch::MeasureKind::Scaled,
                MeasureArg::Full => curvlod_batch::MeasureKind::Full,
            },
            quantize: self.quantize,
            compress: self.compress,
            cells_per_radius: None,
        };
        if self.curvature.form.guided {
            job.guided()
        } else {
            job
        }
    }

    /// Checks what clap cannot: `lod` and `batch` take no guidance form but `--guided`.
    pub fn check(&self) -> anyhow::Result<()> {
        self.curvature.form.check_lod()
    }
}

pub fn run(ctx: &super::Context, args: Args) -> anyhow::Result<()> {
    curvlod_batch::check_output(&args.input, &args.output)?;
    args.lod.check()?;
    let model = input::load_surface(&args.input)?;
    let bar = progress_bar(ctx.quiet || args.json);
    let mut screen = Vec::new();
    let report = lod_model_then(
        &model,
        &args.input,
        &args.output,
        &args.lod.job(),
        &|p| show(&bar, p),
        &mut |scene, made| {
            if args.json && args.screen_resolution > 0 {
                screen = screen::measure(scene, made, &args)?;
            }
            Ok(())
        },
    )?;
    bar.finish_and_clear();
    if !ctx.quiet {
        for w in &report.warnings {
            eprintln!("warning: {w}");
        }
    }
    if args.json {
        let json = JsonReport {
            report: &report,
            screen,
        };
        println!("{}", serde_json::to_string_pretty(&json)?);
    } else if !ctx.quiet {
        print_table(&report);
    }
    Ok(())
}

pub fn progress_bar(quiet: bool) -> ProgressBar {
    if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(0).with_style(
            ProgressStyle::with_template("{msg} {bar:40} {pos}/{len} triangles removed")
                .expect("a valid template"),
        )
    }
}

/// Shows a LOD job's progress: `mesh M: curvature`, then `mesh M: simplify` with the
/// triangles removed.
pub fn show(bar: &ProgressBar, p: curvlod_mesh::Progress) {
    bar.set_message(format!("mesh {}: {}", p.item, p.stage));
    if p.stage == "simplify" {
        bar.set_length(p.total);
        bar.set_position(p.done);
    }
}

fn print_table(report: &LodReport) {
    println!(
        "{} → {} ({:.2} s, curvature weight {}, {} bytes{}{})",
        report.input,
        report.output,
        report.seconds,
        report.curvature_weight,
        report.bytes,
        if report.quantized { ", quantized" } else { "" },
        if report.compressed {
            ", compressed"
        } else {
            ""
        },
    );
    for mesh in &report.meshes {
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
            "  {:>5} {:>10} {:>12} {:>12} {:>12} {:>10}",
            "level", "triangles", "hausdorff", "rms", "coverage", "bytes"
        );
        for (k, l) in mesh.levels.iter().enumerate() {
            println!(
                "  {:>5} {:>10} {:>12.3e} {:>12.3e} {:>12.3e} {:>10}",
                k, l.triangles, l.hausdorff, l.rms, l.coverage, l.bytes
            );
        }
        let run = &mesh.run;
        if run.triangles > run.target_triangles {
            // The blocked map is by name; the most frequent blocker, first name on ties.
            let blocker = run
                .blocked
                .iter()
                .fold(None, |best: Option<(&str, usize)>, (&n, &c)| match best {
                    Some(b) if b.1 >= c => Some(b),
                    _ => Some((n, c)),
                });
            println!(
                "  the coarsest level stopped at {} triangles of its target {} ({}{})",
                run.triangles,
                run.target_triangles,
                run.stop,
                blocker.map_or(String::new(), |(n, c)| format!(
                    "; {c} of the edges left are blocked by {n}"
                )),
            );
            if let Some(floor) = &run.topology_floor {
                println!("  {}", floor.describe());
            }
        }
    }
    let levels: Vec<String> = report.level_bytes.iter().map(|b| b.to_string()).collect();
    println!(
        "geometry bytes per level: {}; file {} bytes",
        levels.join(", "),
        report.bytes
    );
    for (k, s) in report.split.iter().enumerate() {
        match report.split_bytes.get(k) {
            Some(b) => println!("wrote {s} ({b} bytes)"),
            None => println!("wrote {s}"),
        }
    }
}

/// `lod --json`'s image-space metric per level: at a fixed view size and at the level's own
/// switching size.
mod screen {
    use anyhow::Context as _;
    use curvlod_io::{Scene, SceneMesh};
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
        curvlod_lod::merge_mesh(mesh)
            .map_err(|e| anyhow::anyhow!("cannot merge a mesh's primitives: {e}"))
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
            let options = ScreenOptions::default().with_resolution(args.screen_resolution);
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
                    args.lod.resolution as f64 * (4.0 * shown_from / std::f64::consts::PI).sqrt();
                let at = |resolution| {
                    let options = ScreenOptions::default().with_resolution(resolution);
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
