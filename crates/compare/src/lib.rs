//! The plain-vs-guided experiment of curvlod: plain and curvature-guided decimation of one
//! model at several ratios, and optionally the Python peers (fast-simplification, pymeshlab)
//! at the same triangle counts, every result measured against the input by curvlod-metrics
//! (distances, normals, triangle quality and the image-space metric).
//!
//! [`run`] makes a [`Comparison`]: the [`Report`] (what `curvlod compare --json` prints) and
//! the meshes. [`Comparison::write`] writes report.md, report.json, error.png (error against
//! triangle count), pictures.png (the results side by side), screen-worst.png (the view where
//! a result looks most different from the input: input, result, FLIP error map) and, when
//! asked, pictures-curvature.png. The CLI only parses arguments and prints.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod peers;
mod pictures;
pub mod render;

use std::path::Path;
use std::time::Instant;

use anyhow::{bail, Context as _};
use curvlod_curvature::{Combine, ImportanceOptions};
use curvlod_decimate::{
    most_important, rank_normalized, simplify, Engine, Guidance, GuidanceForm, SimplifyOptions,
    Target,
};
use curvlod_mesh::{Mesh, Progress};
use curvlod_metrics::screen::{ScreenFidelity, ScreenOptions, ScreenReference};
use curvlod_metrics::{Comparison as Measured, MetricsOptions};
use serde::Serialize;

pub use peers::{PeersOptions, METHODS as PEER_METHODS};

/// What to compare and how to measure it. Every field has the documented default.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct CompareOptions {
    /// Target ratios of the input's triangle count, one level each. Default 0.5, 0.1, 0.02.
    pub ratios: Vec<f32>,
    /// λ of the guided run: each collapse costs `quadric · (1 + λ·importance)`. 0 runs the
    /// plain decimation only. Default [`DEFAULT_CURVATURE_WEIGHT`].
    pub curvature_weight: f32,
    /// How the importance comes from the curvature (radii, budget). Default
    /// [`ImportanceOptions::default`].
    pub importance: ImportanceOptions,
    /// Where the importance enters the guided run. Default [`GuidanceForm::Cost`].
    pub form: GuidanceForm,
    /// Rank-normalize the importance before the guided run ([`rank_normalized`]). Default
    /// `false`.
    pub rank_importance: bool,
    /// Lock this fraction (in [0, 1]) of the most important positions in the guided run
    /// ([`most_important`]). Default `None`.
    pub lock_important: Option<f32>,
    /// The collapse engine of curvlod's runs. Default [`Engine::default`].
    pub engine: Engine,
    /// Run the Python peers too. Default `None`.
    pub peers: Option<PeersOptions>,
    /// The metrics' sampling. Default [`MetricsOptions::default`].
    pub metrics: MetricsOptions,
    /// The side in pixels of each of the 14 views of the image-space metric; 0 skips it.
    /// Default [`ScreenOptions::default`]'s.
    pub screen_resolution: u32,
    /// The side of each picture in pixels. Default 240.
    pub picture_size: u32,
    /// Also draw pictures-curvature.png, each mesh coloured by its own control-sphere
    /// curvature at the first radius. Default `false`.
    pub curvature_colors: bool,
}

impl CompareOptions {
    /// This value with [`CompareOptions::ratios`] set to `ratios`.
    pub fn with_ratios(mut self, ratios: Vec<f32>) -> Self {
        self.ratios = ratios;
        self
    }

    /// This value with [`CompareOptions::curvature_weight`] set to `curvature_weight`.
    pub fn with_curvature_weight(mut self, curvature_weight: f32) -> Self {
        self.curvature_weight = curvature_weight;
        self
    }

    /// This value with [`CompareOptions::importance`] set to `importance`.
    pub fn with_importance(mut self, importance: ImportanceOptions) -> Self {
        self.importance = importance;
        self
    }

    /// This value with [`CompareOptions::form`] set to `form`.
    pub fn with_form(mut self, form: GuidanceForm) -> Self {
        self.form = form;
        self
    }

