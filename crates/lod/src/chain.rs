//! One decimation run, many levels.

use std::time::Instant;

use curvlod_decimate::{simplify_with_progress, Progress, SimplifyOptions, SimplifyReport, Target};
use curvlod_mesh::Mesh;
use curvlod_metrics::{Comparison, DistanceStats, MetricsOptions, Reference};
use rayon::prelude::*;
use serde::Serialize;

use crate::{Coverage, LodError};

/// Which levels to make.
#[derive(Clone, Debug, PartialEq)]
pub enum Levels {
    /// Fractions of the input's triangles, each in `(0, 1]`; 1 is the input itself.
    Ratios(Vec<f32>),
    /// Bounds on the decimator's collapse error (relative to the bounding-box diagonal, see
    /// `SimplifyOptions::max_error`), each `>= 0`; 0 keeps only the collapses that cost
    /// nothing (inside flat regions). Each level is the
    /// longest prefix of collapses whose errors all stay under its bound. The measured
    /// Hausdorff distance of the level is reported beside it: it is usually larger, since
    /// the collapse error is an RMS over planes.
    MaxErrors(Vec<f32>),
}

impl Default for Levels {
    /// Five levels, halving the triangles each time.
    fn default() -> Levels {
        Levels::Ratios(vec![1.0, 0.5, 0.25, 0.125, 0.0625])
    }
}

/// How each level is measured against the input.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Measure {
    /// Every sample `LodOptions::metrics` asks for, on both sides, at every level: every
    /// vertex of the input and of the level, and the full edge and face samples. The
    /// reference the scaled measure is checked against.
    Full,
    /// At most `clamp(per_triangle × the level's triangles, min, max)` samples of each
    /// kind (vertices, edge points, face points) on each side (and no more than the full set
    /// of `LodOptions::metrics` holds), refined near the max: a level's error varies at the scale of its
    /// own triangles, so a coarse level needs few samples and a small mesh never pays a big
    /// mesh's count. See `Comparison::within`; BENCHMARKS.md "LOD chains" gives its error
    /// bars against [`Measure::Full`].
    Scaled {
        /// Samples of each kind per triangle of the level.
        per_triangle: f64,
        /// Fewest samples of each kind (all there are, when a side has fewer).
        min: usize,
        /// Most samples of each kind (under the full set's count too).
        max: usize,
    },
}

impl Default for Measure {
    /// Scaled: 1 sample of each kind per 2 level triangles, at least 1 000, at most 5 000
    /// (BENCHMARKS.md "LOD chains" gives the cost and the error bars of these numbers).
    fn default() -> Measure {
        Measure::Scaled {
            per_triangle: 0.5,
            min: 1_000,
            max: 5_000,
        }
    }
}

impl Measure {
    /// The samples of the input to draw the levels' from: `metrics` as given for
    /// [`Measure::Full`]; for [`Measure::Scaled`], face and edge points cut to
    /// `clamp(4 × per_triangle × triangles, min, their count)` (a small mesh is not sampled
    /// as densely as a big one; four times a level's budget leaves room to refine).
    pub fn pool(&self, triangles: usize, metrics: &MetricsOptions) -> MetricsOptions {
        match *self {
            Measure::Full => *metrics,
            Measure::Scaled {
                per_triangle, min, ..
            } => {
                let want = (4.0 * per_triangle * triangles as f64).ceil() as usize;
                (*metrics)
                    .with_samples(want.clamp(min.min(metrics.samples), metrics.samples))
                    .with_edge_samples(
                        want.clamp(min.min(metrics.edge_samples), metrics.edge_samples),
                    )
            }
        }
    }

    /// The per-kind sample budget for a level of `triangles` triangles, under `cap`.
    pub fn budget(&self, triangles: usize, cap: usize) -> usize {
        match *self {
            Measure::Full => usize::MAX,
            Measure::Scaled {
                per_triangle,
                min,
                max,
            } => {
                let cap = cap.min(max);
                ((per_triangle * triangles as f64).ceil() as usize).clamp(min.min(cap), cap)
            }
        }
    }
}

