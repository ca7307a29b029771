//! Quadric-error edge-collapse simplification of a [`Mesh`], guided by per-vertex importance.
//!
//! What it implements:
//!
//! * Michael Garland and Paul S. Heckbert, *Surface Simplification Using Quadric Error
//!   Metrics*, SIGGRAPH 1997: plane quadrics (weighted by √area rather than area, for the
//!   Hausdorff distance on scans: see `quadric.rs`), boundary constraint planes, optimal
//!   placement by a 3×3 solve, a priority queue of edge collapses.
//! * Hugues Hoppe, *New Quadric Metric for Simplifying Meshes with Appearance Attributes*,
//!   IEEE Visualization 1999: attribute quadrics per wedge (normals, UVs, colours), so that
//!   attributes follow the surface and seams stay seams.
//! * The link condition of Dey, Edelsbrunner, Guha and Nekhayev, *Topology Preserving Edge
//!   Contraction*, 1999, so that a manifold stays a manifold with its genus.
//! * Vertex kinds and collapse rules as a table, an idea taken from meshoptimizer's simplifier
//!   (Arseny Kapoulkine): see `kinds.rs`. Non-manifold curves (edges of three or more
//!   triangles, where fins, flaps and parts meet) are one more kind of curve: a vertex on one
//!   moves along it as a border vertex moves along its border, the link condition holding on
//!   every sheet at the edge, with constraint planes along it as along borders.
//!
//! Curvature enters as plain numbers: [`SimplifyOptions::guidance`] holds a [`Guidance`], an
//! importance `w ≥ 0` per position and a weight λ; by default every collapse cost becomes
//! `cost · (1 + λ·w)`, and [`GuidanceForm`] has the other forms the guidance study measured.
//! This crate does not depend on the curvature crate; any per-vertex importance can drive it.
//!
//! Every run returns what it did ([`SimplifyReport`]) and the sequence of collapses
//! ([`CollapseRecord`]), from which any coarser level can be rebuilt without simplifying again.
//!
//! Two engines take the collapses ([`Engine`]): the greedy one, always the cheapest collapse of
//! the whole mesh next, and the passes one, which costs every candidate once, in parallel, and
//! takes them in passes (Wu and Kobbelt, *Fast Mesh Decimation by Multiple-Choice Techniques*,
//! 2002, for why a near-greedy order loses little). Both are loops over the same pieces, one
//! module each: the shared state and its set-up (`state`, `setup`), the per-position triangle
//! lists (`adjacency`), costing a candidate (`candidate`), the validity checks (`validity`),
//! performing a collapse (`collapse`), removing bubbles (`bubbles`), cutting handles
//! (`handles`) and the record (`record`); `greedy` and `passes` hold
//! only their own order and bookkeeping. Before either runs, triangles over the same three
//! positions (back-to-back sheets, duplicates) are set aside to follow their first copy
//! (`twins`), and inconsistently wound components are wound consistently for the run
//! (`orient`); the output writes every triangle back with its input winding. For the same input and options, either engine's
//! output is the same at any thread count.
//!
//! What this crate is not for: reading or writing files, computing curvature, measuring
//! distances between meshes.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod adjacency;
mod attributes;
mod bubbles;
mod candidate;
mod collapse;
mod engine;
mod greedy;
mod guidance;
mod handles;
mod kinds;
mod orient;
mod passes;
mod quadric;
mod queue;
mod record;
mod setup;
mod state;
mod swap;
mod twins;
mod validity;

pub use curvlod_mesh::Progress;
pub use guidance::{most_important, rank_normalized, GuidanceForm, PLACEMENT_MARGIN};
pub use record::{Collapse, CollapseRecord};

use curvlod_mesh::{Mesh, MeshError};
use thiserror::Error;

/// How many triangles to aim for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target {
    /// A fraction of the input's triangles, in `[0, 1]` (rounded to the nearest count).
    Ratio(f32),
    /// An absolute triangle count.
    Triangles(usize),
}

/// Which collapse engine runs. Both apply the same quadrics, kind rules, validity checks,
/// curvature weights and stop conditions, and record their collapses the same way; they differ
/// in the order in which they take collapses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Engine {
    /// Candidates costed in parallel and taken in passes, cheapest first, each pass skipping the
    /// candidates next to a collapse it already made; every collapse is still exact and checked
    /// on the current mesh. Several times faster than `Greedy`, with nearly its quality
    /// (BENCHMARKS.md "Decimation").
    Passes,
    /// The exact greedy order: always the cheapest collapse of the whole mesh next, with the
    /// kept vertex's edges re-costed after each one.
    #[default]
    Greedy,
}

impl Engine {
    /// The engine's name, as the CLI's `--engine` and every report spell it: `"passes"` or
    /// `"greedy"`.
    pub fn name(self) -> &'static str {
        match self {
            Engine::Passes => "passes",
            Engine::Greedy => "greedy",
        }
    }
}