    /// This value with [`CompareOptions::rank_importance`] set to `rank_importance`.
    pub fn with_rank_importance(mut self, rank_importance: bool) -> Self {
        self.rank_importance = rank_importance;
        self
    }

    /// This value with [`CompareOptions::lock_important`] set to `lock_important`.
    pub fn with_lock_important(mut self, lock_important: Option<f32>) -> Self {
        self.lock_important = lock_important;
        self
    }

    /// The guided run's guidance in words, for reports: the form, how the scales combine,
    /// and what else is set.
    pub fn describe_guidance(&self) -> String {
        let mut out = format!(
            "{}, combine {}",
            self.form.name(),
            match self.importance.combine {
                Combine::Max => "max",
                Combine::Mean => "mean",
            }
        );
        if let Some(c) = self.importance.cells_per_radius {
            out.push_str(&format!(", {c} cells per radius"));
        }
        if self.rank_importance {
            out.push_str(", rank-normalized");
        }
        if let Some(k) = self.lock_important {
            out.push_str(&format!(", most curved {} % locked", k * 100.0));
        }
        out
    }

    /// This value with [`CompareOptions::engine`] set to `engine`.
    pub fn with_engine(mut self, engine: Engine) -> Self {
        self.engine = engine;
        self
    }

    /// This value with [`CompareOptions::peers`] set to `peers`.
    pub fn with_peers(mut self, peers: Option<PeersOptions>) -> Self {
        self.peers = peers;
        self
    }

    /// This value with [`CompareOptions::metrics`] set to `metrics`.
    pub fn with_metrics(mut self, metrics: MetricsOptions) -> Self {
        self.metrics = metrics;
        self
    }

    /// This value with [`CompareOptions::screen_resolution`] set to `screen_resolution`.
    pub fn with_screen_resolution(mut self, screen_resolution: u32) -> Self {
        self.screen_resolution = screen_resolution;
        self
    }

    /// This value with [`CompareOptions::picture_size`] set to `picture_size`.
    pub fn with_picture_size(mut self, picture_size: u32) -> Self {
        self.picture_size = picture_size;
        self
    }

    /// This value with [`CompareOptions::curvature_colors`] set to `curvature_colors`.
    pub fn with_curvature_colors(mut self, curvature_colors: bool) -> Self {
        self.curvature_colors = curvature_colors;
        self
    }
}

impl Default for CompareOptions {
    fn default() -> Self {
        CompareOptions {
            ratios: vec![0.5, 0.1, 0.02],
            curvature_weight: DEFAULT_CURVATURE_WEIGHT,
            importance: ImportanceOptions::default(),
            form: GuidanceForm::Cost,
            rank_importance: false,
            lock_important: None,
            engine: Engine::default(),
            peers: None,
            metrics: MetricsOptions::default(),
            screen_resolution: ScreenOptions::default().resolution,
            picture_size: 240,
            curvature_colors: false,
        }
    }
}

/// The default λ. No λ is best everywhere (BENCHMARKS.md, "Curvature-guided vs plain"); at 1
/// the RMS distance stays within a few percent of plain on every scan measured while the
/// Hausdorff distance of coarse organic levels drops by up to a quarter.
pub const DEFAULT_CURVATURE_WEIGHT: f32 = 1.0;

/// The method names curvlod's own runs carry in the report.
pub const PLAIN: &str = "curvlod-plain";
/// See [`PLAIN`].
pub const GUIDED: &str = "curvlod-curvature";

