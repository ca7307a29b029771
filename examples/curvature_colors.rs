//! A model coloured by its control-sphere curvature, as the paper's section 4 shows it (one hue
//! per radius, brighter where more curved), written as a GLB any viewer opens, with each
//! radius's statistics printed.
//!
//! ```text
//! cargo run --release --example curvature_colors -- [MODEL] [OUT.glb]
//! ```

use curvlod::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let input = args.next();
    let output = args.next().unwrap_or_else(|| "curvature.glb".into());
    let mesh = match &input {
        Some(path) => read(path)?.mesh,
        None => shapes::bumpy_blob(4),
    };
    let radii = [0.02, 0.05, 0.1];
    let field = control_sphere(&mesh, &radii, &ControlSphereOptions::default())?;
    for s in &field.scales {
        println!(
            "R = {}: mean GF {:.4} (std {:.4}), curvature in [{:.4}, {:.4}]",
            s.radius,
            s.stats.mean,
            s.stats.std,
            1.0 - s.stats.max,
            1.0 - s.stats.min
        );
    }
    // One colour per position; every wedge (file vertex) takes its position's.
    let colored = mesh
        .clone()
        .with_position_colors(&curvlod::curvature::vertex_colors(&field))?;
    write_glb(&output, &Scene::from_mesh(&colored, Vec::new())?)?;
    println!("wrote {output}");
    Ok(())
}