/// Options of [`LodChain::build`].
#[derive(Clone, Debug, Default)]
#[non_exhaustive]
pub struct LodOptions {
    /// The levels. Default: ratios 1, 1/2, 1/4, 1/8, 1/16.
    pub levels: Levels,
    /// The decimator's options; `target` and `max_error` are set by the chain. Default: the
    /// decimator's defaults (plain quadric error unless `guidance` is set).
    pub simplify: SimplifyOptions,
    /// How levels are sampled. Default: `MetricsOptions::default()`.
    pub metrics: MetricsOptions,
    /// How many of those samples each level uses. Default: [`Measure::default`].
    pub measure: Measure,
    /// How errors become screen-coverage hints. Default: `Coverage::default()`.
    pub coverage: Coverage,
    /// The levels will be written quantized (`curvlod_io::GlbOptions::quantize`): each is
    /// measured with its positions snapped to its `PositionGrid`, as a reader will see it, so
    /// the quantization error is in the reported error (the input level too, then). Default
    /// `false`.
    pub quantize: bool,
}

impl LodOptions {
    /// This value with [`LodOptions::levels`] set to `levels`.
    pub fn with_levels(mut self, levels: Levels) -> Self {
        self.levels = levels;
        self
    }

    /// This value with [`LodOptions::simplify`] set to `simplify`.
    pub fn with_simplify(mut self, simplify: SimplifyOptions) -> Self {
        self.simplify = simplify;
        self
    }

    /// This value with [`LodOptions::metrics`] set to `metrics`.
    pub fn with_metrics(mut self, metrics: MetricsOptions) -> Self {
        self.metrics = metrics;
        self
    }

    /// This value with [`LodOptions::measure`] set to `measure`.
    pub fn with_measure(mut self, measure: Measure) -> Self {
        self.measure = measure;
        self
    }

    /// This value with [`LodOptions::quantize`] set to `quantize`.
    pub fn with_quantize(mut self, quantize: bool) -> Self {
        self.quantize = quantize;
        self
    }

    /// This value with [`LodOptions::coverage`] set to `coverage`.
    pub fn with_coverage(mut self, coverage: Coverage) -> Self {
        self.coverage = coverage;
        self
    }
}

/// One level of a chain.
#[derive(Clone, Debug)]
pub struct LodLevel {
    /// The level's mesh.
    pub mesh: Mesh,
    /// The triangle count the level aimed at.
    pub target_triangles: usize,
    /// The largest collapse error that went into the level (relative to the diagonal).
    pub collapse_error: f64,
    /// Measured distance to the input, symmetric, relative to the input's bounding-box
    /// diagonal (max = Hausdorff). Zero for the input itself.
    pub error: DistanceStats,
    /// The `MSFT_screencoverage` threshold below which the next level takes over.
    pub coverage: f32,
    /// Seconds spent measuring this level.
    pub measure_seconds: f64,
}

/// A summary of a level, for reports and `--json`.
#[derive(Clone, Debug, Serialize)]
pub struct LevelSummary {
    /// Triangles.
    pub triangles: usize,
    /// The target.
    pub target_triangles: usize,
    /// Symmetric Hausdorff distance / diagonal.
    pub hausdorff: f64,
    /// Symmetric RMS distance / diagonal.
    pub rms: f64,
    /// Symmetric mean distance / diagonal.
    pub mean: f64,
    /// Largest collapse error / diagonal.
    pub collapse_error: f64,
    /// Screen-coverage threshold.
    pub coverage: f32,
    /// Whether the level's collapses crossed seams (`Seams::Auto` went permissive above it).
    pub permissive: bool,
    /// The ladder stages the level needed (`SimplifyReport::relaxed` with `from_triangles`
    /// above the level's count), by `Stage::name`.
    #[serde(default)]
    pub relaxed: Vec<&'static str>,
    /// Bytes of the level's geometry in the written GLB (its accessors' data, compressed
    /// when compressed); 0 until the writer's caller fills it in.
    #[serde(default)]
    pub bytes: usize,
}

