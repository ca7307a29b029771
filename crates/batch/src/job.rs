//! The options of one LOD job, as plain data: what `curvlod lod` takes on its command line, what
//! the Python package takes as keyword arguments, and what a batch records beside each output
//! so that a later run can tell whether the output is still what these options would make.

use anyhow::Context as _;
use curvlod_curvature::{control_sphere, Combine, ControlSphereOptions};
use curvlod_decimate::Engine;
use curvlod_lod::{Coverage, Levels, LodOptions};
use curvlod_mesh::Mesh;
use curvlod_metrics::MetricsOptions;
use serde::{Deserialize, Serialize};

/// Everything that decides what a LOD job writes (nothing about where or how loudly).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LodJob {
    /// Levels as fractions of the triangles, finest first (1 is the input itself). Ignored
    /// when `max_errors` is set.
    pub ratios: Vec<f32>,
    /// Levels by bounds on the collapse error (fractions of the bounding-box diagonal).
    pub max_errors: Option<Vec<f32>>,
    /// λ in cost·(1 + λ·w); 0 is plain quadric error.
    pub curvature_weight: f32,
    /// The collapse engine, written `"passes"` or `"greedy"`.
    #[serde(with = "engine_serde", default)]
    pub engine: Engine,
    /// Control-sphere radii (fractions of the longest bounding-box side unless `absolute`).
    pub radius: Vec<f64>,
    /// Radii in model units.
    pub absolute: bool,
    /// Also write each level as its own GLB, `OUT_LOD<k>.glb`.
    pub split: bool,
    /// Viewport size in pixels for the screen-coverage hints.
    pub resolution: f32,
    /// Error in pixels a level may show before the next finer level takes over.
    pub pixel_error: f32,
    /// Random surface samples per mesh for measuring each level (plus vertices and edges).
    pub samples: usize,
    /// How each level is measured: `"scaled"` (a per-level sample budget, the default) or
    /// `"full"` (every sample at every level); BENCHMARKS.md gives the error bars.
    #[serde(default)]
    pub measure: MeasureKind,
    /// Write `KHR_mesh_quantization` (gltfpack's default precisions); the levels are measured
    /// as quantized.
    #[serde(default)]
    pub quantize: bool,
    /// Write `EXT_meshopt_compression`.
    #[serde(default)]
    pub compress: bool,
}

/// How a job measures its levels (see `curvlod_lod::Measure`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MeasureKind {
    /// `Measure::default()`: a per-level sample budget, refined near the max.
    #[default]
    Scaled,
    /// `Measure::Full`: every sample at every level.
    Full,
}

impl Default for LodJob {
    /// The defaults of `curvlod lod`.
    fn default() -> LodJob {
        LodJob {
            ratios: vec![1.0, 0.5, 0.25, 0.125, 0.0625],
            max_errors: None,
            curvature_weight: 0.0,
            engine: Engine::default(),
            radius: vec![0.02, 0.05, 0.1],
            absolute: false,
            split: false,
            resolution: 1080.0,
            pixel_error: 1.0,
            samples: 50_000,
            measure: MeasureKind::Scaled,
            quantize: false,
            compress: false,
        }
    }
}

impl LodJob {
    /// The chain's options (the importance is filled per mesh by [`LodJob::importance`]).
    pub fn lod_options(&self) -> LodOptions {
        LodOptions {
            levels: match &self.max_errors {
                Some(e) => Levels::MaxErrors(e.clone()),
                None => Levels::Ratios(self.ratios.clone()),
            },
            simplify: curvlod_decimate::SimplifyOptions {
                curvature_weight: self.curvature_weight,
                engine: self.engine,
                ..Default::default()
            },
            metrics: MetricsOptions {
                samples: self.samples,
                edge_samples: self.samples,
                ..MetricsOptions::default()
            },
            measure: match self.measure {
                MeasureKind::Scaled => curvlod_lod::Measure::default(),
                MeasureKind::Full => curvlod_lod::Measure::Full,
            },
            quantize: self.quantize,
            coverage: Coverage {
                resolution: self.resolution,
                pixel_error: self.pixel_error,
            },
        }
    }

    /// How the GLBs are written: always in GPU order, quantized and compressed as asked.
    pub fn glb_options(&self) -> curvlod_io::GlbOptions {
        curvlod_io::GlbOptions {
            optimize: true,
            quantize: self.quantize,
            compress: self.compress,
        }
    }

    /// The decimator's importance per position of `mesh` under these options.
    pub fn importance(&self, mesh: &Mesh) -> anyhow::Result<Vec<f32>> {
        importance(mesh, self.curvature_weight, &self.radius, self.absolute)
    }
}

/// Curvature as the decimator's per-position importance: the largest scaled control-sphere
/// curvature over `radius`, or nothing when `curvature_weight` is 0 (plain QEM needs none).
pub fn importance(
    mesh: &Mesh,
    curvature_weight: f32,
    radius: &[f64],
    absolute: bool,
) -> anyhow::Result<Vec<f32>> {
    if curvature_weight <= 0.0 {
        return Ok(Vec::new());
    }
    let options = ControlSphereOptions {
        absolute,
        ..ControlSphereOptions::default()
    };
    Ok(control_sphere(mesh, radius, &options)
        .context("cannot compute the curvature")?
        .importance(Combine::Max))
}

/// The engine's name, as the CLI's `--engine` spells it.
pub fn engine_name(engine: Engine) -> &'static str {
    match engine {
        Engine::Passes => "passes",
        Engine::Greedy => "greedy",
    }
}

/// `Engine` as `"passes"` / `"greedy"` in JSON.
mod engine_serde {
    use curvlod_decimate::Engine;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(engine: &Engine, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(super::engine_name(*engine))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Engine, D::Error> {
        match String::deserialize(d)?.as_str() {
            "passes" => Ok(Engine::Passes),
            "greedy" => Ok(Engine::Greedy),
            other => Err(serde::de::Error::custom(format!(
                "unknown engine {other:?}: expected \"passes\" or \"greedy\""
            ))),
        }
    }
}
