//! `curvlod curvature`: the control-sphere measure at several radii, written per vertex.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _};
use curvlod_curvature::{
    control_sphere_with_progress, ControlSphereOptions, CurvatureField, PointPlacement,
};
use curvlod_mesh::Mesh;
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

use crate::input;

/// Where each marked voxel's point sits.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Points {
    /// On the surface: the centroid of the surface inside the voxel (default).
    Surface,
    /// The voxel centre (the paper's variant; noisier on tilted surfaces).
    Centers,
}

/// Compute the control-sphere curvature at several radii.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  curvlod curvature bunny.ply --radius 0.02,0.05,0.1 -o bunny-curv.ply\n  curvlod curvature blade.ply --radius 0.05 -o blade.glb --plot gf.png --json\n  curvlod curvature builtin:sphere --radius 0.1 --exact -o sphere.csv"
)]
pub struct Args {
    /// The mesh file (OBJ, PLY, STL, OFF, glTF, GLB) or a built-in shape (`builtin:blob`, ...).
    pub input: PathBuf,
    /// Control-sphere radii, relative to the longest bounding-box side unless `--absolute`.
    #[arg(long, short, value_delimiter = ',', required = true)]
    pub radius: Vec<f64>,
    /// Weight of the count term N/OptPlane.
    #[arg(long, default_value_t = 0.0)]
    pub w1: f64,
    /// Weight of the plane-fit term statFitPlane.
    #[arg(long, default_value_t = 1.0)]
    pub w2: f64,
    /// Where each marked voxel's point sits.
    #[arg(long, value_enum, default_value = "surface")]
    pub points: Points,
    /// One octree depth for every radius (default: per radius, h <= R/10).
    #[arg(long)]
    pub depth: Option<u32>,
    /// Integrate over the triangles inside each ball instead of voxelizing (the h -> 0 limit).
    #[arg(long)]
    pub exact: bool,
    /// Radii are in model units.
    #[arg(long)]
    pub absolute: bool,
    /// The voxel budget: the most surface pieces (triangle-voxel overlaps, estimated before
    /// voxelizing) the lattice may have; memory and time grow with them (about 90 bytes
    /// each at the peak). Beyond it the finest depth is lowered until the estimate fits, with
    /// a warning here and in the JSON [default: 2^20 plus 1024 per triangle, at most 2^22].
    #[arg(long, value_name = "N")]
    pub max_voxels: Option<u64>,
    /// Output: `.ply` (binary, one float property per radius), `.csv` (vertex, x, y, z, one
    /// column per radius) or `.glb` (vertex colours: one hue per radius, brighter = more
    /// curved). Undefined values are NaN (black in GLB).
    #[arg(long, short)]
    pub output: Option<PathBuf>,
    /// Draw GF per vertex index, one series per radius, to this PNG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Print per-radius statistics as JSON.
    #[arg(long)]
    pub json: bool,
}

/// One radius's statistics, as printed with `--json`.
#[derive(Serialize)]
struct ScaleReport {
    radius: f64,
    relative_radius: f64,
    depth: Option<u32>,
    cell_size: Option<f64>,
    gf_mean: f64,
    gf_std: f64,
    gf_min: f64,
    gf_max: f64,
    undefined: usize,
    seconds: f64,
    /// True when the voxel budget gave this radius a coarser lattice than h <= R/10.
    coarsened: bool,
}

#[derive(Serialize)]
struct Report {
    file: String,
    vertices: usize,
    triangles: usize,
    octree_seconds: f64,
    seconds: f64,
    /// Surface pieces of the lattice (0 with --exact), their estimate and the budget.
    voxels: usize,
    estimated_voxels: u64,
    max_voxels: u64,
    /// Set when the voxel budget coarsened the lattice.
    warning: Option<String>,
    scales: Vec<ScaleReport>,
}

