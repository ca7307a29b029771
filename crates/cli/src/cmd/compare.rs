//! `curvlod compare`: the arguments and the printing around `curvlod_compare` (plain and
//! curvature-guided decimation of one model at several ratios,
//! and with `--peers` fast-simplification and pymeshlab at the same triangle counts, every
//! result measured against the input by curvlod-metrics. Writes DIR/report.md,
//! DIR/report.json, DIR/error.png (error against triangle count), DIR/pictures.png (the
//! results side by side) and DIR/screen-worst.png (the view where a result looks most
//! different from the input: input, result, FLIP error map)).

use std::path::PathBuf;

use anyhow::{bail, Context as _};
use curvlod_compare::{CompareOptions, PeersOptions, DEFAULT_CURVATURE_WEIGHT, PEER_METHODS};
use curvlod_metrics::screen::ScreenOptions;
use curvlod_metrics::MetricsOptions;
use indicatif::{ProgressBar, ProgressStyle};

use crate::importance::{CurvatureArgs, GuidanceArgs};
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
    /// The form of guidance of the guided run.
    #[command(flatten)]
    pub form: GuidanceArgs,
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
    #[arg(long, value_delimiter = ',', default_value = PEER_METHODS)]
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

/// The default radii, those of `simplify` and `lod`.
const DEFAULT_RADII: &str = "0.02,0.05,0.1";

pub fn run(ctx: &super::Context, args: Args) -> anyhow::Result<()> {
    check(&args)?;
    let model = input::load_surface(&args.input)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let mut options = CompareOptions::default();
    options.ratios = args.ratio.clone();
    let curvature = CurvatureArgs {
        curvature_weight: args.curvature_weight,
        radius: args.radius.clone(),
        absolute: args.absolute,
        max_voxels: args.max_voxels,
        form: args.form.clone(),
    };
    options.curvature_weight = curvature.lambda();
    options.importance = curvature.options();
    options.form = args.form.guidance.into();
    options.rank_importance = args.form.rank_importance;
    options.lock_important = args.form.lock_curved.map(|k| k / 100.0);
    options.engine = args.engine.into();
    if args.peers {
        let mut peers = PeersOptions::default();
        if let Some(script) = &args.peers_script {
            peers.script = script.clone();
        }
        peers.python = args.peers_python.clone();
        peers.methods = args.peer_methods.clone();
        peers.work_dir = args.out.clone();
        options.peers = Some(peers);
    }
    options.metrics = MetricsOptions::default()
        .with_samples(args.samples)
        .with_edge_samples(args.samples);
    options.screen_resolution = args.screen_resolution;
    options.picture_size = args.picture_size;
    options.curvature_colors = args.curvature_colors;
    let progress = if ctx.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(0).with_style(
            ProgressStyle::with_template("{bar:30} {pos}/{len} {msg} ({elapsed})")
                .expect("the template is valid"),
        )
    };
    let input_name = args.input.display().to_string();
    let made = curvlod_compare::run_saying(
        &model.mesh,
        &input_name,
        &options,
        &|p| {
            progress.set_length(p.total);
            progress.set_position(p.done);
            progress.set_message(format!("{} (result {})", p.stage, p.item + 1));
        },
        &|m| progress.println(m),
    )?;
    if let Some(w) = &made.curvature_warning {
        progress.suspend(|| eprintln!("warning: curvature: {w}"));
    }
    progress.set_message("pictures");
    made.write(&args.out)?;
    progress.finish_and_clear();

    if args.json {
        println!("{}", made.json());
    } else if !ctx.quiet {
        print!("{}", curvlod_compare::table(&made.report));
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
    args.form.check()?;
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