/// How UV seams and material borders constrain the collapses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Seams {
    /// Seams stay seams: a seam vertex moves only along its seam, a vertex where seams meet
    /// (or a seam meets a border) stays where it is. Textures stay exactly on their charts,
    /// but a mesh cut into many charts stops early ([`Blocker::Seam`],
    /// [`Blocker::SeamJunction`]).
    #[default]
    Strict,
    /// A collapse may cross a seam or a material border: every wedge of the removed vertex
    /// merges into the kept vertex's wedge that costs it least, and the merged wedge's attribute
    /// quadric (UV and normal distortion, see [`AttributeWeights`]) enters the collapse cost, so
    /// that crossings where the attributes barely jump come first. A crossing collapse that
    /// would turn a triangle over in texture space (fold a UV chart) is refused
    /// ([`Blocker::UvFold`]). Vertices on a border stay bound by the border rules. After the
    /// idea of meshoptimizer 1.x's permissive mode (Kapoulkine).
    Permissive,
    /// Strict until no strict collapse is left short of the target, then the escalation
    /// ladder [`Stage::AUTO`] (permissive seams first) unless [`SimplifyOptions::ladder`] names
    /// another ([`SimplifyReport::relaxed`] says which stage each level needed): a level that
    /// the strict rules reach is exactly the strict run's.
    Auto,
}

impl Seams {
    /// The choice's name, as the command line and the JSON records spell it: `"strict"`,
    /// `"permissive"` or `"auto"`.
    pub fn name(self) -> &'static str {
        match self {
            Seams::Strict => "strict",
            Seams::Permissive => "permissive",
            Seams::Auto => "auto",
        }
    }
}

