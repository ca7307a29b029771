//! One module per subcommand. Each has an `Args` (clap) and a `run`.

pub mod compare;
pub mod curvature;
pub mod demo;
pub mod info;
pub mod lod;
pub mod simplify;

/// Options every subcommand shares.
pub struct Context {
    /// No progress bars or human-readable chatter.
    pub quiet: bool,
}
