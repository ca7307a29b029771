//! `curvlod demo`: the whole pipeline on the built-in model, no files needed.

use std::path::PathBuf;

use anyhow::Context as _;
use curvlod_batch::LodJob;
use curvlod_curvature::{control_sphere, ControlSphereOptions};

use crate::input;

/// The λ of the demo's curvature-guided chain.
const DEMO_CURVATURE_WEIGHT: f32 = 4.0;

/// Run the whole pipeline on the built-in model (a bumpy sphere cut flat: smooth bumps, fine
/// ripples, a sharp crease and a planar base): curvature, a plain and a curvature-guided LOD
/// chain bundled as GLB, and the compare report with its pictures.
#[derive(clap::Args)]
#[command(
    after_help = "Example:\n  curvlod demo -o demo/\n\nWrites DIR/blob-curvature.ply, DIR/blob-plain.glb, DIR/blob-guided.glb and DIR/compare/,\nand prints the `curvlod view` command that shows the two chains."
)]
pub struct Args {
    /// Where everything goes (created if missing).
    #[arg(short, long, default_value = "curvlod-demo")]
    pub output: PathBuf,
}

pub fn run(ctx: &super::Context, args: Args) -> anyhow::Result<()> {
    let dir = &args.output;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let say = |s: String| {
        if !ctx.quiet {
            println!("{s}");
        }
    };
    let source = std::path::Path::new("builtin:blob");
    let model = input::load(source)?;
    let mut mesh = model.mesh.clone();
    say(format!(
        "model: the built-in blob, {} vertices, {} triangles",
        mesh.vertex_count(),
        mesh.triangle_count()
    ));

    let radii = [0.02, 0.05, 0.1];
    let field = control_sphere(&mesh, &radii, &ControlSphereOptions::default())?;
    for s in &field.scales {
        say(format!(
            "curvature at R = {}: mean GF {:.4}, std {:.4}, min {:.4}, max {:.4}, {:.2} s",
            s.radius, s.stats.mean, s.stats.std, s.stats.min, s.stats.max, s.stats.seconds
        ));
        mesh.set_scalar(&format!("curvature_{}", s.radius), s.curvature.clone())?;
    }
    let curvature_path = dir.join("blob-curvature.ply");
    curvlod_io::write_ply(&curvature_path, &mesh)?;
    say(format!("wrote {}", curvature_path.display()));

    for (name, weight) in [("plain", 0.0), ("guided", DEMO_CURVATURE_WEIGHT)] {
        // `curvlod lod`'s defaults (five levels, 50 000 samples, radii 0.02, 0.05, 0.1).
        let job = LodJob {
            curvature_weight: weight,
            ..LodJob::default()
        };
        let path = dir.join(format!("blob-{name}.glb"));
        let bar = super::lod::progress_bar(ctx.quiet);
        let made =
            curvlod_batch::lod_model(&model, source, &path, &job, &|p| super::lod::show(&bar, p))?;
        bar.finish_and_clear();
        let levels: Vec<String> = made.meshes[0]
            .levels
            .iter()
            .map(|l| format!("{} ({:.2e})", l.triangles, l.hausdorff))
            .collect();
        say(format!(
            "wrote {} ({name}, λ = {weight}): triangles (Hausdorff) {}",
            path.display(),
            levels.join(", ")
        ));
    }

    let compare_dir = dir.join("compare");
    // Through the parser, so the comparison runs with its own defaults for all else.
    #[derive(clap::Parser)]
    struct CompareCommand {
        #[command(flatten)]
        args: super::compare::Args,
    }
    let weight = DEMO_CURVATURE_WEIGHT.to_string();
    let compare = <CompareCommand as clap::Parser>::try_parse_from([
        "compare",
        "builtin:blob",
        "--curvature-weight",
        weight.as_str(),
        "--radius",
        "0.02,0.05,0.1",
        "--samples",
        "50000",
        "--curvature-colors",
        "--out",
        &compare_dir.to_string_lossy(),
    ])
    .context("the demo's compare arguments")?;
    super::compare::run(ctx, compare.args)?;
    say(format!("wrote the comparison to {}", compare_dir.display()));
    say(format!(
        "to see both chains: curvlod view {} {}",
        dir.join("blob-plain.glb").display(),
        dir.join("blob-guided.glb").display()
    ));
    Ok(())
}