/// A rule the escalation ladder relaxes when the rules so far run out short of the target
/// ([`SimplifyOptions::ladder`]). Each stage keeps the ones before it relaxed; a stage that
/// finds nothing to relax is skipped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum Stage {
    /// Collapses may cross seams, as under [`Seams::Permissive`].
    Seams,
    /// Whole disconnected components are removed, smallest first, when removing one costs no
    /// more than the level's error allows: its error (half its bounding-box diagonal, the
    /// farthest any of its points is from its centre) is at most [`SimplifyOptions::max_error`],
    /// or without a bound at most the largest collapse error of the run. The largest
    /// component (by triangles) always stays. The run starts again from the input and prunes
    /// where the rest of the mesh is at the target, so that the remaining components are not
    /// collapsed further than the target needs ([`SimplifyReport::pruned`] counts them).
    Prune,
    /// Bubbles are removed: closed sheets hanging on non-manifold edges (a sheet is a maximal
    /// set of triangles connected across edges of two triangles; a bubble touches an edge of
    /// three or more triangles and has two of its own triangles on every other edge of its
    /// triangles, or, with a vertex on no other sheet, one), such as a ribbon of flat
    /// tetrahedra zipped onto a surface or a cap on a surface, whose pinned vertices nothing
    /// can collapse. Bubbles sharing non-manifold edges go together or not at all, the largest
    /// sheet (by area) of them and of the sheets they hang on stays, nothing goes where an edge would be
    /// left with one triangle (no hole opens), and only when their width is within the level's
    /// error as
    /// under [`Stage::Prune`]: the largest distance from a point that goes to the triangles
    /// that stay around them is at most [`SimplifyOptions::max_error`], or without a bound at
    /// most the largest collapse error of the run, so that a thin ribbon goes and a large flat
    /// closed plate stays. The vertices left manifold may collapse then
    /// ([`SimplifyReport::bubbles`] counts what went).
    Bubbles,
    /// A collapse whose optimal position would turn a face over, with either end free to go,
    /// is tried at its kept end, its removed end and its midpoint instead, and takes the one
    /// of least geometric error that passes every check (meshoptimizer collapses onto an end
    /// only). Loosens no check: it only looks at more places, and a fallback place must also
    /// leave no face facing away from the input face it comes from (as under [`Stage::Turn`]).
    Place,
    /// Border vertices where a seam or material border meets the border (each has several
    /// wedges, so the strict and permissive rules pin it) may move along their border onto
    /// another such vertex (or a complex or locked one), their wedges merging as at a
    /// permissive seam crossing: the attribute quadrics price it and no UV chart may fold.
    /// Needs attributes; loosens no geometric check. Without it, a mesh whose borders are
    /// lined with such vertices (a glTF model with hard-edged shells) keeps every one of
    /// them, and the interior between those fixed outlines runs out of collapses that turn no
    /// face over.
    Rims,
    /// When nothing is collapsible, interior edges are swapped (triangles `abc`, `bad` become
    /// `cdb`, `dca`) to let a refused collapse through, each group of swaps together with the
    /// collapse it unblocks, while that makes progress: the topology stays, the connectivity
    /// changes (a surface of genus `g` otherwise stops where every edge left lies on a 3-cycle
    /// the link condition refuses, well above the fewest triangles its genus allows). A swap
    /// must stay within the level's error as under [`Stage::Prune`]: the height of the
    /// tetrahedron `abcd` is at most [`SimplifyOptions::max_error`], or without a bound at most
    /// the largest collapse error of the run so far; it creates no edge that exists already,
    /// turns no face past the normal limit or away from its input face, and leaves borders,
    /// seams and material borders alone ([`SimplifyReport::swaps`] counts the swaps).
    Swap,
    /// A hole whose border has shrunk to three edges closes, by collapsing one of them (the
    /// other two become one interior edge), when the hole is below the level's error: half
    /// its bounding-box diagonal is at most [`SimplifyOptions::max_error`], or without a bound
    /// at most the largest collapse error of the run when the stage begins, as for
    /// [`Stage::Prune`]. Nothing else of the border rules changes: border vertices still
    /// move only along their border, so an outline or a hole larger than the level's error
    /// stays ([`SimplifyReport::closed_holes`] counts the holes closed).
    Holes,
    /// The normal-turn limit ([`SimplifyOptions::max_normal_change_degrees`]) widens to 90°
    /// for collapses within the level's error (at most [`SimplifyOptions::max_error`], or
    /// without a bound at most the largest collapse error of the run, raised as the run goes
    /// on, as for [`Stage::Holes`]): those are refused only when they turn a face over, from
    /// where it is now or from the input face it comes from (turns below 90° add up). A
    /// costlier collapse keeps the limit: at the coarsest levels the optimal position of an
    /// expensive collapse can sit far off the surface, and the limit is what stops it.
    Turn,
    /// Handles thinner than the level's error are cut ([`SimplifyReport::handles`] counts
    /// them): an edge `(a, b)` whose ends share exactly one neighbour `c` off its two
    /// triangles (the 3-cycle `a b c` goes around a handle, and the link condition refuses the
    /// edge) collapses all the same, which pinches the surface at `(v, c)`, and `v` and `c`
    /// split in two along the pinch. The mesh stays manifold, the genus drops by one, and two
    /// triangles go as in any collapse. A cycle that separates its surface (a thin neck) is
    /// cut only after [`Stage::Prune`] and when the piece it cuts off is smaller than the rest
    /// and within the level's error, the piece then pruned. Only when half of
    /// `(a, b)` is within the level's error as under [`Stage::Prune`] (at most
    /// [`SimplifyOptions::max_error`], or without a bound at most the largest collapse error
    /// of the run), the collapse passes every other check, and `a`, `b`, `c` each have one
    /// closed fan and one wedge; thinnest first. Without it, a surface of genus `g` stops
    /// where every edge left goes around a handle: a CAD part of genus 9 in ../shared at 94
    /// triangles of its 74 at 2 %. It changes the topology, so it comes last.
    Handles,
    /// Border vertices may leave their border: along an interior edge onto an interior vertex
    /// (which then carries the border), and a hole of three edges may close by collapsing one
    /// of them (the link condition refuses both otherwise). The boundary planes of the quadrics
    /// price both, so the cheap ones come first.
    Border,
}

impl Stage {
    /// The ladder of [`Seams::Auto`] (the LOD chains' default), each stage only where the
    /// ones before it run out, so that every level they reach stays theirs: permissive seams
    /// (textures bend but stay on their charts), then pruning and closing holes (pieces and
    /// holes below the level's error are invisible at that level), then other placements
    /// where the optimal one turns a face over, then rims (seams ending on a border give way
    /// there too). None of those loosens a geometric check. Then, for collapses
    /// within the level's error, the normal-turn limit widens to 90° ([`Stage::Turn`]): a
    /// face may turn further, but still none turns over, from where it is or from its input
    /// face, the limit meshoptimizer keeps (without it the coarsest levels of textured models
    /// stop short: the helmet of ../shared at 462 of its 309 at 2 %). Then edges swap within
    /// the level's error to let refused collapses through ([`Stage::Swap`]): the connectivity
    /// changes, the topology does not. Last, bubbles thinner than the level's error go
    /// ([`Stage::Bubbles`]; a ribbon of flat tetrahedra pins every vertex on it: the office
    /// chair of ../shared stops at 428 of its 138 at 2 % without it). It loosens no check,
    /// but it comes last so that every level the stages before it reach stays theirs: right
    /// after pruning, it removes two tetrahedra of the helmet, which then ends one triangle
    /// above its 309 at 2 %. After it, and only there, handles thinner than the level's error
    /// are cut ([`Stage::Handles`]): the one stage that changes the genus, where a closed
    /// surface has nothing left but edges around handles. BENCHMARKS.md "Reaching LOD
    /// targets" measures each.
    /// [`Stage::ALL`] adds [`Stage::Border`], which changes outlines.
    pub const AUTO: [Stage; 9] = [
        Stage::Seams,
        Stage::Prune,
        Stage::Holes,
        Stage::Place,
        Stage::Rims,
        Stage::Turn,
        Stage::Swap,
        Stage::Bubbles,
        Stage::Handles,
    ];

