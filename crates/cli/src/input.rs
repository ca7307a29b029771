//! Where a command's input comes from: a mesh file, or a built-in shape (`builtin:NAME`) so that
//! every command can run on a fresh machine without files.

use std::path::Path;

use anyhow::{bail, Context as _};
use curvlod_io::{Format, Model};
use curvlod_mesh::shapes;

/// The built-in shapes, with what each one is.
pub const BUILTINS: &[(&str, &str)] = &[
    (
        "blob",
        "the demo model: a bumpy sphere cut flat at the bottom, 20 480 triangles",
    ),
    ("sphere", "an icosphere of radius 0.5, 20 480 triangles"),
    ("torus", "a torus with radii 0.35 and 0.15, 9 216 triangles"),
    (
        "cube",
        "a unit cube, each face a 16 x 16 grid, 3 072 triangles",
    ),
    (
        "cylinder",
        "a closed cylinder of radius 0.25 and height 1, 4 224 triangles",
    ),
    (
        "grid",
        "a flat 32 x 32 grid on the unit square (open), 2 048 triangles",
    ),
];

/// True when `input` names a built-in shape rather than a file.
pub fn is_builtin(input: &Path) -> bool {
    input.to_str().is_some_and(|s| s.starts_with("builtin:"))
}

/// Reads `input`: a mesh file in any supported format, or `builtin:NAME`.
pub fn load(input: &Path) -> anyhow::Result<Model> {
    if let Some(name) = input.to_str().and_then(|s| s.strip_prefix("builtin:")) {
        let mesh = match name {
            "blob" => shapes::bumpy_blob(5),
            "sphere" => shapes::icosphere(0.5, 5),
            "torus" => shapes::torus(0.35, 0.15, 96, 48),
            "cube" => shapes::cube(1.0, 16),
            "cylinder" => shapes::cylinder(0.25, 1.0, 32, 64),
            "grid" => shapes::grid(32, 32),
            _ => {
                let names: Vec<&str> = BUILTINS.iter().map(|b| b.0).collect();
                bail!(
                    "unknown built-in shape `{name}`; the built-ins are: {}",
                    names.join(", ")
                )
            }
        };
        return Ok(Model::from_mesh(
            Format::Ply(curvlod_io::PlyEncoding::BinaryLittleEndian),
            mesh,
        ));
    }
    let model =
        curvlod_io::read(input).with_context(|| format!("cannot read {}", input.display()))?;
    for w in &model.warnings {
        eprintln!("warning: {}: {w}", input.display());
    }
    Ok(model)
}

/// [`load`], then refuses a model without a surface: one whose every triangle has zero area
/// (the welded positions coincide or are collinear). `simplify`, `lod`, `curvature` and
/// `compare` all refuse such a model with this one message, rather than write a file without
/// triangles (which no reader accepts) or fail later on a measure that needs area.
pub fn load_surface(input: &Path) -> anyhow::Result<Model> {
    let model = load(input)?;
    let mesh = &model.mesh;
    if !(0..mesh.triangle_count()).any(|t| mesh.face_area(t) > 0.0) {
        bail!(
            "cannot use {}: all {} of its triangles are degenerate (zero area), so it has no surface to simplify, measure or bundle",
            input.display(),
            mesh.triangle_count()
        );
    }
    Ok(model)
}

/// Fails when writing `output` would overwrite `input`.
pub fn check_not_input(input: &Path, output: &Path) -> anyhow::Result<()> {
    if !is_builtin(input) && curvlod_io::same_file(input, output) {
        bail!(
            "refusing to overwrite the input {}: choose another output path",
            input.display()
        );
    }
    Ok(())
}
