//! The options of one LOD job, as plain data: what `curvlod lod` takes on its command line, what
//! the Python package takes as keyword arguments, and what a batch records beside each output
//! so that a later run can tell whether the output is still what these options would make.

use anyhow::Context as _;
use curvlod_curvature::ImportanceOptions;
use curvlod_decimate::{Engine, Guidance, Seams, Stage};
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
    /// Default `auto`: strict for every level the strict rules reach, the escalation ladder
    /// (`curvlod_decimate::Stage::AUTO`) below. A record
    /// without it was made before there was a choice, with strict seams.
    #[serde(with = "seams_serde", default)]
    pub seams: Seams,
    /// The escalation ladder, stages written by name (`"seams"`, `"prune"`, `"place"`, …,
    /// `curvlod_decimate::Stage::name`), tried in order for the levels the rules so far cannot
    /// reach. Empty (the default, and what a
    /// record made before it existed holds): `Stage::AUTO` under `auto` seams, none otherwise.
    #[serde(with = "ladder_serde", default)]
    pub ladder: Vec<Stage>,
    /// Control-sphere radii (fractions of the longest bounding-box side unless `absolute`).
    pub radius: Vec<f64>,
    /// Radii in model units.
    pub absolute: bool,
    /// Cells per radius of the curvature's lattice; `None` is the paper's (10). The guided
    /// preset uses 5 (`curvlod_curvature::ImportanceOptions::guided`). Absent in the records
    /// made before it existed.
    #[serde(default)]
    pub cells_per_radius: Option<f64>,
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
            seams: Seams::Auto,
            ladder: Vec::new(),
            radius: vec![0.02, 0.05, 0.1],
            absolute: false,
            cells_per_radius: None,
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
    /// The chain's options (the guidance is given per mesh by [`LodJob::guidance`]).
    pub fn lod_options(&self) -> LodOptions {
        LodOptions::default()
            .with_levels(match &self.max_errors {
                Some(e) => Levels::MaxErrors(e.clone()),
                None => Levels::Ratios(self.ratios.clone()),
            })
            .with_simplify(
                curvlod_decimate::SimplifyOptions::default()
                    .with_engine(self.engine)
                    .with_seams(self.seams)
                    .with_ladder(self.ladder.clone()),
            )
            .with_metrics(
                MetricsOptions::default()
                    .with_samples(self.samples)
                    .with_edge_samples(self.samples),
            )
            .with_measure(match self.measure {
                MeasureKind::Scaled => curvlod_lod::Measure::default(),
                MeasureKind::Full => curvlod_lod::Measure::Full,
            })
            .with_quantize(self.quantize)
            .with_coverage(
                Coverage::default()
                    .with_resolution(self.resolution)
                    .with_pixel_error(self.pixel_error),
            )
    }

    /// The decimator's guidance for `mesh` under these options: `None` when λ is 0 (plain
    /// quadric error needs no curvature).
    pub fn guidance(&self, mesh: &Mesh) -> anyhow::Result<Option<Guidance>> {
        guidance_with(
            mesh,
            self.curvature_weight,
            ImportanceOptions::default()
                .with_radii(self.radius.clone())
                .with_absolute(self.absolute)
                .with_cells_per_radius(self.cells_per_radius),
        )
    }

    /// These options with the guided preset (`--guided`): λ
    /// [`curvlod_curvature::GUIDED_WEIGHT`] on the cost, the importance of
    /// [`ImportanceOptions::guided`].
    pub fn guided(mut self) -> LodJob {
        let preset = ImportanceOptions::guided();
        self.curvature_weight = curvlod_curvature::GUIDED_WEIGHT;
        self.radius = preset.radii;
        self.absolute = preset.absolute;
        self.cells_per_radius = preset.cells_per_radius;
        self
    }

    /// How the GLBs are written: always in GPU order, quantized and compressed as asked.
    pub fn glb_options(&self) -> curvlod_io::GlbOptions {
        curvlod_io::GlbOptions::default()
            .with_optimize(true)
            .with_quantize(self.quantize)
            .with_compress(self.compress)
    }
}

/// Curvature as the decimator's guidance: weight `curvature_weight`, importance the largest
/// scaled control-sphere curvature over `radius` ([`curvlod_curvature::importance`]), or
/// `None` when `curvature_weight` is 0 (plain QEM needs none).
pub fn guidance(
    mesh: &Mesh,
    curvature_weight: f32,
    radius: &[f64],
    absolute: bool,
) -> anyhow::Result<Option<Guidance>> {
    guidance_with(
        mesh,
        curvature_weight,
        ImportanceOptions::default()
            .with_radii(radius.to_vec())
            .with_absolute(absolute),
    )
}

/// [`guidance`] with the importance's options whole.
fn guidance_with(
    mesh: &Mesh,
    curvature_weight: f32,
    options: ImportanceOptions,
) -> anyhow::Result<Option<Guidance>> {
    // Only 0 means plain: a negative or non-finite weight goes on to the decimator, which
    // refuses it by name.
    if curvature_weight == 0.0 {
        return Ok(None);
    }
    let (importance, _) =
        curvlod_curvature::importance(mesh, &options).context("cannot compute the curvature")?;
    Ok(Some(Guidance::new(curvature_weight, importance)))
}

/// The engine's name, as the CLI's `--engine` spells it.
pub fn engine_name(engine: Engine) -> &'static str {
    engine.name()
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
    seams.name()
}

/// The ladder as a list of stage names in JSON.
mod ladder_serde {
    use curvlod_decimate::Stage;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(ladder: &[Stage], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(ladder.iter().map(|stage| stage.name()))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Stage>, D::Error> {
        Vec::<String>::deserialize(d)?
            .iter()
            .map(|name| {
                Stage::ALL
                    .into_iter()
                    .find(|stage| stage.name() == name)
                    .ok_or_else(|| {
                        let known: Vec<String> = Stage::ALL
                            .iter()
                            .map(|s| format!("{:?}", s.name()))
                            .collect();
                        serde::de::Error::custom(format!(
                            "unknown ladder stage {name:?}: expected one of {}",
                            known.join(", ")
                        ))
                    })
            })
            .collect()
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ladder_round_trips_by_name_an_old_record_has_none_and_a_wrong_name_is_an_error() {
        let job = LodJob {
            ladder: vec![Stage::Seams, Stage::Turn, Stage::Border],
            ..LodJob::default()
        };
        let text = serde_json::to_string(&job).unwrap();
        assert!(
            text.contains(r#""ladder":["seams","turn","border"]"#),
            "{text}"
        );
        assert_eq!(serde_json::from_str::<LodJob>(&text).unwrap(), job);
        assert_eq!(job.lod_options().simplify.ladder, job.ladder);
        // A record made before the ladder existed: the default, Auto's own ladder.
        let mut old: serde_json::Value = serde_json::to_value(LodJob::default()).unwrap();
        old.as_object_mut().unwrap().remove("ladder");
        let old: LodJob = serde_json::from_value(old).unwrap();
        assert_eq!(old, LodJob::default());
        let wrong = text.replace(r#""turn""#, r#""sloppy""#);
        let err = serde_json::from_str::<LodJob>(&wrong)
            .unwrap_err()
            .to_string();
        assert!(err.contains("unknown ladder stage \"sloppy\""), "{err}");
    }
}
