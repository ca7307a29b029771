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
    /// One report per source mesh (each level's `bytes` filled in from the written GLB).
    pub meshes: Vec<BundleReport>,
    /// Bytes of the written GLB.
    pub bytes: usize,
    /// Per level, the bytes of its geometry in the GLB, summed over the source meshes (a
    /// mesh with a shorter chain counts once, at its own last level).
    pub level_bytes: Vec<usize>,
    /// With `split`: the bytes of each `OUT_LOD<k>.glb`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub split_bytes: Vec<usize>,
    /// How the GLBs were written: `quantize` and `compress` as asked (always in GPU order).
    pub quantized: bool,
    /// Whether the GLBs use `EXT_meshopt_compression`.
    pub compressed: bool,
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
    let glb = job.glb_options();
    let sizes = curvlod_io::write_glb_with(output, &made.scene, &glb)?;
    let mut reports = made.reports.clone();
    let mut level_bytes = vec![0usize; made.level_count()];
    for report in &mut reports {
        let Some((_, ids)) = made.levels.iter().find(|(m, _)| *m == report.mesh) else {
            continue;
        };
        for (k, (level, &id)) in report.levels.iter_mut().zip(ids).enumerate() {
            level.bytes = sizes.meshes.get(id).copied().unwrap_or(0);
            level_bytes[k] += level.bytes;
        }
    }
    let mut split = Vec::new();
    let mut split_bytes = Vec::new();
    if job.split {
        for k in 0..made.level_count() {
            let path = level_path(output, k);
            let sizes = curvlod_io::write_glb_with(&path, &made.level(&scene, k), &glb)?;
            split.push(path.display().to_string());
            split_bytes.push(sizes.total);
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
        meshes: reports,
        bytes: sizes.total,
        level_bytes,
        split_bytes,
        quantized: job.quantize,
        compressed: job.compress,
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
