//! `curvlod compare`: plain and curvature-guided decimation of one model at several ratios,
//! and with `--peers` fast-simplification and pymeshlab at the same triangle counts, every
//! result measured against the input by curvlod-metrics. Writes DIR/report.md,
//! DIR/report.json, DIR/error.png (error against triangle count), DIR/pictures.png (the
//! results side by side) and DIR/screen-worst.png (the view where a result looks most
//! different from the input: input, result, FLIP error map).

mod peers;
mod pictures;

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context as _};
use curvlod_decimate::{simplify, SimplifyOptions, Target};
use curvlod_mesh::Mesh;
use curvlod_metrics::screen::{ScreenFidelity, ScreenOptions, ScreenReference};
use curvlod_metrics::{Comparison, MetricsOptions};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

use crate::importance::CurvatureArgs;
use crate::input;

/// Compare plain and curvature-guided decimation (and the peers) on one model.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  curvlod compare bunny.ply --out cmp/
  curvlod compare builtin:blob --ratio 0.25,0.05 --curvature-weight 4 --out cmp/ --json
  curvlod compare fandisk.obj --peers --curvature-colors --out cmp/

Geometry only: normals, UVs and colours are dropped first, so that every method sees the same
surface. Errors are relative to the input's bounding-box diagonal. With --peers, the Python
peers (peers/peers.py) run in the venv .venv-peers at the repository root, which
`bash peers/setup.sh` creates (it is created on demand when missing).")]
pub struct Args {
    /// The mesh file (OBJ, PLY, STL, OFF, glTF, GLB) or a built-in shape (`builtin:blob`, ...).
    pub input: PathBuf,
    /// Target ratios of the input's triangle count, one level each.
    #[arg(long, value_delimiter = ',', default_value = "0.5,0.1,0.02")]
    pub ratio: Vec<f32>,
    /// λ of the curvature-guided run: each collapse costs `quadric · (1 + λ·importance)`.
    /// 0 runs the plain decimation only.
    #[arg(long, default_value_t = DEFAULT_CURVATURE_WEIGHT)]
    pub curvature_weight: f32,
    /// Control-sphere radii of the importance, relative to the longest bounding-box side
    /// unless --absolute; the importance is the largest scaled curvature over them.
    #[arg(long, value_delimiter = ',', default_value = DEFAULT_RADII)]
    pub radius: Vec<f64>,
    /// Radii in model units.
    #[arg(long)]
    pub absolute: bool,
    /// The collapse engine: `passes` (fast, nearly greedy quality) or `greedy` (the exact
    /// cheapest-first order).
    #[arg(long, value_enum, default_value_t = super::EngineArg::default_engine())]
    pub engine: super::EngineArg,
    /// The curvature's voxel budget (surface pieces of its lattice). Beyond it the lattice
    /// is coarsened, with a warning [default: 2^20 plus 1024 per triangle, at most 2^22].
    #[arg(long, value_name = "N")]
    pub max_voxels: Option<u64>,
    /// Also run fast-simplification (with and without preserve_border) and pymeshlab's
    /// quadric edge collapse (default, quality and curvature-weighted settings).
    #[arg(long)]
    pub peers: bool,
    /// The peers script [default: peers/peers.py in curvlod's source tree].
    #[arg(long, env = "CURVLOD_PEERS_SCRIPT", value_name = "PEERS.PY")]
    pub peers_script: Option<PathBuf>,
    /// The Python that runs the peers [default: .venv-peers/bin/python beside the script's
    /// folder, created with the script's setup.sh when missing].
    #[arg(long, env = "CURVLOD_PEERS_PYTHON", value_name = "PYTHON")]
    pub peers_python: Option<PathBuf>,
    /// Where the report, plot and pictures go (created if missing).
    #[arg(long, short)]
    pub out: PathBuf,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    /// The peers to run (peers.py's names), with --peers.
    #[arg(long, value_delimiter = ',', default_value = peers::METHODS)]
    pub peer_methods: Vec<String>,
    /// Random surface samples per mesh for the metrics, and as many edge samples (on top of
    /// the vertices).
    #[arg(long, default_value_t = MetricsOptions::default().samples)]
    pub samples: usize,
    /// The side of each picture in pixels.
    #[arg(long, default_value_t = 240)]
    pub picture_size: u32,
    /// The side in pixels of each of the 14 views (6 axes, 8 diagonals) of the image-space
    /// metric: silhouette mismatch, depth error and FLIP against the input. 0 skips it.
    #[arg(long, default_value_t = ScreenOptions::default().resolution)]
    pub screen_resolution: u32,
    /// Also write DIR/pictures-curvature.png, each mesh coloured by its own control-sphere
    /// curvature at the first radius.
    #[arg(long)]
    pub curvature_colors: bool,
}

