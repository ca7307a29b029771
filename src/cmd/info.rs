//! `curvlod info`: what a mesh file holds.

use std::path::PathBuf;

/// Report format, size, attributes and topology of a mesh file.
#[derive(clap::Args)]
pub struct Args {
    /// The mesh file (OBJ, PLY, STL, OFF, glTF, GLB).
    pub input: PathBuf,
    /// Print machine-readable JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(_ctx: &super::Context, _args: Args) -> anyhow::Result<()> {
    anyhow::bail!("info: being written")
}