    /// Every stage, in the order that changes the least first: [`Stage::AUTO`], then borders
    /// (holes and outlines change last).
    pub const ALL: [Stage; 10] = {
        let mut all = [Stage::Border; 10];
        let mut i = 0;
        while i < Stage::AUTO.len() {
            all[i] = Stage::AUTO[i];
            i += 1;
        }
        all
    };

    /// A short snake-case name, as `--json` prints it: `"seams"`, `"prune"`, `"holes"`,
    /// `"place"`, `"rims"`, `"turn"`, `"swap"`, `"bubbles"`, `"handles"`, `"border"`.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Seams => "seams",
            Stage::Prune => "prune",
            Stage::Bubbles => "bubbles",
            Stage::Handles => "handles",
            Stage::Holes => "holes",
            Stage::Place => "place",
            Stage::Rims => "rims",
            Stage::Turn => "turn",
            Stage::Swap => "swap",
            Stage::Border => "border",
        }
    }
}

/// One stage of the escalation ladder that a run used.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Relaxation {
    /// The stage.
    pub stage: Stage,
    /// The triangle count from which it applied: levels with fewer triangles needed it.
    pub from_triangles: usize,
}

/// Disconnected components removed whole ([`Stage::Prune`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Pruned {
    /// Components removed.
    pub components: usize,
    /// Their triangles when they were removed.
    pub triangles: usize,
}

/// Bubbles removed ([`Stage::Bubbles`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Bubbles {
    /// Bubbles (closed sheets) removed.
    pub sheets: usize,
    /// Their triangles when they were removed.
    pub triangles: usize,
}

/// Relative weights of attribute deviations against geometric deviation.
///
/// Positions are measured in units of the bounding-box diagonal, so a weight `ω` makes an
/// attribute error `e` cost as much as a geometric error of `ω·e` diagonals.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct AttributeWeights {
    /// Unit normals. Default 0.1: a normal turned by 0.01 rad (0.6°) costs like a 0.1 %
    /// diagonal displacement, about the geometric error of a 10 % level on a scanned model, so
    /// shading matters where the geometry is flat but does not dominate curved regions, where
    /// smooth normals change with the geometry anyway.
    pub normal: f32,
    /// Texture coordinates. Default 1: one texel of a 1024² texture (0.001) costs like a 0.1 %
    /// diagonal displacement.
    pub uv: f32,
    /// Linear RGBA colours. Default 0.25: one 8-bit step (0.004) costs like a 0.1 % diagonal
    /// displacement.
    pub color: f32,
}

impl AttributeWeights {
    /// This value with [`AttributeWeights::normal`] set to `normal`.
    pub fn with_normal(mut self, normal: f32) -> Self {
        self.normal = normal;
        self
    }

    /// This value with [`AttributeWeights::uv`] set to `uv`.
    pub fn with_uv(mut self, uv: f32) -> Self {
        self.uv = uv;
        self
    }

    /// This value with [`AttributeWeights::color`] set to `color`.
    pub fn with_color(mut self, color: f32) -> Self {
        self.color = color;
        self
    }
}

impl Default for AttributeWeights {
    fn default() -> Self {
        AttributeWeights {
            normal: 0.1,
            uv: 1.0,
            color: 0.25,
        }
    }
}

/// Per-position importance and its weight: by default every collapse costs
/// `cost · (1 + weight · w)`, `w` the larger importance of the edge's two ends
/// ([`GuidanceForm`] has the other forms). One value, so that the weight and the data it
/// weighs cannot disagree.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct Guidance {
    /// λ, finite and ≥ 0 (0 is plain quadric error, bit for bit).
    pub weight: f32,
    /// One importance `w ≥ 0` per position of the mesh (for example from
    /// `curvlod_curvature::importance`).
    pub importance: Vec<f32>,
    /// Where the importance enters. Default [`GuidanceForm::Cost`].
    pub form: GuidanceForm,
}

impl Guidance {
    /// Importance `importance` (one per position) at weight `weight`, on the cost.
    pub fn new(weight: f32, importance: Vec<f32>) -> Guidance {
        Guidance {
            weight,
            importance,
            form: GuidanceForm::default(),
        }
    }

    /// This value with [`Guidance::form`] set to `form`.
    pub fn with_form(mut self, form: GuidanceForm) -> Self {
        self.form = form;
        self
    }
}