/// The default λ. No λ is best everywhere (BENCHMARKS.md, "Curvature-guided vs plain"); at 1
/// the RMS distance stays within a few percent of plain on every scan measured while the
/// Hausdorff distance of coarse organic levels drops by up to a quarter.
const DEFAULT_CURVATURE_WEIGHT: f32 = 1.0;
/// The default radii, those of `simplify` and `lod`.
const DEFAULT_RADII: &str = "0.02,0.05,0.1";

/// The method names curvlod's own runs carry in the report.
pub const PLAIN: &str = "curvlod-plain";
/// See [`PLAIN`].
pub const GUIDED: &str = "curvlod-curvature";

/// Everything `compare` measured, as written to report.json.
#[derive(Serialize)]
pub struct Report {
    /// The input as given.
    pub input: String,
    /// Positions of the input.
    pub vertices: usize,
    /// Triangles of the input.
    pub triangles: usize,
    /// The input's bounding-box diagonal: the unit of every distance.
    pub diagonal: f64,
    /// λ of the guided run.
    pub curvature_weight: f32,
    /// The collapse engine of curvlod's runs.
    pub engine: super::EngineArg,
    /// The control-sphere radii.
    pub radii: Vec<f64>,
    /// Whether the radii are in model units.
    pub absolute: bool,
    /// Wall time of the curvature field on the input (included in the guided run's seconds).
    pub curvature_seconds: f64,
    /// The metrics' sampling.
    pub metrics: MetricsOptions,
    /// Versions and settings of the peers, when they ran.
    pub peers: Option<serde_json::Value>,
    /// One row per method and level.
    pub results: Vec<Row>,
}

/// One method at one level.
#[derive(Clone, Serialize)]
pub struct Row {
    /// `curvlod-plain`, `curvlod-curvature` or a peer's name.
    pub method: String,
    /// The level's ratio as asked.
    pub ratio: f32,
    /// The triangle count the method was asked for.
    pub target_triangles: usize,
    /// The triangle count it reached.
    pub triangles: usize,
    /// Wall time of the simplification (for the curvature-guided methods, with their
    /// curvature); never reading, converting or measuring.
    pub seconds: f64,
    /// Symmetric Hausdorff distance over the diagonal.
    pub hausdorff: f64,
    /// Symmetric mean distance over the diagonal (the larger one-sided mean).
    pub mean: f64,
    /// Symmetric RMS distance over the diagonal (the larger one-sided RMS).
    pub rms: f64,
    /// Mean normal deviation, degrees.
    pub normal_deviation_degrees: f64,
    /// 95th percentile of the normal deviation, degrees.
    pub normal_deviation_p95_degrees: f64,
    /// The smallest angle of any triangle, degrees.
    pub min_angle_degrees: f64,
    /// The share of triangles with a smallest angle under 5°.
    pub sliver_share: f64,
    /// The image-space metric over the 14 views, unless `--screen-resolution 0`.
    pub screen: Option<ScreenFidelity>,
}

/// A simplified mesh before it is measured.
pub struct Simplification {
    method: String,
    ratio: f32,
    target_triangles: usize,
    seconds: f64,
    mesh: Mesh,
}

