//! `curvlod simplify`: quadric edge-collapse decimation of one mesh file, optionally guided by
//! control-sphere curvature.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::bail;
use clap::ArgGroup;
use curvlod_decimate::{simplify_with_progress, SimplifyOptions, SimplifyReport, Target};
use curvlod_io::GlbOptions;
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

use crate::importance::CurvatureArgs;
use crate::input;

/// Runs shorter than this many input triangles get no progress bar: they finish in well under
/// a second.
const PROGRESS_MIN_TRIANGLES: usize = 100_000;

/// Simplify a mesh by quadric edge collapse, keeping attributes, seams and borders.
#[derive(clap::Args)]
#[command(
    group(ArgGroup::new("target").required(true).multiple(true).args(["ratio", "triangles", "max_error"])),
    after_help = "Examples:
  curvlod simplify bunny.ply -o bunny-10.ply --ratio 0.1
  curvlod simplify scene.glb -o scene-lod.glb --triangles 5000 --curvature-weight 4
  curvlod simplify scan.obj -o scan.obj.ply --max-error 0.001 --lock-border --json

--max-error alone simplifies as far as the bound allows; with --ratio or --triangles it stops
at whichever comes first. Output format follows the extension: .ply, .obj, .glb."
)]
pub struct Args {
    /// The mesh file (OBJ, PLY, STL, OFF, glTF, GLB) or a built-in shape (`builtin:blob`, ...).
    pub input: PathBuf,
    /// Where to write the result (.ply, .obj or .glb); never the input itself.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Keep this fraction of the triangles (0..=1).
    #[arg(long, conflicts_with = "triangles")]
    pub ratio: Option<f32>,
    /// Keep this many triangles.
    #[arg(long)]
    pub triangles: Option<usize>,
    /// Largest collapse error allowed, as a fraction of the bounding-box diagonal.
    #[arg(long)]
    pub max_error: Option<f32>,
    /// How curvature guides the collapses.
    #[command(flatten)]
    pub curvature: CurvatureArgs,
    /// Keep every boundary vertex where it is.
    #[arg(long)]
    pub lock_border: bool,
    /// Ignore normals, UVs and colours (and write positions only).
    #[arg(long)]
    pub no_attributes: bool,
    /// The collapse engine: `passes` (fast, nearly greedy quality) or `greedy` (the exact
    /// cheapest-first order).
    #[arg(long, value_enum, default_value_t = super::EngineArg::default_engine())]
    pub engine: super::EngineArg,
    /// How seams constrain the collapses: `strict` keeps UV seams and material borders,
    /// `permissive` lets collapses cross them where the attributes barely jump, `auto` is
    /// strict until that runs out short of the target.
    #[arg(long, value_enum, default_value_t = super::SeamsArg::Strict)]
    pub seams: super::SeamsArg,
    /// The escalation ladder, stages separated by commas, tried in order when the run stops
    /// short of its target (default: none, or `seams,prune,holes,place,rims,turn,swap,bubbles,handles` under
    /// `--seams auto`; `seams,prune,holes,place,rims,turn,swap,bubbles,handles,border` is every stage).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub ladder: Vec<super::StageArg>,
    /// With a .glb output: quantize the geometry (KHR_mesh_quantization at gltfpack's
    /// default precisions: positions 14 bits, normals 8, UVs 12).
    #[arg(long)]
    pub quantize: bool,
    /// With a .glb output: compress the geometry (EXT_meshopt_compression, required).
    #[arg(long)]
    pub compress: bool,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

/// What `simplify` reports, as printed with `--json`.
#[derive(Serialize)]
struct Report {
    input: String,
    output: String,
    input_triangles: usize,
    target_triangles: usize,
    triangles: usize,
    collapses: usize,
    max_error: f64,
    stop: String,
    /// When the target was missed: every edge left, by what forbids its collapse.
    blocked: std::collections::BTreeMap<&'static str, usize>,
    /// Collapses the engine tried and the checks refused, by reason.
    refused: std::collections::BTreeMap<&'static str, usize>,
    engine: super::EngineArg,
    seams: super::SeamsArg,
    /// Where collapses started crossing seams, if they did.
    permissive_from: Option<usize>,
    /// Triangles turned over to wind their component consistently (written back as they were).
    reoriented: usize,
    /// Back sides of other triangles, simplified with them and written back.
    double_sided: usize,
    /// Duplicates of other triangles, simplified with them and written back.
    duplicates: usize,
    /// The escalation ladder's stages the run used, each from the triangle count where it
    /// applied.
    relaxed: Vec<curvlod_lod::RelaxedStage>,
    /// Components removed whole (`prune` stage).
    pruned: curvlod_lod::PrunedSummary,
    /// Bubbles removed (`bubbles` stage).
    bubbles: curvlod_lod::BubblesSummary,
    /// Holes of three edges closed (`holes` stage, or `border`).
    closed_holes: usize,
    /// When the target was missed: the fewest triangles the output's topology allows.
    topology_floor: Option<curvlod_lod::FloorSummary>,
    /// Interior edges swapped to let collapses through (`swap` stage).
    swaps: usize,
    /// Handles cut (`handles` stage).
    handles: usize,
    curvature_weight: f32,
    curvature_seconds: f64,
    simplify_seconds: f64,
    /// Bytes of the file written (`.glb` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    bytes: Option<usize>,
    /// Largest distance a vertex moved by quantization, relative to the bounding-box diagonal
    /// (`--quantize` only): the file's geometry is within this of the simplified mesh.
    #[serde(skip_serializing_if = "Option::is_none")]
    quantization_error: Option<f64>,
}

pub fn run(ctx: &super::Context, args: Args) -> anyhow::Result<()> {
    input::check_not_input(&args.input, &args.output)?;
    args.curvature.form.check()?;
    check_output(&args.output)?;
    let is_glb = args
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("glb"));
    if (args.quantize || args.compress) && !is_glb {
        bail!(
            "--quantize and --compress are for .glb outputs; {} is not one",
            args.output.display()
        );
    }
    let model = input::load_surface(&args.input)?;
    let mesh = &model.mesh;
    let started = Instant::now();
    let guidance = args.curvature.guidance(mesh)?;
    let curvature_seconds = started.elapsed().as_secs_f64();
    let mut options = SimplifyOptions::default();
    options.target = match (args.ratio, args.triangles) {
        (Some(r), _) => Target::Ratio(r),
        (None, Some(n)) => Target::Triangles(n),
        (None, None) => Target::Triangles(0),
    };
    options.max_error = args.max_error;
    options.lock_border = args.lock_border;
    options.attributes = !args.no_attributes;
    options.locked_vertices = args.curvature.form.locked(guidance.as_ref());
    options.guidance = guidance;
    options.engine = args.engine.into();
    options.seams = args.seams.into();
    options.ladder = args.ladder.iter().map(|&s| s.into()).collect();
    let bar =
        (!ctx.quiet && !args.json && mesh.triangle_count() >= PROGRESS_MIN_TRIANGLES).then(|| {
            let bar = ProgressBar::new(0);
            bar.set_style(
                ProgressStyle::with_template("simplify {bar:40} {pos}/{len} triangles removed")
                    .expect("a valid template"),
            );
            bar
        });
    let started = Instant::now();
    let result = simplify_with_progress(mesh, &options, &|p| {
        if let Some(bar) = &bar {
            bar.set_length(p.total);
            bar.set_position(p.done);
        }
    })?;
    let simplify_seconds = started.elapsed().as_secs_f64();
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    // With the input's materials for OBJ and glTF, and for glTF its textures, samplers and
    // images too.
    let written = curvlod_io::Model {
        mesh: result.mesh,
        ..model
    };
    let glb = GlbOptions::default()
        .with_optimize(true)
        .with_quantize(args.quantize)
        .with_compress(args.compress);
    let sizes = curvlod_io::write(&args.output, &written, &glb)?;
    let mut report = report(&args, &result.report, curvature_seconds, simplify_seconds);
    report.bytes = sizes.map(|s| s.total);
    if args.quantize {
        let diagonal = written
            .mesh
            .bounding_box()
            .map_or(0.0, |b| b.diagonal() as f64);
        report.quantization_error = curvlod_io::PositionGrid::over([&written.mesh])
            .map(|g| g.max_error() as f64 / diagonal.max(f64::MIN_POSITIVE));
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else if !ctx.quiet {
        println!(
            "{} → {}: {} → {} triangles (target {}), largest collapse error {:.3e} of the diagonal, stopped: {}, {:.2} s",
            report.input,
            report.output,
            report.input_triangles,
            report.triangles,
            report.target_triangles,
            report.max_error,
            report.stop,
            report.simplify_seconds + report.curvature_seconds,
        );
        if let Some(b) = result.report.blocked.dominant() {
            println!(
                "target missed: of the {} edges left, {} are blocked by {} (see --json \"blocked\")",
                result.report.blocked.total(),
                result.report.blocked.get(b),
                b.name()
            );
        }
        if let Some(floor) = &report.topology_floor {
            println!("{}", floor.describe());
        }
    }
    Ok(())
}

fn report(
    args: &Args,
    r: &SimplifyReport,
    curvature_seconds: f64,
    simplify_seconds: f64,
) -> Report {
    Report {
        input: args.input.display().to_string(),
        output: args.output.display().to_string(),
        input_triangles: r.input_triangles,
        target_triangles: r.target_triangles,
        triangles: r.triangles,
        collapses: r.collapses,
        max_error: r.max_error,
        stop: format!("{:?}", r.stop),
        blocked: r.blocked.named().into_iter().collect(),
        refused: r.refused.named().into_iter().collect(),
        engine: args.engine,
        seams: args.seams,
        permissive_from: r.permissive_from,
        reoriented: r.reoriented,
        double_sided: r.double_sided,
        duplicates: r.duplicates,
        relaxed: curvlod_lod::RelaxedStage::of(r),
        pruned: curvlod_lod::PrunedSummary::of(r),
        bubbles: curvlod_lod::BubblesSummary::of(r),
        closed_holes: r.closed_holes,
        topology_floor: curvlod_lod::FloorSummary::of(r),
        swaps: r.swaps,
        handles: r.handles,
        curvature_weight: args.curvature.lambda(),
        curvature_seconds,
        simplify_seconds,
        bytes: None,
        quantization_error: None,
    }
}

/// Refuses an output no writer takes, before any work is done.
fn check_output(path: &Path) -> anyhow::Result<()> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    if !curvlod_io::WRITE_EXTENSIONS.contains(&ext.as_str()) {
        bail!(
            "cannot write {}: the output must end in .ply, .obj or .glb",
            path.display()
        );
    }
    Ok(())
}