pub fn run(ctx: &super::Context, args: Args) -> anyhow::Result<()> {
    if let Some(out) = &args.output {
        input::check_not_input(&args.input, out)?;
        extension(out)?;
    }
    let model = input::load_surface(&args.input)?;
    let mesh = &model.mesh;
    let options = ControlSphereOptions::default()
        .with_w1(args.w1)
        .with_w2(args.w2)
        .with_points(match args.points {
            Points::Surface => PointPlacement::Surface,
            Points::Centers => PointPlacement::Centers,
        })
        .with_depth(args.depth)
        .with_exact(args.exact)
        .with_absolute(args.absolute)
        .with_max_voxels(args.max_voxels);
    let bar = if ctx.quiet {
        ProgressBar::hidden()
    } else {
        let bar = ProgressBar::new((mesh.vertex_count() * args.radius.len()) as u64);
        bar.set_style(
            ProgressStyle::with_template("curvature {bar:40} {pos}/{len} vertex-scales {elapsed}")
                .expect("the template is valid"),
        );
        bar
    };
    let start = std::time::Instant::now();
    let field =
        control_sphere_with_progress(mesh, &args.radius, &options, &|p| bar.set_position(p.done))
            .context("cannot compute the curvature")?;
    let seconds = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    if let Some(out) = &args.output {
        write(out, mesh, &field).with_context(|| format!("cannot write {}", out.display()))?;
    }
    if let Some(png) = &args.plot {
        plot(png, &field).with_context(|| format!("cannot draw {}", png.display()))?;
    }
    let report = Report {
        file: args.input.display().to_string(),
        vertices: mesh.vertex_count(),
        triangles: mesh.triangle_count(),
        octree_seconds: field.octree_seconds,
        seconds,
        voxels: field.voxels,
        estimated_voxels: field.estimated_voxels,
        max_voxels: field.max_voxels,
        warning: field.warning(),
        scales: field
            .scales
            .iter()
            .map(|s| ScaleReport {
                radius: s.radius,
                relative_radius: s.relative_radius,
                depth: s.depth,
                cell_size: s.cell_size,
                gf_mean: s.stats.mean,
                gf_std: s.stats.std,
                gf_min: s.stats.min,
                gf_max: s.stats.max,
                undefined: s.stats.undefined,
                seconds: s.stats.seconds,
                coarsened: s.coarsened,
            })
            .collect(),
    };
    if let Some(w) = &report.warning {
        eprintln!("warning: {w}");
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else if !ctx.quiet {
        println!(
            "{}: {} vertices, octree {:.3} s, total {:.3} s",
            report.file, report.vertices, report.octree_seconds, report.seconds
        );
        for s in &report.scales {
            println!(
                "  R = {:<8} GF mean {:.4} std {:.4} min {:.4} max {:.4}  undefined {}  {:.3} s",
                s.radius, s.gf_mean, s.gf_std, s.gf_min, s.gf_max, s.undefined, s.seconds
            );
        }
    }
    Ok(())
}

enum Output {
    Ply,
    Csv,
    Glb,
}

fn extension(path: &Path) -> anyhow::Result<Output> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    Ok(match ext.as_deref() {
        Some("ply") => Output::Ply,
        Some("csv") => Output::Csv,
        Some("glb") => Output::Glb,
        _ => bail!(
            "unknown output type {}: use .ply, .csv or .glb",
            path.display()
        ),
    })
}

/// A property or column name for a radius: `curvature_r0_05`.
fn column(radius: f64) -> String {
    format!("curvature_r{radius}").replace(['.', '-'], "_")
}

fn write(path: &Path, mesh: &Mesh, field: &CurvatureField) -> anyhow::Result<()> {
    match extension(path)? {
        Output::Ply => {
            let mut out = mesh.clone();
            for s in &field.scales {
                out.set_scalar(&column(s.radius), s.curvature.clone())?;
            }
            curvlod_io::write_ply(path, &out)?;
        }
        Output::Csv => {
            curvlod_io::write_atomic(path, |w| {
                use std::io::Write;
                let names: Vec<String> = field.scales.iter().map(|s| column(s.radius)).collect();
                writeln!(w, "vertex,x,y,z,{}", names.join(","))?;
                for (v, p) in mesh.positions().iter().enumerate() {
                    write!(w, "{v},{},{},{}", p.x, p.y, p.z)?;
                    for s in &field.scales {
                        write!(w, ",{}", s.curvature[v])?;
                    }
                    writeln!(w)?;
                }
                Ok(())
            })?;
        }
        Output::Glb => {
            let colored = mesh
                .clone()
                .with_position_colors(&curvlod_curvature::vertex_colors(field))?;
            let scene = curvlod_io::Scene::from_mesh_matte(&colored, "curvature")?;
            curvlod_io::write_glb(path, &scene)?;
        }
    }
    Ok(())
}

fn plot(path: &Path, field: &CurvatureField) -> anyhow::Result<()> {
    use plotters::prelude::*;
    let n = field.scales.first().map_or(0, |s| s.gf.len());
    let lo = field
        .scales
        .iter()
        .map(|s| s.stats.min)
        .filter(|x| x.is_finite())
        .fold(1.0f64, f64::min);
    let root = BitMapBackend::new(path, (1200, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("Goodness of fit per vertex", ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..n.max(1) as f64, (lo - 0.02).max(0.0)..1.0f64)?;
    chart
        .configure_mesh()
        .x_desc("vertex")
        .y_desc("GF = 1 - curvature")
        .draw()?;
    let colors = [RED, GREEN, BLUE, MAGENTA, CYAN, BLACK];
    for (i, s) in field.scales.iter().enumerate() {
        let color = colors[i % colors.len()];
        chart
            .draw_series(
                s.gf.iter()
                    .enumerate()
                    .filter(|(_, g)| !g.is_nan())
                    .map(|(v, &g)| Circle::new((v as f64, g as f64), 1, color.filled())),
            )?
            .label(format!("R = {}", s.radius))
            .legend(move |(x, y)| Circle::new((x, y), 4, color.filled()));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