pub fn run(ctx: &super::Context, args: Args) -> anyhow::Result<()> {
    check(&args)?;
    let model = input::load_surface(&args.input)?;
    // Geometry only: attribute quadrics would make curvlod trade distance for shading that
    // the peers do not see, and seams would split the peers' input along them.
    let mesh = Mesh::from_triangles(
        model.mesh.positions().to_vec(),
        model.mesh.triangles().to_vec(),
    )?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let guided = args.curvature_weight > 0.0;
    // Measurements join the count once the peers have said how many results there are.
    let steps = args.ratio.len() as u64 * (1 + u64::from(guided))
        + u64::from(guided)
        + u64::from(args.peers);
    let progress = if ctx.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(steps).with_style(
            ProgressStyle::with_template("{bar:30} {pos}/{len} {msg} ({elapsed})")
                .expect("the template is valid"),
        )
    };

    progress.set_message("curvature");
    let start = Instant::now();
    let importance = CurvatureArgs {
        curvature_weight: args.curvature_weight,
        radius: args.radius.clone(),
        absolute: args.absolute,
        max_voxels: args.max_voxels,
    }
    .importance(&mesh)?;
    let curvature_seconds = start.elapsed().as_secs_f64();
    if guided {
        progress.inc(1);
    }

    let mut results = Vec::new();
    for &ratio in &args.ratio {
        let runs = [(PLAIN, 0.0)]
            .into_iter()
            .chain(guided.then_some((GUIDED, args.curvature_weight)));
        for (method, lambda) in runs {
            progress.set_message(format!("{method} at ratio {ratio}"));
            let options = SimplifyOptions {
                target: Target::Ratio(ratio),
                attributes: false,
                curvature_weight: lambda,
                importance: if lambda > 0.0 {
                    importance.clone()
                } else {
                    Vec::new()
                },
                engine: args.engine.into(),
                ..SimplifyOptions::default()
            };
            let start = Instant::now();
            let simplified = simplify(&mesh, &options)?;
            let mut seconds = start.elapsed().as_secs_f64();
            if lambda > 0.0 {
                seconds += curvature_seconds;
            }
            results.push(Simplification {
                method: method.to_string(),
                ratio,
                target_triangles: simplified.report.target_triangles,
                seconds,
                mesh: simplified.mesh,
            });
            progress.inc(1);
        }
    }

    let peers_info = if args.peers {
        progress.set_message("peers (Python)");
        // The peers aim at what curvlod's LOD chain reached: the guided levels when there
        // are any, as `curvlod lod` builds them.
        let levels: Vec<(f32, usize)> = results
            .iter()
            .filter(|r| r.method == if guided { GUIDED } else { PLAIN })
            .map(|r| (r.ratio, r.mesh.triangle_count()))
            .collect();
        let run = peers::run(&args, &mesh, &levels, &progress)?;
        results.extend(run.results);
        progress.inc(1);
        Some(run.info)
    } else {
        None
    };

    let options = MetricsOptions {
        samples: args.samples,
        edge_samples: args.samples,
        ..MetricsOptions::default()
    };
    let reference = (args.screen_resolution > 0)
        .then(|| {
            let options = ScreenOptions {
                resolution: args.screen_resolution,
                ..ScreenOptions::default()
            };
            ScreenReference::new(&mesh, &options)
        })
        .transpose()
        .context("cannot render the input")?;
    let mut rows = Vec::with_capacity(results.len());
    let mut diagonal = 0.0;
    progress.inc_length(results.len() as u64);
    for r in &results {
        progress.set_message(format!("measuring {} at ratio {}", r.method, r.ratio));
        let comparison = Comparison::new(&mesh, &r.mesh, &options)
            .with_context(|| format!("cannot measure {} at ratio {}", r.method, r.ratio))?;
        let f = comparison.fidelity();
        let seen = reference.as_ref().map(|s| s.compare(&r.mesh));
        diagonal = f.distances.diagonal;
        let d = f.distances.symmetric_relative();
        rows.push(Row {
            method: r.method.clone(),
            ratio: r.ratio,
            target_triangles: r.target_triangles,
            triangles: r.mesh.triangle_count(),
            seconds: r.seconds,
            hausdorff: d.max,
            mean: d.mean,
            rms: d.rms,
            normal_deviation_degrees: f.normal_deviation.mean_degrees,
            normal_deviation_p95_degrees: f.normal_deviation.percentile_degrees,
            min_angle_degrees: f.quality.min_angle_degrees,
            sliver_share: f.quality.sliver_share,
            screen: seen,
        });
        progress.inc(1);
    }

    let report = Report {
        input: args.input.display().to_string(),
        vertices: mesh.vertex_count(),
        triangles: mesh.triangle_count(),
        diagonal,
        curvature_weight: args.curvature_weight,
        engine: args.engine,
        radii: args.radius.clone(),
        absolute: args.absolute,
        curvature_seconds,
        metrics: options,
        peers: peers_info,
        results: rows,
    };

    progress.set_message("pictures");
    let json = serde_json::to_string_pretty(&report)?;
    write(&args.out.join("report.json"), json.as_bytes())?;
    write(&args.out.join("report.md"), markdown(&report).as_bytes())?;
    write(&args.out.join("error.png"), &pictures::error_plot(&report)?)?;
    let meshes: Vec<&Mesh> = results.iter().map(|r| &r.mesh).collect();
    let size = args.picture_size;
    write(
        &args.out.join("pictures.png"),
        &pictures::side_by_side(&mesh, &report, &meshes, None, size)?,
    )?;
    let worst = report
        .results
        .iter()
        .enumerate()
        .filter_map(|(i, r)| r.screen.as_ref().map(|s| (i, s)))
        .max_by(|a, b| a.1.flip_max.total_cmp(&b.1.flip_max));
    if let (Some((i, s)), Some(reference)) = (worst, &reference) {
        let image = reference.difference_image(&results[i].mesh, s.worst_view);
        write(
            &args.out.join("screen-worst.png"),
            &pictures::rgba_png(&image)?,
        )?;
    }
    if args.curvature_colors {
        let colors = pictures::CurvatureColors::new(&args.radius, args.absolute, &mesh)?;
        write(
            &args.out.join("pictures-curvature.png"),
            &pictures::side_by_side(&mesh, &report, &meshes, Some(&colors), size)?,
        )?;
    }
    progress.finish_and_clear();

    if args.json {
        println!("{json}");
    } else if !ctx.quiet {
        print!("{}", table(&report));
        println!(
            "wrote report.md, report.json, error.png and pictures.png to {}",
            args.out.display()
        );
    }
    Ok(())
}