/// Options of [`simplify`]. Every field has a documented default (`SimplifyOptions::default()`);
/// set the fields of a default value (the struct is `#[non_exhaustive]`).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct SimplifyOptions {
    /// Triangles to aim for. Default: `Target::Ratio(0.5)`. The run never goes below it; it
    /// lands on it exactly unless every remaining collapse would overshoot (most remove two
    /// triangles) or something else stops it first, and the report says which.
    pub target: Target,
    /// Stop collapsing where the error would exceed this, as a fraction of the bounding-box
    /// diagonal (the error of a collapse is the root-mean-square distance of the merged vertex
    /// to the original planes its quadric holds). Default: `None`, no bound.
    pub max_error: Option<f32>,
    /// Weight of the boundary constraint planes (perpendicular to the surface through every
    /// boundary edge, weighted by the edge's length) relative to the surface planes (weighted by
    /// the square root of their area).
    /// Default 10: pulling a border inwards changes the silhouette, so it should cost more than
    /// the same displacement across a surface; with 10, a border vertex moved by `d` costs
    /// about as much as an interior vertex moved by `√10·d ≈ 3d`.
    pub boundary_weight: f32,
    /// Keep every boundary vertex where it is. Default false.
    pub lock_border: bool,
    /// Positions that must not move or disappear. Default: none.
    pub locked_vertices: Vec<u32>,
    /// Take normals, UVs and colours into account and keep them in the output. When false the
    /// output carries positions only. Default true.
    pub attributes: bool,
    /// Attribute weights. Default: [`AttributeWeights::default`].
    pub attribute_weights: AttributeWeights,
    /// A collapse is refused if it turns any remaining face's normal by more than this many
    /// degrees. Default 60: 90 would only catch outright flips; below 90 also refuses the
    /// near-folds that a later collapse would complete, and 60 still lets collapses through on
    /// regions curved by up to a right angle across two triangles.
    pub max_normal_change_degrees: f32,
    /// Optional minimum triangle quality `q = 4√3·area / Σ edge²` (1 for an equilateral
    /// triangle): a collapse that would make a face worse than this and worse than it was is
    /// refused. Default 0 (off; zero-area faces are refused regardless).
    pub min_quality: f32,
    /// Importance-weighted costs (for example curvature's). Default `None`: plain quadric
    /// error.
    pub guidance: Option<Guidance>,
    /// The collapse engine. Default: [`Engine::default`].
    pub engine: Engine,
    /// How seams constrain the collapses. Default: [`Seams::Strict`] (LOD chains use
    /// [`Seams::Auto`]).
    pub seams: Seams,
    /// The escalation ladder: the stages relaxed in turn, each when the rules so far run out
    /// short of the target. Default empty: the strict rules only, or [`Stage::AUTO`] under
    /// [`Seams::Auto`].
    pub ladder: Vec<Stage>,
}

impl SimplifyOptions {
    /// This value with [`SimplifyOptions::target`] set to `target`.
    pub fn with_target(mut self, target: Target) -> Self {
        self.target = target;
        self
    }

    /// This value with [`SimplifyOptions::max_error`] set to `max_error`.
    pub fn with_max_error(mut self, max_error: Option<f32>) -> Self {
        self.max_error = max_error;
        self
    }

    /// This value with [`SimplifyOptions::boundary_weight`] set to `boundary_weight`.
    pub fn with_boundary_weight(mut self, boundary_weight: f32) -> Self {
        self.boundary_weight = boundary_weight;
        self
    }

    /// This value with [`SimplifyOptions::lock_border`] set to `lock_border`.
    pub fn with_lock_border(mut self, lock_border: bool) -> Self {
        self.lock_border = lock_border;
        self
    }

    /// This value with [`SimplifyOptions::locked_vertices`] set to `locked_vertices`.
    pub fn with_locked_vertices(mut self, locked_vertices: Vec<u32>) -> Self {
        self.locked_vertices = locked_vertices;
        self
    }

    /// This value with [`SimplifyOptions::attributes`] set to `attributes`.
    pub fn with_attributes(mut self, attributes: bool) -> Self {
        self.attributes = attributes;
        self
    }

    /// This value with [`SimplifyOptions::attribute_weights`] set to `attribute_weights`.
    pub fn with_attribute_weights(mut self, attribute_weights: AttributeWeights) -> Self {
        self.attribute_weights = attribute_weights;
        self
    }

    /// This value with [`SimplifyOptions::max_normal_change_degrees`] set to `max_normal_change_degrees`.
    pub fn with_max_normal_change_degrees(mut self, max_normal_change_degrees: f32) -> Self {
        self.max_normal_change_degrees = max_normal_change_degrees;
        self
    }

    /// This value with [`SimplifyOptions::min_quality`] set to `min_quality`.
    pub fn with_min_quality(mut self, min_quality: f32) -> Self {
        self.min_quality = min_quality;
        self
    }

    /// This value with [`SimplifyOptions::guidance`] set to `guidance`.
    pub fn with_guidance(mut self, guidance: Option<Guidance>) -> Self {
        self.guidance = guidance;
        self
    }

