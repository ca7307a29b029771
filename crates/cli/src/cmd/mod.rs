//! One module per subcommand. Each has an `Args` (clap) and a `run`.

pub mod batch;
pub mod compare;
pub mod curvature;
pub mod demo;
pub mod info;
pub mod lod;
pub mod simplify;
pub mod view;

/// Options every subcommand shares.
pub struct Context {
    /// No progress bars or human-readable chatter.
    pub quiet: bool,
}

/// `--engine`: which collapse engine simplifies (see `curvlod_decimate::Engine`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum EngineArg {
    /// Candidates costed in parallel and taken in passes, each collapse still exact and
    /// checked: several times faster, with nearly the greedy order's quality.
    Passes,
    /// The exact greedy order: always the cheapest collapse of the whole mesh next.
    Greedy,
}

impl EngineArg {
    /// The library's default engine.
    pub fn default_engine() -> EngineArg {
        match curvlod_decimate::Engine::default().name() {
            "passes" => EngineArg::Passes,
            _ => EngineArg::Greedy,
        }
    }
}

impl From<EngineArg> for curvlod_decimate::Engine {
    fn from(e: EngineArg) -> Self {
        match e {
            EngineArg::Passes => curvlod_decimate::Engine::Passes,
            EngineArg::Greedy => curvlod_decimate::Engine::Greedy,
        }
    }
}

/// `--seams`: how UV seams and material borders constrain the collapses.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SeamsArg {
    /// Seams stay seams; a mesh cut into many charts may stop short of its target.
    Strict,
    /// Collapses may cross seams where the attributes barely jump; UV charts do not fold.
    Permissive,
    /// Strict while it can reach the target, then the escalation ladder: permissive seams,
    /// then pruning small pieces (the report says which stage each level needed).
    Auto,
}

/// `--ladder`: one stage of the escalation ladder.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum StageArg {
    /// Collapses may cross seams.
    Seams,
    /// Small disconnected pieces are removed whole when the level's error allows.
    Prune,
    /// Closed sheets on non-manifold edges (bubbles) thinner than the level's error are removed.
    Bubbles,
    /// Holes of three edges close when they are below the level's error.
    Holes,
    /// Where the optimal position turns a face over, the edge's ends and midpoint are tried.
    Place,
    /// Border vertices on a seam may move along their border, their wedges merging.
    Rims,
    /// Interior edges are swapped, within the level's error, to let refused collapses through.
    Swap,
    /// Collapses within the level's error may turn faces by up to 90° (not only 60°).
    Turn,
    /// Handles thinner than the level's error are cut (the genus drops).
    Handles,
    /// Border vertices may leave their border; holes of three edges may close.
    Border,
}

impl From<StageArg> for curvlod_decimate::Stage {
    fn from(s: StageArg) -> Self {
        match s {
            StageArg::Seams => curvlod_decimate::Stage::Seams,
            StageArg::Prune => curvlod_decimate::Stage::Prune,
            StageArg::Bubbles => curvlod_decimate::Stage::Bubbles,
            StageArg::Holes => curvlod_decimate::Stage::Holes,
            StageArg::Place => curvlod_decimate::Stage::Place,
            StageArg::Rims => curvlod_decimate::Stage::Rims,
            StageArg::Swap => curvlod_decimate::Stage::Swap,
            StageArg::Turn => curvlod_decimate::Stage::Turn,
            StageArg::Handles => curvlod_decimate::Stage::Handles,
            StageArg::Border => curvlod_decimate::Stage::Border,
        }
    }
}

impl From<SeamsArg> for curvlod_decimate::Seams {
    fn from(s: SeamsArg) -> Self {
        match s {
            SeamsArg::Strict => curvlod_decimate::Seams::Strict,
            SeamsArg::Permissive => curvlod_decimate::Seams::Permissive,
            SeamsArg::Auto => curvlod_decimate::Seams::Auto,
        }
    }
}