fn check(args: &Args) -> anyhow::Result<()> {
    if args.ratio.is_empty() {
        bail!("--ratio needs at least one ratio");
    }
    if let Some(r) = args.ratio.iter().find(|r| !(**r > 0.0 && **r <= 1.0)) {
        bail!("ratio {r} is outside (0, 1]");
    }
    if !(args.curvature_weight >= 0.0 && args.curvature_weight.is_finite()) {
        bail!(
            "--curvature-weight {} must be finite and >= 0",
            args.curvature_weight
        );
    }
    if args.screen_resolution > 1024 {
        bail!(
            "--screen-resolution {} is too large (at most 1024)",
            args.screen_resolution
        );
    }
    if args.picture_size < 16 {
        bail!(
            "--picture-size {} is too small (at least 16)",
            args.picture_size
        );
    }
    input::check_not_input(&args.input, &args.out)
}

/// Writes `bytes` to `path` atomically.
fn write(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    curvlod_io::write_atomic(path, |w| std::io::Write::write_all(w, bytes))
        .with_context(|| format!("cannot write {}", path.display()))
}

/// The results as a Markdown table, levels in order and methods in the order they ran.
fn table(report: &Report) -> String {
    let mut out = String::from(
        "| ratio | method | triangles | seconds | Hausdorff % | mean % | RMS % | normal dev. ° | normal p95 ° | min angle ° | slivers % | silhouette % | depth % | FLIP | FLIP worst |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut rows: Vec<&Row> = report.results.iter().collect();
    // Stable: methods keep their order within a level.
    rows.sort_by(|a, b| b.ratio.total_cmp(&a.ratio));
    for r in rows {
        let screen = match &r.screen {
            Some(s) => format!(
                "{:.3} | {:.4} | {:.4} | {:.4}",
                s.silhouette_mean * 100.0,
                s.depth_mean * 100.0,
                s.flip_mean,
                s.flip_max
            ),
            None => "- | - | - | -".to_string(),
        };
        out.push_str(&format!(
            "| {} | {} | {} | {:.3} | {:.4} | {:.4} | {:.4} | {:.2} | {:.2} | {:.2} | {:.2} | {screen} |\n",
            r.ratio,
            r.method,
            r.triangles,
            r.seconds,
            r.hausdorff * 100.0,
            r.mean * 100.0,
            r.rms * 100.0,
            r.normal_deviation_degrees,
            r.normal_deviation_p95_degrees,
            r.min_angle_degrees,
            r.sliver_share * 100.0,
        ));
    }
    out
}

/// report.md: what ran, the table, and the pictures.
fn markdown(report: &Report) -> String {
    let mut out = format!(
        "# curvlod compare: {}\n\n{} vertices, {} triangles, bounding-box diagonal {:.6}.\n\n",
        report.input, report.vertices, report.triangles, report.diagonal
    );
    out.push_str(&format!(
        "Curvature-guided: λ = {}, control-sphere radii {:?} ({}), importance = the largest \
         scaled curvature over the radii; curvature field {:.3} s (in the guided seconds).\n\n",
        report.curvature_weight,
        report.radii,
        if report.absolute {
            "model units"
        } else {
            "relative to the longest bounding-box side"
        },
        report.curvature_seconds
    ));
    if let Some(peers) = &report.peers {
        out.push_str(&format!(
            "Peers at curvlod's triangle counts, versions {}.\n\n",
            peers["versions"]
        ));
    }
    out.push_str(&format!(
        "Distances are symmetric (the larger of the two one-sided values), in percent of the \
         diagonal, from {} random samples per surface plus vertices and {} edge samples.\n\n",
        report.metrics.samples, report.metrics.edge_samples
    ));
    if let Some(s) = report.results.iter().find_map(|r| r.screen.as_ref()) {
        out.push_str(&format!(
            "Image space: each result and the input rendered from 14 views (6 axes, 8 \
             diagonals) at {0} × {0} pixels, 2 × 2 samples each, Lambert-shaded alike. \
             Silhouette: the samples only one of the two covers, in percent of the input's; \
             depth: the mean distance between the visible surfaces where both cover, in \
             percent of the diagonal; FLIP: the mean perceptual difference at {1} pixels per \
             degree (0 identical, 1 opposite), over the views and in the worst view. Means over \
             the 14 views.\n\n",
            s.resolution, s.pixels_per_degree
        ));
    }
    out.push_str(&table(report));
    out.push_str("\n![error against triangles](error.png)\n\n![the results](pictures.png)\n");
    let worst = report
        .results
        .iter()
        .filter_map(|r| r.screen.as_ref().map(|s| (r, s)))
        .max_by(|a, b| a.1.flip_max.total_cmp(&b.1.flip_max));
    if let Some((r, s)) = worst {
        let d = s.views[s.worst_view].direction;
        out.push_str(&format!(
            "\nThe view that differs most: {} at ratio {}, seen from ({:.2}, {:.2}, {:.2}), \
             mean FLIP {:.4} (input, result, FLIP error map from black to yellow):\n\n\
             ![worst view](screen-worst.png)\n",
            r.method, r.ratio, d[0], d[1], d[2], s.flip_max
        ));
    }
    out
}