/// Everything `compare` measured, as written to report.json.
#[derive(Serialize)]
pub struct Report {
    /// The input as given.
    pub input: String,
    /// Positions of the input.
    pub vertices: usize,
    /// Triangles of the input.
    pub triangles: usize,
    /// The input's bounding-box diagonal: the unit of every distance.
    pub diagonal: f64,
    /// λ of the guided run.
    pub curvature_weight: f32,
    /// The form of guidance of the guided run ([`CompareOptions::describe_guidance`]).
    pub guidance: String,
    /// The collapse engine of curvlod's runs (`passes` or `greedy`).
    #[serde(serialize_with = "engine_name")]
    pub engine: Engine,
    /// The control-sphere radii.
    pub radii: Vec<f64>,
    /// Whether the radii are in model units.
    pub absolute: bool,
    /// Wall time of the curvature field on the input (included in the guided run's seconds).
    pub curvature_seconds: f64,
    /// The metrics' sampling.
    pub metrics: MetricsOptions,
    /// Versions and settings of the peers, when they ran.
    pub peers: Option<serde_json::Value>,
    /// One row per method and level.
    pub results: Vec<Row>,
}

/// One method at one level.
#[derive(Clone, Serialize)]
pub struct Row {
    /// `curvlod-plain`, `curvlod-curvature` or a peer's name.
    pub method: String,
    /// The level's ratio as asked.
    pub ratio: f32,
    /// The triangle count the method was asked for.
    pub target_triangles: usize,
    /// The triangle count it reached.
    pub triangles: usize,
    /// Wall time of the simplification (for the curvature-guided methods, with their
    /// curvature); never reading, converting or measuring.
    pub seconds: f64,
    /// Symmetric Hausdorff distance over the diagonal.
    pub hausdorff: f64,
    /// Symmetric mean distance over the diagonal (the larger one-sided mean).
    pub mean: f64,
    /// Symmetric RMS distance over the diagonal (the larger one-sided RMS).
    pub rms: f64,
    /// Mean normal deviation, degrees.
    pub normal_deviation_degrees: f64,
    /// 95th percentile of the normal deviation, degrees.
    pub normal_deviation_p95_degrees: f64,
    /// The smallest angle of any triangle, degrees.
    pub min_angle_degrees: f64,
    /// The share of triangles with a smallest angle under 5°.
    pub sliver_share: f64,
    /// The image-space metric over the 14 views, unless `--screen-resolution 0`.
    pub screen: Option<ScreenFidelity>,
}

/// A simplified mesh before it is measured.
struct Simplification {
    method: String,
    ratio: f32,
    target_triangles: usize,
    seconds: f64,
    mesh: Mesh,
}

/// What [`run`] made: the report and the meshes it measured.
pub struct Comparison {
    /// The numbers, as report.json holds them.
    pub report: Report,
    /// The input, geometry only, as every method saw it.
    pub input: Mesh,
    /// One mesh per row of [`Report::results`], in the same order.
    pub meshes: Vec<Mesh>,
    /// The voxel budget's warning, when it coarsened the curvature's lattice.
    pub curvature_warning: Option<String>,
    options: CompareOptions,
    reference: Option<ScreenReference>,
}

/// Compares plain and guided decimation (and the peers) on `model`, named `input` in the
/// report. Geometry only: normals, UVs and colours are dropped first, so that every method
/// sees the same surface, and errors are relative to the input's bounding-box diagonal.
/// `progress` hears each step as it starts: stage `"curvature"`, then `"simplify"` and
/// `"peers"`, then `"measure"`, with [`Progress::item`] the result's row (in
/// [`Report::results`]) and `done` of `total` steps of the whole comparison.
pub fn run(
    model: &Mesh,
    input: &str,
    options: &CompareOptions,
    progress: &(dyn Fn(Progress) + Sync),
) -> anyhow::Result<Comparison> {
    run_saying(model, input, options, progress, &|m| eprintln!("{m}"))
}