/// What the chain's decimation run did, for reports and `--json`: why it stopped and, when it
/// stopped short, what refused the last collapses (see `SimplifyReport`).
#[derive(Clone, Debug, Serialize)]
pub struct RunSummary {
    /// Triangles the run reached.
    pub triangles: usize,
    /// The coarsest level's target.
    pub target_triangles: usize,
    /// `SimplifyReport::stop`, as text.
    pub stop: String,
    /// `SimplifyReport::blocked` by blocker name (non-zero counts only).
    pub blocked: std::collections::BTreeMap<&'static str, usize>,
    /// `SimplifyReport::refused` by blocker name (non-zero counts only).
    pub refused: std::collections::BTreeMap<&'static str, usize>,
    /// `SimplifyReport::permissive_from`: levels below this many triangles crossed seams.
    pub permissive_from: Option<usize>,
    /// `SimplifyReport::relaxed`: the ladder stages the run used.
    pub relaxed: Vec<RelaxedStage>,
    /// `SimplifyReport::pruned`.
    pub pruned: PrunedSummary,
    /// `SimplifyReport::bubbles`.
    pub bubbles: BubblesSummary,
    /// `SimplifyReport::closed_holes`: holes of three edges closed.
    pub closed_holes: usize,
    /// `SimplifyReport::swaps`: interior edges swapped to let collapses through.
    pub swaps: usize,
    /// `SimplifyReport::handles`: handles cut.
    pub handles: usize,
    /// `SimplifyReport::topology_floor`: when the run stopped short, the fewest triangles its
    /// output's topology allows.
    pub topology_floor: Option<FloorSummary>,
}

/// One stage of the escalation ladder a run used (`SimplifyReport::relaxed`), for `--json`.
#[derive(Clone, Debug, Serialize, PartialEq, Eq)]
pub struct RelaxedStage {
    /// `Stage::name`.
    pub stage: &'static str,
    /// Levels with fewer triangles than this needed the stage.
    pub from_triangles: usize,
}

impl RelaxedStage {
    /// The stages of `report`, in order.
    pub fn of(report: &SimplifyReport) -> Vec<RelaxedStage> {
        report
            .relaxed
            .iter()
            .map(|r| RelaxedStage {
                stage: r.stage.name(),
                from_triangles: r.from_triangles,
            })
            .collect()
    }
}

/// `SimplifyReport::pruned`, for `--json`.
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub struct PrunedSummary {
    /// Components removed whole.
    pub components: usize,
    /// Their triangles.
    pub triangles: usize,
}

impl PrunedSummary {
    /// The pruned components of `report`.
    pub fn of(report: &SimplifyReport) -> PrunedSummary {
        PrunedSummary {
            components: report.pruned.components,
            triangles: report.pruned.triangles,
        }
    }
}

/// `SimplifyReport::bubbles`, for `--json`.
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub struct BubblesSummary {
    /// Bubbles (closed sheets on non-manifold edges) removed.
    pub sheets: usize,
    /// Their triangles.
    pub triangles: usize,
}

impl BubblesSummary {
    /// The bubbles `report`'s run removed.
    pub fn of(report: &SimplifyReport) -> BubblesSummary {
        BubblesSummary {
            sheets: report.bubbles.sheets,
            triangles: report.bubbles.triangles,
        }
    }
}

/// `SimplifyReport::topology_floor` (`curvlod_mesh::TriangleFloor`), for `--json`.
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub struct FloorSummary {
    /// The fewest triangles a mesh of this topology can have.
    pub triangles: usize,
    /// Connected components.
    pub components: usize,
    /// Boundary loops of the manifold components.
    pub holes: usize,
    /// Handles of the manifold components.
    pub genus: i64,
    /// Components with a non-manifold edge or vertex, counted one triangle each.
    pub nonmanifold_components: usize,
    /// Whether the target is below the floor, so that no collapse keeping the topology could
    /// reach it.
    pub above_target: bool,
}

impl FloorSummary {
    /// The floor of `report`, when it has one (the run stopped short).
    pub fn of(report: &SimplifyReport) -> Option<FloorSummary> {
        report.topology_floor.map(|f| FloorSummary {
            triangles: f.triangles,
            components: f.components,
            holes: f.holes,
            genus: f.genus,
            nonmanifold_components: f.nonmanifold_components,
            above_target: f.triangles > report.target_triangles,
        })
    }

    /// One line for a report: the floor, what sets it, and whether it is above the target.
    pub fn describe(&self) -> String {
        let verdict = if self.above_target {
            "more than the target: no collapse that keeps the topology can reach it"
        } else {
            "fewer than the target: the topology does not forbid it"
        };
        format!(
            "the output's topology ({} component{}, genus {}, {} hole{}{}) needs at least {} triangles, {}",
            self.components,
            if self.components == 1 { "" } else { "s" },
            self.genus,
            self.holes,
            if self.holes == 1 { "" } else { "s" },
            if self.nonmanifold_components > 0 {
                format!(", {} non-manifold", self.nonmanifold_components)
            } else {
                String::new()
            },
            self.triangles,
            verdict
        )
    }
}

