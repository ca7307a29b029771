//! The options of one LOD job, as plain data: what `curvlod lod` takes on its command line, what
//! the Python package takes as keyword arguments, and what a batch records beside each output
//! so that a later run can tell whether the output is still what these options would make.

use anyhow::Context as _;
use curvlod_curvature::{control_sphere, Combine, ControlSphereOptions};
use curvlod_decimate::{Engine, Seams};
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
    /// How seams constrain the collapses, written `"strict"`, `"permissive"` or `"auto"`.
    /// Default `auto`: strict for every level strict seams reach, permissive below. A record
    /// without it was made before there was a choice, with strict seams.
    #[serde(with = "seams_serde", default)]
    pub seams: Seams,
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
}

impl Default for LodJob {
    /// The defaults of `curvlod lod`.
    fn default() -> LodJob {
        LodJob {
            ratios: vec![1.0, 0.5, 0.25, 0.125, 0.0625],
            max_errors: None,
            curvature_weight: 0.0,
            engine: Engine::default(),
            seams: Seams::Auto,
            radius: vec![0.02, 0.05, 0.1],
            absolute: false,
            split: false,
            resolution: 1080.0,
            pixel_error: 1.0,
            samples: 50_000,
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
                seams: self.seams,
                ..Default::default()
            },
            metrics: MetricsOptions {
                samples: self.samples,
                edge_samples: self.samples,
                ..MetricsOptions::default()
            },
            measure: curvlod_lod::Measure::default(),
            coverage: Coverage {
                resolution: self.resolution,
                pixel_error: self.pixel_error,
            },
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

/// The name of a [`Seams`] choice, as the command line and the JSON records spell it.
pub fn seams_name(seams: Seams) -> &'static str {
    match seams {
        Seams::Strict => "strict",
        Seams::Permissive => "permissive",
        Seams::Auto => "auto",
    }
}

/// `Seams` as `"strict"` / `"permissive"` / `"auto"` in JSON.
mod seams_serde {
    use curvlod_decimate::Seams;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(seams: &Seams, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(super::seams_name(*seams))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Seams, D::Error> {
        match String::deserialize(d)?.as_str() {
            "strict" => Ok(Seams::Strict),
            "permissive" => Ok(Seams::Permissive),
            "auto" => Ok(Seams::Auto),
            other => Err(serde::de::Error::custom(format!(
                "unknown seams {other:?}: expected \"strict\", \"permissive\" or \"auto\""
            ))),
        }
    }
}