/// [`run`], with what the peers' set-up has to say (that it installs them, once) going to
/// `say` instead of stderr.
pub fn run_saying(
    model: &Mesh,
    input: &str,
    options: &CompareOptions,
    progress: &(dyn Fn(Progress) + Sync),
    say: &dyn Fn(&str),
) -> anyhow::Result<Comparison> {
    check(options)?;
    // Geometry only: attribute quadrics would make curvlod trade distance for shading that
    // the peers do not see, and seams would split the peers' input along them.
    let mesh = Mesh::from_triangles(model.positions().to_vec(), model.triangles().to_vec())?;
    let guided = options.curvature_weight > 0.0;
    // Measurements join the count once the peers have said how many results there are.
    let mut total = options.ratios.len() as u64 * (1 + u64::from(guided))
        + u64::from(guided)
        + u64::from(options.peers.is_some());
    let mut done = 0u64;
    let step = |stage, done, total, item| progress(Progress::new(stage, done, total).on_item(item));

    step("curvature", done, total, 0);
    let start = Instant::now();
    let (importance, curvature_warning) = if guided {
        let (mut importance, warning) = curvlod_curvature::importance(&mesh, &options.importance)
            .context("cannot compute the curvature")?;
        if options.rank_importance {
            importance = rank_normalized(&importance);
        }
        done += 1;
        (importance, warning)
    } else {
        (Vec::new(), None)
    };
    let curvature_seconds = start.elapsed().as_secs_f64();

    let mut results = Vec::new();
    for &ratio in &options.ratios {
        let runs = [(PLAIN, 0.0)]
            .into_iter()
            .chain(guided.then_some((GUIDED, options.curvature_weight)));
        for (method, lambda) in runs {
            step("simplify", done, total, results.len());
            let mut o = SimplifyOptions::default();
            o.target = Target::Ratio(ratio);
            o.attributes = false;
            o.engine = options.engine;
            if lambda > 0.0 {
                if let Some(k) = options.lock_important {
                    o.locked_vertices = most_important(&importance, k);
                }
                o.guidance =
                    Some(Guidance::new(lambda, importance.clone()).with_form(options.form));
            }
            let start = Instant::now();
            let simplified = simplify(&mesh, &o)?;
            let mut seconds = start.elapsed().as_secs_f64();
            if lambda > 0.0 {
                seconds += curvature_seconds;
            }
            results.push(Simplification {
                method: method.to_string(),
                ratio,
                target_triangles: simplified.report.target_triangles,
                seconds,
                mesh: simplified.mesh,
            });
            done += 1;
        }
    }

    let peers_info = if let Some(peers) = &options.peers {
        step("peers", done, total, results.len());
        // The peers aim at what curvlod's LOD chain reached: the guided levels when there
        // are any, as `curvlod lod` builds them.
        let levels: Vec<(f32, usize)> = results
            .iter()
            .filter(|r| r.method == if guided { GUIDED } else { PLAIN })
            .map(|r| (r.ratio, r.mesh.triangle_count()))
            .collect();
        let run = peers::run(peers, &mesh, &levels, say)?;
        results.extend(run.results);
        done += 1;
        Some(run.info)
    } else {
        None
    };

    let metrics = options.metrics;
    let reference = (options.screen_resolution > 0)
        .then(|| {
            let o = ScreenOptions::default().with_resolution(options.screen_resolution);
            ScreenReference::new(&mesh, &o)
        })
        .transpose()
        .context("cannot render the input")?;
    let mut rows = Vec::with_capacity(results.len());
    let mut diagonal = 0.0;
    total += results.len() as u64;
    for (i, r) in results.iter().enumerate() {
        step("measure", done, total, i);
        let comparison = Measured::new(&mesh, &r.mesh, &metrics)
            .with_context(|| format!("cannot measure {} at ratio {}", r.method, r.ratio))?;
        let f = comparison.fidelity();
        let seen = reference.as_ref().map(|s| s.compare(&r.mesh));
        diagonal = f.distances.diagonal;
        let d = f.distances.symmetric_relative();
        rows.push(Row {
            method: r.method.clone(),
            ratio: r.ratio,
            target_triangles: r.target_triangles,
            triangles: r.mesh.triangle_count(),
            seconds: r.seconds,
            hausdorff: d.max,
            mean: d.mean,
            rms: d.rms,
            normal_deviation_degrees: f.normal_deviation.mean_degrees,
            normal_deviation_p95_degrees: f.normal_deviation.percentile_degrees,
            min_angle_degrees: f.quality.min_angle_degrees,
            sliver_share: f.quality.sliver_share,
            screen: seen,
        });
        done += 1;
    }
    step("measure", done, total, results.len());

    let report = Report {
        input: input.to_string(),
        vertices: mesh.vertex_count(),
        triangles: mesh.triangle_count(),
        diagonal,
        curvature_weight: options.curvature_weight,
        guidance: options.describe_guidance(),
        engine: options.engine,
        radii: options.importance.radii.clone(),
        absolute: options.importance.absolute,
        curvature_seconds,
        metrics,
        peers: peers_info,
        results: rows,
    };
    Ok(Comparison {
        report,
        input: mesh,
        meshes: results.into_iter().map(|r| r.mesh).collect(),
        curvature_warning,
        options: options.clone(),
        reference,
    })
}

