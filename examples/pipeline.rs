//! The whole pipeline on one model: read it (or take the built-in blob), compute its
//! curvature, simplify it guided by that curvature, build a five-level LOD chain and write it as
//! one GLB with `MSFT_lod`, printing what every level lost.
//!
//! ```text
//! cargo run --release --example pipeline -- [MODEL] [OUT.glb]
//! ```
//! MODEL is any file curvlod reads (OBJ, PLY, STL, OFF, glTF, GLB); without one, the built-in
//! blob. OUT defaults to `pipeline.glb`.

use curvlod::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let input = args.next();
    let output = args.next().unwrap_or_else(|| "pipeline.glb".into());

    // A glTF model keeps its scene (materials, textures, node transforms); other formats and
    // the built-in blob become a one-node scene.
    let (mesh, scene) = match &input {
        Some(path) => {
            let model = read(path)?;
            let folder = std::path::Path::new(path).parent();
            let (scene, _warnings) =
                curvlod::io::scene_of(&model, folder.unwrap_or(std::path::Path::new(".")))?;
            (model.mesh, scene)
        }
        None => {
            let mesh = shapes::bumpy_blob(4);
            let scene = Scene::from_mesh(&mesh, Vec::new())?;
            (mesh, scene)
        }
    };
    println!(
        "{}: {} vertices, {} triangles",
        input.as_deref().unwrap_or("builtin:blob"),
        mesh.vertex_count(),
        mesh.triangle_count()
    );

    // Curvature at radii 2 %, 5 % and 10 % of the longest side, combined into one importance.
    let (importance, warning) = importance(&mesh, &ImportanceOptions::default())?;
    if let Some(w) = warning {
        eprintln!("warning: {w}");
    }

    // One guided simplification to 10 %.
    let mut options = SimplifyOptions::default();
    options.target = Target::Ratio(0.1);
    options.guidance = Some(Guidance::new(1.0, importance));
    let simplified = simplify(&mesh, &options)?;
    println!(
        "guided simplification to 10 %: {} triangles, stopped: {:?}",
        simplified.mesh.triangle_count(),
        simplified.report.stop
    );

    // The LOD chain of every mesh in the scene, each guided by its own curvature.
    let made = bundle::<Box<dyn std::error::Error>>(
        &scene,
        &LodOptions::default(),
        &mut |_, part| {
            let (w, _) = curvlod::curvature::importance(part, &ImportanceOptions::default())?;
            Ok(Some(Guidance::new(1.0, w)))
        },
        &|_| {},
    )?;
    for report in &made.reports {
        for level in &report.levels {
            println!(
                "  level: {:>7} triangles, Hausdorff {:.3e}, RMS {:.3e} of the diagonal, coverage {:.4}",
                level.triangles, level.hausdorff, level.rms, level.coverage
            );
        }
    }
    write_glb(&output, &made.scene)?;
    println!("wrote {output}");
    Ok(())
}