    /// This value with [`SimplifyOptions::engine`] set to `engine`.
    pub fn with_engine(mut self, engine: Engine) -> Self {
        self.engine = engine;
        self
    }

    /// This value with [`SimplifyOptions::seams`] set to `seams`.
    pub fn with_seams(mut self, seams: Seams) -> Self {
        self.seams = seams;
        self
    }

    /// This value with [`SimplifyOptions::ladder`] set to `ladder`.
    pub fn with_ladder(mut self, ladder: Vec<Stage>) -> Self {
        self.ladder = ladder;
        self
    }

    /// The stages this run may relax, in order (see [`SimplifyOptions::ladder`]).
    pub fn stages(&self) -> Vec<Stage> {
        if self.ladder.is_empty() && self.seams == Seams::Auto {
            Stage::AUTO.to_vec()
        } else {
            self.ladder.clone()
        }
    }
}

impl Default for SimplifyOptions {
    fn default() -> Self {
        SimplifyOptions {
            target: Target::Ratio(0.5),
            max_error: None,
            boundary_weight: 10.0,
            lock_border: false,
            locked_vertices: Vec::new(),
            attributes: true,
            attribute_weights: AttributeWeights::default(),
            max_normal_change_degrees: 60.0,
            min_quality: 0.0,
            guidance: None,
            engine: Engine::default(),
            seams: Seams::default(),
            ladder: Vec::new(),
        }
    }
}

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum StopReason {
    /// The target triangle count was reached exactly.
    TargetReached,
    /// Every remaining collapse would exceed [`SimplifyOptions::max_error`].
    ErrorBound,
    /// Every remaining collapse would remove more triangles than are left above the target
    /// (typically one triangle above it with only two-triangle collapses left).
    WouldOvershoot,
    /// No valid collapse is left (topology, kinds, locks or flips forbid them all).
    NothingCollapsible,
}

/// Which rule or check refused a collapse. [`Refusals`] counts them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Blocker {
    /// Its error exceeds [`SimplifyOptions::max_error`].
    ErrorBound,
    /// It would remove more triangles than are left above the target.
    Overshoot,
    /// A seam vertex would leave its seam (the kind rules for seam vertices).
    Seam,
    /// A border vertex would leave its border (the kind rules for border vertices).
    Border,
    /// Both ends are locked ([`SimplifyOptions::lock_border`],
    /// [`SimplifyOptions::locked_vertices`]), or the movable end may only land on its own kind.
    Locked,
    /// Both ends are pinned where seams meet each other or a border ((a complex vertex)
    /// on a manifold fan).
    SeamJunction,
    /// Both ends are pinned by non-manifold topology ((a complex vertex): several fans,
    /// an edge with more than two triangles, inconsistent orientation), or the edge itself has
    /// more than two triangles.
    NonManifold,
    /// The link condition: the ends share a neighbour that is not an apex of the edge's
    /// triangles, so the collapse would pinch the surface or change its genus.
    LinkCondition,
    /// The edge's triangles are the last of their component.
    LastTriangles,
    /// A remaining triangle's normal would turn by more than
    /// [`SimplifyOptions::max_normal_change_degrees`].
    Flip,
    /// A remaining triangle would become a sliver (zero area, or below
    /// [`SimplifyOptions::min_quality`]).
    Quality,
    /// A wedge (attribute corner) of the removed vertex has no partner across the edge, or
    /// would go to two.
    WedgePairing,
    /// A crossing collapse ([`Seams::Permissive`]) would fold a UV chart: a triangle's
    /// texture-space orientation would flip.
    UvFold,
}

impl Blocker {
    /// Every blocker, in the order of [`Refusals::counts`].
    pub const ALL: [Blocker; 13] = [
        Blocker::ErrorBound,
        Blocker::Overshoot,
        Blocker::Seam,
        Blocker::Border,
        Blocker::Locked,
        Blocker::SeamJunction,
        Blocker::NonManifold,
        Blocker::LinkCondition,
        Blocker::LastTriangles,
        Blocker::Flip,
        Blocker::Quality,
        Blocker::WedgePairing,
        Blocker::UvFold,
    ];

    /// A short snake-case name, as `--json` prints it.
    pub fn name(self) -> &'static str {
        match self {
            Blocker::ErrorBound => "error_bound",
            Blocker::Overshoot => "overshoot",
            Blocker::Seam => "seam",
            Blocker::Border => "border",
            Blocker::Locked => "locked",
            Blocker::SeamJunction => "seam_junction",
            Blocker::NonManifold => "non_manifold",
            Blocker::LinkCondition => "link_condition",
            Blocker::LastTriangles => "last_triangles",
            Blocker::Flip => "flip",
            Blocker::Quality => "quality",
            Blocker::WedgePairing => "wedge_pairing",
            Blocker::UvFold => "uv_fold",
        }
    }
}