impl RunSummary {
    /// The summary of `report`.
    pub fn of(report: &SimplifyReport) -> RunSummary {
        RunSummary {
            triangles: report.triangles,
            target_triangles: report.target_triangles,
            stop: format!("{:?}", report.stop),
            blocked: report.blocked.named().into_iter().collect(),
            refused: report.refused.named().into_iter().collect(),
            permissive_from: report.permissive_from,
            relaxed: RelaxedStage::of(report),
            pruned: PrunedSummary::of(report),
            bubbles: BubblesSummary::of(report),
            closed_holes: report.closed_holes,
            swaps: report.swaps,
            handles: report.handles,
            topology_floor: FloorSummary::of(report),
        }
    }
}

/// A chain of levels, finest first, from one decimation run.
#[derive(Clone, Debug)]
pub struct LodChain {
    /// The levels, finest first.
    pub levels: Vec<LodLevel>,
    /// What the single decimation run (down to the coarsest level) did.
    pub report: SimplifyReport,
    /// Seconds in the decimation run.
    pub simplify_seconds: f64,
    /// Seconds rebuilding the levels from the collapse record.
    pub replay_seconds: f64,
    /// Seconds sampling and indexing the input for the measurements (shared by all levels;
    /// each level's own share is in [`LodLevel::measure_seconds`]).
    pub reference_seconds: f64,
}

impl LodChain {
    /// Decimates `mesh` once down to the coarsest level, rebuilds the others from the collapse
    /// record, and measures every level against `mesh`. `progress` sees the decimation run.
    pub fn build(
        mesh: &Mesh,
        options: &LodOptions,
        progress: &(dyn Fn(Progress) + Sync),
    ) -> Result<LodChain, LodError> {
        let n = mesh.triangle_count();
        let mut simplify = options.simplify.clone();
        simplify.max_error = None;
        match &options.levels {
            Levels::Ratios(r) => {
                check(r, |x| x > 0.0 && x <= 1.0, "ratios must be in (0, 1]")?;
                let lowest = r.iter().copied().fold(f32::INFINITY, f32::min);
                simplify.target = Target::Ratio(lowest);
            }
            Levels::MaxErrors(e) => {
                check(e, |x| x >= 0.0, "max errors must be >= 0")?;
                let highest = e.iter().copied().fold(0.0, f32::max);
                simplify.target = Target::Triangles(0);
                simplify.max_error = Some(highest);
            }
        }
        // The input is sampled and indexed once for every level, on another thread while the
        // decimator (mostly sequential) runs.
        let (run, simplify_seconds, (reference, reference_seconds)) = std::thread::scope(|s| {
            let reference = s.spawn(|| {
                let start = Instant::now();
                let reference = Reference::new(mesh, &options.measure.pool(n, &options.metrics));
                (reference, start.elapsed().as_secs_f64())
            });
            let start = Instant::now();
            let run = simplify_with_progress(mesh, &simplify, progress);
            let seconds = start.elapsed().as_secs_f64();
            let reference = reference.join().expect("sampling the input does not panic");
            (run, seconds, reference)
        });
        let run = run?;

        // Targets in triangles, and the collapse error each level's prefix reaches.
        let collapses = run.record.collapses();
        let mut running_max = Vec::with_capacity(collapses.len());
        let mut m = 0.0f32;
        for c in collapses {
            m = m.max(c.error);
            running_max.push(m);
        }
        let targets: Vec<usize> = match &options.levels {
            Levels::Ratios(r) => r
                .iter()
                .map(|&x| curvlod_decimate::target_triangles(Target::Ratio(x), n))
                .collect(),
            Levels::MaxErrors(e) => e
                .iter()
                .map(|&bound| {
                    let prefix = running_max.partition_point(|&m| m <= bound);
                    match prefix {
                        0 => n,
                        k => collapses[k - 1].triangles_after as usize,
                    }
                })
                .collect(),
        };
        let start = Instant::now();
        let meshes = run.record.levels(mesh, &targets)?;
        let replay_seconds = start.elapsed().as_secs_f64();
        let collapse_error = |triangles: usize| {
            let prefix = collapses.partition_point(|c| c.triangles_after as usize >= triangles);
            if prefix == 0 {
                0.0
            } else {
                running_max[prefix - 1] as f64
            }
        };

        let reference = reference?;
        let cap = options.metrics.samples.max(options.metrics.edge_samples);
        let mut levels: Vec<LodLevel> = meshes
            .into_par_iter()
            .zip(targets)
            .map(|(level, target)| {
                let start = Instant::now();
                // A level that asks for every triangle is the input itself, untouched (a
                // replay would drop unreferenced vertices), and measures zero.
                let exact = target >= n;
                let level = if exact { mesh.clone() } else { level };
                let error = if exact && !options.quantize {
                    DistanceStats::default()
                } else {
                    let budget = options.measure.budget(level.triangle_count(), cap);
                    let seeds = costliest_removed(collapses, level.triangle_count(), budget / 4);
                    let measured = if options.quantize {
                        &quantized(&level)
                    } else {
                        &level
                    };
                    Comparison::within(&reference, measured, budget, &seeds)?
                        .distances()
                        .symmetric_relative()
                };
                Ok(LodLevel {
                    collapse_error: collapse_error(level.triangle_count()),
                    mesh: level,
                    target_triangles: target,
                    error,
                    coverage: 0.0,
                    measure_seconds: start.elapsed().as_secs_f64(),
                })
            })
            .collect::<Result<_, LodError>>()?;
        levels.sort_by_key(|l| std::cmp::Reverse(l.mesh.triangle_count()));
        let errors: Vec<f64> = levels.iter().map(|l| l.error.max).collect();
        for (level, c) in levels.iter_mut().zip(options.coverage.thresholds(&errors)) {
            level.coverage = c;
        }
        Ok(LodChain {
            levels,
            report: run.report,
            simplify_seconds,
            replay_seconds,
            reference_seconds,
        })
    }