impl Comparison {
    /// The report as compare prints it with `--json`.
    pub fn json(&self) -> String {
        serde_json::to_string_pretty(&self.report).expect("a report serializes")
    }

    /// Writes report.json, report.md, error.png, pictures.png, screen-worst.png (when the
    /// image metric ran) and pictures-curvature.png (when asked) into `dir`, each atomically.
    pub fn write(&self, dir: &Path) -> anyhow::Result<()> {
        let report = &self.report;
        write(&dir.join("report.json"), self.json().as_bytes())?;
        write(&dir.join("report.md"), markdown(report).as_bytes())?;
        write(&dir.join("error.png"), &pictures::error_plot(report)?)?;
        let meshes: Vec<&Mesh> = self.meshes.iter().collect();
        let size = self.options.picture_size;
        write(
            &dir.join("pictures.png"),
            &pictures::side_by_side(&self.input, report, &meshes, None, size)?,
        )?;
        let worst = report
            .results
            .iter()
            .enumerate()
            .filter_map(|(i, r)| r.screen.as_ref().map(|s| (i, s)))
            .max_by(|a, b| a.1.flip_max.total_cmp(&b.1.flip_max));
        if let (Some((i, s)), Some(reference)) = (worst, &self.reference) {
            let image = reference.difference_image(&self.meshes[i], s.worst_view);
            write(&dir.join("screen-worst.png"), &pictures::rgba_png(&image)?)?;
        }
        if self.options.curvature_colors {
            let colors = pictures::CurvatureColors::new(
                &self.options.importance.radii,
                self.options.importance.absolute,
                &self.input,
            )?;
            write(
                &dir.join("pictures-curvature.png"),
                &pictures::side_by_side(&self.input, report, &meshes, Some(&colors), size)?,
            )?;
        }
        Ok(())
    }
}

fn engine_name<S: serde::Serializer>(engine: &Engine, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(engine.name())
}

fn check(options: &CompareOptions) -> anyhow::Result<()> {
    if options.ratios.is_empty() {
        bail!("at least one ratio is needed");
    }
    if let Some(r) = options.ratios.iter().find(|r| !(**r > 0.0 && **r <= 1.0)) {
        bail!("ratio {r} is outside (0, 1]");
    }
    if !(options.curvature_weight >= 0.0 && options.curvature_weight.is_finite()) {
        bail!(
            "the curvature weight {} must be finite and >= 0",
            options.curvature_weight
        );
    }
    if let Some(k) = options.lock_important {
        if !(0.0..=1.0).contains(&k) {
            bail!("the share of positions to lock, {k}, is outside [0, 1]");
        }
    }
    if options.screen_resolution > 1024 {
        bail!(
            "the screen resolution {} is too large (at most 1024)",
            options.screen_resolution
        );
    }
    if options.picture_size < 16 {
        bail!(
            "the picture size {} is too small (at least 16)",
            options.picture_size
        );
    }
    Ok(())
}

/// Writes `bytes` to `path` atomically.
fn write(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    curvlod_io::write_atomic(path, |w| std::io::Write::write_all(w, bytes))
        .with_context(|| format!("cannot write {}", path.display()))
}