/// How many collapses each [`Blocker`] refused.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Refusals([usize; Blocker::ALL.len()]);

impl Refusals {
    /// The count of `blocker`.
    pub fn get(&self, blocker: Blocker) -> usize {
        self.0[blocker as usize]
    }

    /// Adds one to `blocker`'s count.
    pub fn add(&mut self, blocker: Blocker) {
        self.0[blocker as usize] += 1;
    }

    /// Every blocker with its count, in the order of [`Blocker::ALL`].
    pub fn counts(&self) -> impl Iterator<Item = (Blocker, usize)> + '_ {
        Blocker::ALL.into_iter().map(|b| (b, self.get(b)))
    }

    /// The blocker with the largest count (the first of them on ties), if any count is
    /// non-zero.
    pub fn dominant(&self) -> Option<Blocker> {
        self.counts()
            .filter(|c| c.1 > 0)
            .fold(None, |best: Option<(Blocker, usize)>, c| match best {
                Some(b) if b.1 >= c.1 => Some(b),
                _ => Some(c),
            })
            .map(|b| b.0)
    }

    /// The non-zero counts by [`Blocker::name`], in the order of [`Blocker::ALL`].
    pub fn named(&self) -> Vec<(&'static str, usize)> {
        self.counts()
            .filter(|c| c.1 > 0)
            .map(|(b, n)| (b.name(), n))
            .collect()
    }

    /// The sum of all counts.
    pub fn total(&self) -> usize {
        self.0.iter().sum()
    }
}

/// What a run did.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct SimplifyReport {
    /// Triangles in the input (degenerate ones included).
    pub input_triangles: usize,
    /// The target the run aimed at.
    pub target_triangles: usize,
    /// Triangles in the output.
    pub triangles: usize,
    /// Collapses performed.
    pub collapses: usize,
    /// The largest collapse error, as a fraction of the bounding-box diagonal (see
    /// [`SimplifyOptions::max_error`]).
    pub max_error: f64,
    /// Why it stopped.
    pub stop: StopReason,
    /// The collapses the engine tried and the validity checks refused, by reason, over the
    /// whole run (a refused edge is tried again when a neighbour changes, so one edge can count
    /// several times). Only what the engine tried: edges the kind rules forbid are never tried
    /// (see [`SimplifyReport::blocked`]).
    pub refused: Refusals,
    /// When the target was not reached: every edge left in the output, by the first rule or
    /// check that forbids its collapse now (kind rules first, then the checks in the order of
    /// [`Blocker::ALL`]). This is why the target was missed. All zero when it was reached.
    pub blocked: Refusals,
    /// The triangle count from which collapses could cross seams: the input's under
    /// [`Seams::Permissive`], where strict seams ran out under [`Seams::Auto`] (levels above it
    /// are strict), `None` when every collapse kept the seams.
    pub permissive_from: Option<usize>,
    /// Input triangles turned over for the simplification so that their component is wound
    /// consistently (each is written back with its input winding).
    pub reoriented: usize,
    /// Input triangles that are the back side of another over the same three positions (the
    /// opposite winding): the two are simplified as one surface and both written back.
    pub double_sided: usize,
    /// Input triangles that duplicate another over the same three positions with the same
    /// winding: simplified with it and written back with it.
    pub duplicates: usize,
    /// The stages of the escalation ladder the run used, in order, each with the triangle
    /// count from which it applied ([`SimplifyOptions::ladder`]); empty when the strict rules
    /// reached the target. Permissive seams from the start ([`Seams::Permissive`]) are not a
    /// stage (see [`SimplifyReport::permissive_from`]).
    pub relaxed: Vec<Relaxation>,
    /// The components [`Stage::Prune`] removed.
    pub pruned: Pruned,
    /// The bubbles [`Stage::Bubbles`] removed.
    pub bubbles: Bubbles,
    /// Holes of three edges closed ([`Stage::Holes`], [`Stage::Border`]).
    pub closed_holes: usize,
    /// When the target was not reached: the fewest triangles a mesh of the output's
    /// topology can have ([`Mesh::triangle_floor`]). A target below it cannot be reached
    /// without removing a component, closing a hole or removing a handle; a target above it
    /// was missed for the reasons in [`SimplifyReport::blocked`]. `None` when reached.
    pub topology_floor: Option<curvlod_mesh::TriangleFloor>,
    /// Interior edges swapped to let collapses through ([`Stage::Swap`]).
    pub swaps: usize,
    /// Handles cut ([`Stage::Handles`]): the genus the output lost (pieces cut off and
    /// pruned are counted in [`SimplifyReport::pruned`]).
    pub handles: usize,
}

