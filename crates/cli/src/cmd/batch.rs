//! `curvlod batch`: the `lod` command over every mesh file of an asset library, in parallel,
//! resumable, with one summary.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::bail;
use clap::ArgGroup;
use curvlod_batch::{plan, run as run_batch, Status, Summary};
use indicatif::{ProgressBar, ProgressStyle};

use super::lod::LodFlags;

/// Build LOD chains for every mesh file under the inputs, in parallel; resumable.
#[derive(clap::Args)]
#[command(
    group(ArgGroup::new("levels").args(["ratios", "max_errors"])),
    after_help = "Examples:
  curvlod batch assets/ --out lods/
  curvlod batch 'library/**/*.glb' hero.obj --out lods/ --jobs 2 --ratios 1,0.3,0.1
  curvlod batch scans/ --out lods/ --curvature-weight 4 --json

Each input file DIR/a/b.obj (named relative to the folder or glob it was found under) gets
OUT/a/b.obj.glb (what `curvlod lod` writes) and OUT/a/b.obj.json (its report, with the input's
SHA-256, the options and the curvlod version). Run again, a file whose record matches its
bytes and the options is skipped. OUT/summary.csv and OUT/summary.json list every file with
its triangles, levels, errors, seconds and status. A failing file is recorded and the others
go on; the exit status is 1 when any file failed.

--jobs N runs N files at a time on N threads; each file's own parallel steps (curvature,
measuring) share those N threads, so the batch never uses more than N cores. Outputs are the
same bit for bit at any --jobs."
)]
pub struct Args {
    /// Mesh files, folders (searched recursively for .obj .ply .stl .off .gltf .glb) and glob
    /// patterns (quoted, so that curvlod expands them: 'assets/**/*.obj').
    #[arg(required = true)]
    pub inputs: Vec<String>,
    /// The folder to write the GLBs, their reports and the summary into.
    #[arg(long)]
    pub out: PathBuf,
    /// Files processed at a time (threads). Default: the number of cores.
    #[arg(long, short, value_parser = clap::value_parser!(u32).range(1..))]
    pub jobs: Option<u32>,
    #[command(flatten)]
    pub lod: LodFlags,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(ctx: &super::Context, args: Args) -> anyhow::Result<()> {
    args.lod.check()?;
    let tasks = plan(&args.inputs, &args.out)?;
    let job = args.lod.job();
    let jobs = args.jobs.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        |j| j as usize,
    );
    let bar = if ctx.quiet || args.json {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(tasks.len() as u64).with_style(
            ProgressStyle::with_template(
                "{bar:40} {pos}/{len} files, {elapsed} (eta {eta}) {wide_msg}",
            )
            .expect("a valid template"),
        )
    };
    let started = Instant::now();
    let rows = run_batch(&tasks, &job, jobs, &|row, finished| {
        bar.set_position(finished as u64);
        bar.set_message(row.file.clone());
        if row.status == Status::Failed && !ctx.quiet && !args.json {
            bar.suspend(|| {
                eprintln!(
                    "failed: {}",
                    row.message.as_deref().unwrap_or("(no message)")
                )
            });
        }
    })?;
    bar.finish_and_clear();
    let summary = Summary::new(&job, jobs, started.elapsed().as_secs_f64(), rows);
    summary.write(&args.out)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else if !ctx.quiet {
        println!(
            "{} files: {} made, {} skipped (already made), {} failed, {:.1} s on {} jobs; summary in {}",
            summary.files,
            summary.made,
            summary.skipped,
            summary.failed,
            summary.seconds,
            summary.jobs,
            args.out.join("summary.csv").display()
        );
    }
    if summary.failed > 0 {
        bail!(
            "{} of {} files failed (listed in {})",
            summary.failed,
            summary.files,
            args.out.join("summary.csv").display()
        );
    }
    Ok(())
}