    /// One summary per level, finest first.
    pub fn summaries(&self) -> Vec<LevelSummary> {
        self.levels
            .iter()
            .map(|l| LevelSummary {
                triangles: l.mesh.triangle_count(),
                target_triangles: l.target_triangles,
                hausdorff: l.error.max,
                rms: l.error.rms,
                mean: l.error.mean,
                collapse_error: l.collapse_error,
                coverage: l.coverage,
                permissive: self
                    .report
                    .permissive_from
                    .is_some_and(|n| l.mesh.triangle_count() < n),
                relaxed: self
                    .report
                    .relaxed
                    .iter()
                    .filter(|r| l.mesh.triangle_count() < r.from_triangles)
                    .map(|r| r.stage.name())
                    .collect(),
                bytes: 0,
            })
            .collect()
    }
}

/// `mesh` with its positions snapped to its quantization grid: what a reader of the quantized
/// GLB gets back.
fn quantized(mesh: &Mesh) -> Mesh {
    let mut out = mesh.clone();
    if let Some(grid) = curvlod_scene::PositionGrid::over([mesh]) {
        out.transform(
            |p| curvlod_mesh::Vec3::from_array(grid.snap(p.to_array())),
            |n| n,
        );
    }
    out
}

/// The input vertices merged (removed and kept) by the `count` costliest collapses of the prefix that leaves
/// `triangles` triangles, costliest first: where the level most likely strays furthest from
/// the input, so that the scaled measure searches there.
fn costliest_removed(
    collapses: &[curvlod_decimate::Collapse],
    triangles: usize,
    count: usize,
) -> Vec<u32> {
    let prefix = collapses.partition_point(|c| c.triangles_after as usize >= triangles);
    let mut order: Vec<usize> = (0..prefix).collect();
    let count = count.min(prefix);
    if count == 0 {
        return Vec::new();
    }
    order.select_nth_unstable_by(count - 1, |&a, &b| {
        collapses[b]
            .error
            .total_cmp(&collapses[a].error)
            .then(a.cmp(&b))
    });
    order.truncate(count);
    order.sort_by(|&a, &b| {
        collapses[b]
            .error
            .total_cmp(&collapses[a].error)
            .then(a.cmp(&b))
    });
    order
        .into_iter()
        .flat_map(|i| [collapses[i].removed, collapses[i].kept])
        .collect()
}

fn check(values: &[f32], ok: impl Fn(f32) -> bool, what: &'static str) -> Result<(), LodError> {
    if values.is_empty() {
        return Err(LodError::NoLevels);
    }
    match values.iter().find(|&&x| !x.is_finite() || !ok(x)) {
        Some(&value) => Err(LodError::BadLevel {
            value,
            expected: what,
        }),
        None => Ok(()),
    }
}