/// The results as a Markdown table, levels in order and methods in the order they ran.
pub fn table(report: &Report) -> String {
    let mut out = String::from(
        "| ratio | method | triangles | seconds | Hausdorff % | mean % | RMS % | normal dev. ° | normal p95 ° | min angle ° | slivers % | silhouette % | depth % | FLIP | FLIP worst |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut rows: Vec<&Row> = report.results.iter().collect();
    // Stable: methods keep their order within a level.
    rows.sort_by(|a, b| b.ratio.total_cmp(&a.ratio));
    for r in rows {
        let screen = match &r.screen {
            Some(s) => format!(
                "{:.3} | {:.4} | {:.4} | {:.4}",
                s.silhouette_mean * 100.0,
                s.depth_mean * 100.0,
                s.flip_mean,
                s.flip_max
            ),
            None => "- | - | - | -".to_string(),
        };
        out.push_str(&format!(
            "| {} | {} | {} | {:.3} | {:.4} | {:.4} | {:.4} | {:.2} | {:.2} | {:.2} | {:.2} | {screen} |\n",
            r.ratio,
            r.method,
            r.triangles,
            r.seconds,
            r.hausdorff * 100.0,
            r.mean * 100.0,
            r.rms * 100.0,
            r.normal_deviation_degrees,
            r.normal_deviation_p95_degrees,
            r.min_angle_degrees,
            r.sliver_share * 100.0,
        ));
    }
    out
}

/// report.md: what ran, the table, and the pictures.
pub fn markdown(report: &Report) -> String {
    let mut out = format!(
        "# curvlod compare: {}\n\n{} vertices, {} triangles, bounding-box diagonal {:.6}.\n\n",
        report.input, report.vertices, report.triangles, report.diagonal
    );
    out.push_str(&format!(
        "Curvature-guided: λ = {}, guidance {}, control-sphere radii {:?} ({}); curvature \
         field {:.3} s (in the guided seconds).\n\n",
        report.curvature_weight,
        report.guidance,
        report.radii,
        if report.absolute {
            "model units"
        } else {
            "relative to the longest bounding-box side"
        },
        report.curvature_seconds
    ));
    if let Some(peers) = &report.peers {
        out.push_str(&format!(
            "Peers at curvlod's triangle counts, versions {}.\n\n",
            peers["versions"]
        ));
    }
    out.push_str(&format!(
        "Distances are symmetric (the larger of the two one-sided values), in percent of the \
         diagonal, from {} random samples per surface plus vertices and {} edge samples.\n\n",
        report.metrics.samples, report.metrics.edge_samples
    ));
    if let Some(s) = report.results.iter().find_map(|r| r.screen.as_ref()) {
        out.push_str(&format!(
            "Image space: each result and the input rendered from 14 views (6 axes, 8 \
             diagonals) at {0} × {0} pixels, 2 × 2 samples each, Lambert-shaded alike. \
             Silhouette: the samples only one of the two covers, in percent of the input's; \
             depth: the mean distance between the visible surfaces where both cover, in \
             percent of the diagonal; FLIP: the mean perceptual difference at {1} pixels per \
             degree (0 identical, 1 opposite), over the views and in the worst view. Means over \
             the 14 views.\n\n",
            s.resolution, s.pixels_per_degree
        ));
    }
    out.push_str(&table(report));
    out.push_str("\n![error against triangles](error.png)\n\n![the results](pictures.png)\n");
    let worst = report
        .results
        .iter()
        .filter_map(|r| r.screen.as_ref().map(|s| (r, s)))
        .max_by(|a, b| a.1.flip_max.total_cmp(&b.1.flip_max));
    if let Some((r, s)) = worst {
        let d = s.views[s.worst_view].direction;
        out.push_str(&format!(
            "\nThe view that differs most: {} at ratio {}, seen from ({:.2}, {:.2}, {:.2}), \
             mean FLIP {:.4} (input, result, FLIP error map from black to yellow):\n\n\
             ![worst view](screen-worst.png)\n",
            r.method, r.ratio, d[0], d[1], d[2], s.flip_max
        ));
    }
    out
}
