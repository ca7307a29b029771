//! One model in, one MSFT_lod GLB out (plus each level alone with `split`), and its report:
//! what `curvlod lod` does, shared with the batch and the Python package. Progress comes as
//! stage `"curvature"` (once per mesh, before its curvature) and `"simplify"` (the
//! decimator's), with [`Progress::item`] the scene mesh.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context as _};
use curvlod_io::Model;
use curvlod_lod::{bundle, BundleReport};
use curvlod_mesh::Progress;
use serde::Serialize;

use crate::LodJob;

/// What a LOD job did, as `curvlod lod --json` prints it.
#[derive(Clone, Debug, Serialize)]
pub struct LodReport {
    /// The input, as named.
    pub input: String,
    /// The GLB written.
    pub output: String,
    /// The per-level GLBs written with `split`.
    pub split: Vec<String>,
    /// λ of the run.
    pub curvature_weight: f32,
    /// The collapse engine of the run.
    pub engine: &'static str,
    /// Control-sphere radii of the run.
    pub radius: Vec<f64>,
    /// Seconds building the bundle (curvature, decimation, measuring), not reading or writing.
    pub seconds: f64,
    /// One report per source mesh.
    pub meshes: Vec<BundleReport>,
    /// What could not be carried into the glTF scene (said once per kind).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// Fails when `output` is the file `input` names, or does not end in `.glb`.
pub fn check_output(input: &Path, output: &Path) -> anyhow::Result<()> {
    if curvlod_io::same_file(input, output) {
        bail!(
            "refusing to overwrite the input {}: choose another output path",
            input.display()
        );
    }
    if !output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("glb"))
    {
        bail!(
            "cannot write {}: the output must end in .glb",
            output.display()
        );
    }
    Ok(())
}

/// Reads `input`, then [`lod_model`]. The messages are the CLI's (`cannot read …`).
pub fn lod_file(
    input: &Path,
    output: &Path,
    job: &LodJob,
    progress: &(dyn Fn(Progress) + Sync),
) -> anyhow::Result<LodReport> {
    check_output(input, output)?;
    let model =
        curvlod_io::read(input).with_context(|| format!("cannot read {}", input.display()))?;
    lod_model(&model, input, output, job, progress)
}

/// Builds the LOD chain of every mesh of `model` (read from `input`, which locates textures and
/// buffers and names it in the report), writes the bundle to `output` atomically, and with
/// `job.split` each level to `OUT_LOD<k>.glb`.
pub fn lod_model(
    model: &Model,
    input: &Path,
    output: &Path,
    job: &LodJob,
    progress: &(dyn Fn(Progress) + Sync),
) -> anyhow::Result<LodReport> {
    lod_model_then(model, input, output, job, progress, &mut |_, _| Ok(()))
}

/// [`lod_model`], handing the scene and the bundle to `then` once they are written (for
/// measurements that need the meshes themselves, such as `lod --json`'s image-space metric).
pub fn lod_model_then(
    model: &Model,
    input: &Path,
    output: &Path,
    job: &LodJob,
    progress: &(dyn Fn(Progress) + Sync),
    then: &mut dyn FnMut(&curvlod_io::Scene, &curvlod_lod::Bundle) -> anyhow::Result<()>,
) -> anyhow::Result<LodReport> {
    let base_dir = input.parent().unwrap_or(Path::new("."));
    let (scene, warnings) = curvlod_io::scene_of(model, base_dir)
        .with_context(|| format!("cannot make a glTF scene of {}", input.display()))?;
    let options = job.lod_options();
    let started = Instant::now();
    let made = bundle::<anyhow::Error>(
        &scene,
        &options,
        &mut |m, mesh| {
            progress(Progress::new("curvature", 0, 1).on_item(m));
            job.guidance(mesh)
        },
        progress,
    )?;
    let seconds = started.elapsed().as_secs_f64();
    curvlod_io::write_glb(output, &made.scene)?;
    let mut split = Vec::new();
    if job.split {
        for k in 0..made.level_count() {
            let path = level_path(output, k);
            curvlod_io::write_glb(&path, &made.level(&scene, k))?;
            split.push(path.display().to_string());
        }
    }
    then(&scene, &made)?;
    Ok(LodReport {
        input: input.display().to_string(),
        output: output.display().to_string(),
        split,
        curvature_weight: job.curvature_weight,
        engine: crate::engine_name(job.engine),
        radius: job.radius.clone(),
        seconds,
        meshes: made.reports,
        warnings,
    })
}

/// `out.glb` → `out_LOD<k>.glb`.
pub fn level_path(output: &Path, k: usize) -> PathBuf {
    let stem = output
        .file_stem()
        .map_or("lod".into(), |s| s.to_string_lossy());
    output.with_file_name(format!("{stem}_LOD{k}.glb"))
}
