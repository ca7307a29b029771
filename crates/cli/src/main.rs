//! The `curvlod` command line: argument parsing, progress and output around the library crates.
//! Each subcommand lives in `src/cmd/<name>.rs` and only glues crates together.
#![warn(missing_docs)]

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cmd;
mod importance;
mod input;

/// Curvature-guided mesh simplification and LOD chains.
#[derive(Parser)]
#[command(name = "curvlod", version, about, long_about = None)]
struct Cli {
    /// Print nothing but errors (and `--json` output).
    #[arg(long, short, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    Info(cmd::info::Args),
    Curvature(cmd::curvature::Args),
    Simplify(cmd::simplify::Args),
    Compare(cmd::compare::Args),
    Lod(cmd::lod::Args),
    Batch(cmd::batch::Args),
    Demo(cmd::demo::Args),
    View(cmd::view::Args),
}

fn main() -> ExitCode {
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to its default at start-up, before any thread
    // exists, has no preconditions.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let ctx = cmd::Context { quiet: cli.quiet };
    let result = match cli.command {
        Command::Info(args) => cmd::info::run(&ctx, args),
        Command::Curvature(args) => cmd::curvature::run(&ctx, args),
        Command::Simplify(args) => cmd::simplify::run(&ctx, args),
        Command::Compare(args) => cmd::compare::run(&ctx, args),
        Command::Lod(args) => cmd::lod::run(&ctx, args),
        Command::Batch(args) => cmd::batch::run(&ctx, args),
        Command::Demo(args) => cmd::demo::run(&ctx, args),
        Command::View(args) => cmd::view::run(&ctx, args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}