/// The output of [`simplify`].
#[derive(Clone, Debug, PartialEq)]
pub struct Simplified {
    /// The simplified mesh.
    pub mesh: Mesh,
    /// What the run did.
    pub report: SimplifyReport,
    /// Every collapse in order, for replaying coarser or intermediate levels.
    pub record: CollapseRecord,
}

/// What is wrong with the options given to [`simplify`].
#[derive(Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum DecimateError {
    /// A numeric option is out of its range.
    #[error("option {name} = {value} is out of range: {expected}")]
    OutOfRange {
        /// The option.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it should be.
        expected: &'static str,
    },
    /// The guidance's importance does not hold one value per position.
    #[error("curvature weight {lambda} needs one importance value per position ({positions}), got {len}")]
    ImportanceLength {
        /// The curvature weight.
        lambda: f32,
        /// Importance values given.
        len: usize,
        /// Positions in the mesh.
        positions: usize,
    },
    /// An importance value is negative or not finite.
    #[error("importance of position {index} is {value}; it must be finite and >= 0")]
    BadImportance {
        /// The position.
        index: usize,
        /// Its value.
        value: f32,
    },
    /// A locked vertex does not exist.
    #[error("locked vertex {index} is out of range ({positions} positions)")]
    LockedOutOfRange {
        /// The index given.
        index: u32,
        /// Positions in the mesh.
        positions: usize,
    },
    /// The output could not be assembled (a bug: the simplifier broke a mesh invariant).
    #[error("simplified mesh is invalid: {0}")]
    Mesh(#[from] MeshError),
}

/// Simplifies `mesh` by quadric-error edge collapses until `options.target` (or the error bound)
/// is reached. Never panics on dirty input: what cannot be collapsed safely stays.
pub fn simplify(mesh: &Mesh, options: &SimplifyOptions) -> Result<Simplified, DecimateError> {
    simplify_with_progress(mesh, options, &|_| {})
}

/// [`simplify`], calling `progress` now and then (every few thousand collapses): stage
/// `"simplify"`, the triangles removed so far (`done`) of those the target asks to remove
/// (`total`).
pub fn simplify_with_progress(
    mesh: &Mesh,
    options: &SimplifyOptions,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Simplified, DecimateError> {
    check_options(mesh, options)?;
    engine::run(mesh, options, progress)
}

/// The target count for `target` on a mesh of `triangles` triangles.
pub fn target_triangles(target: Target, triangles: usize) -> usize {
    match target {
        Target::Ratio(r) => ((r.clamp(0.0, 1.0) as f64) * triangles as f64).round() as usize,
        Target::Triangles(n) => n,
    }
}

fn check_options(mesh: &Mesh, o: &SimplifyOptions) -> Result<(), DecimateError> {
    let range = |name, value: f32, ok: bool, expected| {
        if ok {
            Ok(())
        } else {
            Err(DecimateError::OutOfRange {
                name,
                value: value as f64,
                expected,
            })
        }
    };
    if let Target::Ratio(r) = o.target {
        range("ratio", r, (0.0..=1.0).contains(&r), "0 <= ratio <= 1")?;
    }
    if let Some(e) = o.max_error {
        range("max_error", e, e >= 0.0, "a finite number >= 0")?;
    }
    let b = o.boundary_weight;
    range(
        "boundary_weight",
        b,
        b >= 0.0 && b.is_finite(),
        "finite, >= 0",
    )?;
    let a = o.max_normal_change_degrees;
    range(
        "max_normal_change_degrees",
        a,
        (0.0..=180.0).contains(&a),
        "0..=180",
    )?;
    let q = o.min_quality;
    range("min_quality", q, (0.0..=1.0).contains(&q), "0..=1")?;
    let none = Vec::new();
    let (l, importance) = o
        .guidance
        .as_ref()
        .map_or((0.0, &none), |g| (g.weight, &g.importance));
    range(
        "curvature_weight",
        l,
        l >= 0.0 && l.is_finite(),
        "finite, >= 0",
    )?;
    let w = o.attribute_weights;
    for (name, v) in [
        ("normal weight", w.normal),
        ("uv weight", w.uv),
        ("color weight", w.color),
    ] {
        range(name, v, v >= 0.0 && v.is_finite(), "finite, >= 0")?;
    }
    if l > 0.0 && importance.len() != mesh.vertex_count() {
        return Err(DecimateError::ImportanceLength {
            lambda: l,
            len: importance.len(),
            positions: mesh.vertex_count(),
        });
    }
    if let Some((index, &value)) = importance
        .iter()
        .enumerate()
        .find(|(_, v)| !(v.is_finite() && **v >= 0.0))
    {
        return Err(DecimateError::BadImportance { index, value });
    }
    if let Some(&index) = o
        .locked_vertices
        .iter()
        .find(|&&v| v as usize >= mesh.vertex_count())
    {
        return Err(DecimateError::LockedOutOfRange {
            index,
            positions: mesh.vertex_count(),
        });
    }
    Ok(())
}
