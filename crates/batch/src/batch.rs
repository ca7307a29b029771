//! Many files: which files an input list names, where each one's outputs go, running them in
//! parallel and resumably, and the summary.
//!
//! Each input file `DIR/a/b.obj` (relative to the folder or glob it was found under) gets
//! `OUT/a/b.obj.glb` and a record `OUT/a/b.obj.json`: the `curvlod lod --json` report with the
//! input's SHA-256, the options, the curvlod version and the default ladder's stages. A later
//! run skips a file whose record holds the same hash, options, version and default ladder and
//! whose outputs are there.

use std::collections::{HashMap, HashSet};
use std::ffi::OsString;
use std::io::Write as _;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use anyhow::{bail, Context as _};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::{level_path, lod_model, LodJob, LodReport};

/// The extensions of the files a folder or glob contributes (case-insensitive).
pub const MESH_EXTENSIONS: &[&str] = &["obj", "ply", "stl", "off", "gltf", "glb"];

/// The version written into every record; a record of another version is made again.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// One file of a batch and where its outputs go.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Task {
    /// The mesh file.
    pub input: PathBuf,
    /// Its LOD GLB.
    pub output: PathBuf,
    /// Its record (the report JSON).
    pub record: PathBuf,
}

/// How a file of a batch ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Its outputs were made in this run.
    Made,
    /// Its outputs were already there, made from the same bytes with the same options.
    Skipped,
    /// It failed; `message` says why.
    Failed,
}

/// One line of the summary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The input file.
    pub file: String,
    /// The LOD GLB.
    pub output: String,
    /// How it ended.
    pub status: Status,
    /// Triangles of the input.
    pub triangles: Option<usize>,
    /// Number of levels.
    pub levels: Option<usize>,
    /// Triangles per level (summed over the file's meshes), finest first.
    pub level_triangles: Vec<usize>,
    /// Measured symmetric Hausdorff distance per level (the largest over the file's meshes),
    /// relative to the bounding-box diagonal.
    pub errors: Vec<f64>,
    /// Seconds this run spent on the file (reading, hashing, building, writing; a skipped file
    /// was only hashed).
    pub seconds: f64,
    /// Why it failed.
    pub message: Option<String>,
}

/// A file's record: what [`run_one`] writes beside its GLB.
#[derive(Serialize)]
struct Record<'a> {
    curvlod_version: &'a str,
    /// `curvlod_decimate::Stage::AUTO` by name: what a job's default ladder meant when the
    /// record was made (the default grows between versions of the same number).
    auto_ladder: Vec<&'static str>,
    input_sha256: &'a str,
    options: &'a LodJob,
    triangles: usize,
    level_triangles: &'a [usize],
    errors: &'a [f64],
    report: &'a LodReport,
}

/// The part of a record a resumed run reads back.
#[derive(Deserialize)]
struct RecordHead {
    curvlod_version: String,
    /// Absent in records made before it was written: those are made again.
    #[serde(default)]
    auto_ladder: Vec<String>,
    input_sha256: String,
    options: LodJob,
    triangles: usize,
    level_triangles: Vec<usize>,
    errors: Vec<f64>,
}

/// The files `inputs` name, each with its outputs under `out_dir`, in a stable order (inputs in
/// the order given, each folder's files sorted by path). An input is a mesh file (whatever its
/// extension), a folder (searched recursively for [`MESH_EXTENSIONS`]) or a glob pattern
/// (`assets/**/*.obj`); files under `out_dir` are never inputs. Fails on an input that names
/// nothing, on no mesh file at all, and on two inputs whose outputs would be the same file.
pub fn plan(inputs: &[String], out_dir: &Path) -> anyhow::Result<Vec<Task>> {
    let out_abs = absolute(out_dir);
    let mut found: Vec<(PathBuf, PathBuf)> = Vec::new();
    for input in inputs {
        let before = found.len();
        let path = Path::new(input);
        if path.is_dir() {
            walk(path, path, &out_abs, &mut found)?;
        } else if path.is_file() {
            let name = path
                .file_name()
                .with_context(|| format!("{input} names no file"))?;
            found.push((path.to_path_buf(), PathBuf::from(name)));
        } else if input.contains(['*', '?', '[']) {
            let root = glob_root(input);
            let matches =
                glob::glob(input).with_context(|| format!("bad glob pattern {input:?}"))?;
            for m in matches {
                let m = m.with_context(|| format!("cannot search {input}"))?;
                if m.is_dir() {
                    walk(&m, &root, &out_abs, &mut found)?;
                } else if is_mesh(&m) && !absolute(&m).starts_with(&out_abs) {
                    let rel = m.strip_prefix(&root).unwrap_or(&m).to_path_buf();
                    found.push((m, rel));
                }
            }
        } else {
            bail!("cannot read {input}: no such file or folder");
        }
        if found.len() == before && !path.is_file() {
            bail!(
                "{input} holds no mesh file (looked for .{})",
                MESH_EXTENSIONS.join(", .")
            );
        }
    }
    let mut tasks = Vec::with_capacity(found.len());
    let mut seen_inputs: HashSet<PathBuf> = HashSet::new();
    let mut seen_outputs: HashMap<PathBuf, PathBuf> = HashMap::new();
    for (input, rel) in found {
        if !seen_inputs.insert(absolute(&input)) {
            continue;
        }
        let output = out_dir.join(with_suffix(&rel, ".glb"));
        if let Some(other) = seen_outputs.insert(output.clone(), input.clone()) {
            bail!(
                "{} and {} would both write {}: give them in separate batches or rename one",
                other.display(),
                input.display(),
                output.display()
            );
        }
        let record = out_dir.join(with_suffix(&rel, ".json"));
        tasks.push(Task {
            input,
            output,
            record,
        });
    }
    Ok(tasks)
}

/// Adds every mesh file under `dir` (sorted, recursively, not following links to folders),
/// named relative to `root`, except what lies under `out_abs`.
fn walk(
    dir: &Path,
    root: &Path,
    out_abs: &Path,
    found: &mut Vec<(PathBuf, PathBuf)>,
) -> anyhow::Result<()> {
    for entry in walkdir::WalkDir::new(dir).sort_by_file_name() {
        let entry = entry.with_context(|| format!("cannot search {}", dir.display()))?;
        let path = entry.path();
        if absolute(path).starts_with(out_abs) {
            continue;
        }
        if entry.file_type().is_file() && is_mesh(path) {
            let rel = path.strip_prefix(root).unwrap_or(path).to_path_buf();
            found.push((path.to_path_buf(), rel));
        }
    }
    Ok(())
}

fn is_mesh(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| MESH_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
}

/// The folder a glob pattern's matches are named relative to: its components before the first
/// one with a wildcard.
fn glob_root(pattern: &str) -> PathBuf {
    let mut root = PathBuf::new();
    for c in Path::new(pattern).components() {
        if c.as_os_str().to_string_lossy().contains(['*', '?', '[']) {
            break;
        }
        root.push(c);
    }
    root
}

/// `path` made absolute and lexically clean (no `.` or `..`), without touching the disk.
fn absolute(path: &Path) -> PathBuf {
    let joined = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut out = PathBuf::new();
    for c in joined.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            c => out.push(c),
        }
    }
    out
}

/// `a/b.obj` + `.glb` → `a/b.obj.glb` (the whole name is kept, so `b.obj` and `b.ply` differ).
fn with_suffix(rel: &Path, suffix: &str) -> PathBuf {
    let mut name: OsString = rel.as_os_str().to_owned();
    name.push(suffix);
    PathBuf::from(name)
}

/// Runs `tasks` on a pool of `jobs` threads, files largest first, each file on one thread at a
/// time (its inner parallel steps share the pool). `done(row, finished)` is called as each file
/// ends. A failing file (an error or a panic) is recorded and the others go on. The rows come
/// back in the order of `tasks`.
pub fn run(
    tasks: &[Task],
    job: &LodJob,
    jobs: usize,
    done: &(dyn Fn(&Row, usize) + Sync),
) -> anyhow::Result<Vec<Row>> {
    let jobs = jobs.max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .context("cannot start the worker threads")?;
    let mut order: Vec<usize> = (0..tasks.len()).collect();
    let size = |i: usize| std::fs::metadata(&tasks[i].input).map_or(0, |m| m.len());
    order.sort_by_key(|&i| std::cmp::Reverse(size(i)));
    let next = AtomicUsize::new(0);
    let finished = AtomicUsize::new(0);
    let rows: Mutex<Vec<Option<Row>>> = Mutex::new(vec![None; tasks.len()]);
    pool.scope(|s| {
        for _ in 0..jobs.min(tasks.len()) {
            s.spawn(|_| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(&i) = order.get(k) else { break };
                let row = run_one(&tasks[i], job);
                let n = finished.fetch_add(1, Ordering::Relaxed) + 1;
                done(&row, n);
                rows.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(row);
            });
        }
    });
    Ok(rows
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .map(|r| r.expect("every task ran"))
        .collect())
}

/// One file of a batch: skipped when its record matches, else made (GLB, then the record, each
/// written atomically). Never fails: a failure is a row with [`Status::Failed`].
pub fn run_one(task: &Task, job: &LodJob) -> Row {
    let started = Instant::now();
    let outcome =
        catch_unwind(AssertUnwindSafe(|| make_or_skip(task, job))).unwrap_or_else(|panic| {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".into());
            Err(anyhow::anyhow!(
                "internal error while processing {} (please report it): {what}",
                task.input.display()
            ))
        });
    let seconds = started.elapsed().as_secs_f64();
    let mut row = Row {
        file: task.input.display().to_string(),
        output: task.output.display().to_string(),
        status: Status::Failed,
        triangles: None,
        levels: None,
        level_triangles: Vec::new(),
        errors: Vec::new(),
        seconds,
        message: None,
    };
    match outcome {
        Ok((status, triangles, level_triangles, errors)) => {
            row.status = status;
            row.triangles = Some(triangles);
            row.levels = Some(level_triangles.len());
            row.level_triangles = level_triangles;
            row.errors = errors;
        }
        Err(e) => row.message = Some(format!("{e:#}")),
    }
    row
}

type Made = (Status, usize, Vec<usize>, Vec<f64>);

fn make_or_skip(task: &Task, job: &LodJob) -> anyhow::Result<Made> {
    crate::check_output(&task.input, &task.output)?;
    let bytes = std::fs::read(&task.input)
        .with_context(|| format!("cannot read {}", task.input.display()))?;
    let sha = hex(&Sha256::digest(&bytes));
    if let Some(head) = matching_record(task, job, &sha) {
        return Ok((
            Status::Skipped,
            head.triangles,
            head.level_triangles,
            head.errors,
        ));
    }
    let model = curvlod_io::read_bytes(&task.input, &bytes)
        .with_context(|| format!("cannot read {}", task.input.display()))?;
    drop(bytes);
    if let Some(dir) = task.output.parent() {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the folder {}", dir.display()))?;
    }
    let report = lod_model(&model, &task.input, &task.output, job, &|_| {})?;
    let (level_triangles, errors) = per_level(&report);
    let triangles = model.mesh.triangle_count();
    let record = Record {
        curvlod_version: VERSION,
        auto_ladder: auto_ladder(),
        input_sha256: &sha,
        options: job,
        triangles,
        level_triangles: &level_triangles,
        errors: &errors,
        report: &report,
    };
    let text = serde_json::to_string_pretty(&record)?;
    curvlod_io::write_atomic(&task.record, |w| writeln!(w, "{text}"))?;
    Ok((Status::Made, triangles, level_triangles, errors))
}

/// The record of `task` when it says the outputs were made from these bytes with these options
/// by this version, and the outputs are all still there.
fn matching_record(task: &Task, job: &LodJob, sha: &str) -> Option<RecordHead> {
    let text = std::fs::read_to_string(&task.record).ok()?;
    let head: RecordHead = serde_json::from_str(&text).ok()?;
    let outputs_there = task.output.is_file()
        && (!job.split
            || (0..head.level_triangles.len()).all(|k| level_path(&task.output, k).is_file()));
    (head.curvlod_version == VERSION
        && head.auto_ladder == auto_ladder()
        && head.input_sha256 == sha
        && head.options == *job
        && outputs_there)
        .then_some(head)
}

/// The default escalation ladder by stage name.
fn auto_ladder() -> Vec<&'static str> {
    curvlod_decimate::Stage::AUTO
        .iter()
        .map(|s| s.name())
        .collect()
}

/// Triangles per level (summed over meshes) and Hausdorff per level (largest over meshes);
/// a mesh with a shorter chain counts with its coarsest level.
fn per_level(report: &LodReport) -> (Vec<usize>, Vec<f64>) {
    let n = report
        .meshes
        .iter()
        .map(|m| m.levels.len())
        .max()
        .unwrap_or(0);
    let mut triangles = vec![0usize; n];
    let mut errors = vec![0f64; n];
    for m in &report.meshes {
        for k in 0..n {
            if let Some(l) = m.levels.get(k).or(m.levels.last()) {
                triangles[k] += l.triangles;
                errors[k] = errors[k].max(l.hausdorff);
            }
        }
    }
    (triangles, errors)
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The whole batch, as `summary.json` holds it.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Summary {
    /// The version that ran.
    pub curvlod_version: String,
    /// The options every file ran with.
    pub options: LodJob,
    /// Worker threads (or cluster tasks in flight, for other executors).
    pub jobs: usize,
    /// Files in the batch.
    pub files: usize,
    /// Files made in this run.
    pub made: usize,
    /// Files skipped as already made.
    pub skipped: usize,
    /// Files that failed.
    pub failed: usize,
    /// Wall-clock seconds of the whole batch.
    pub seconds: f64,
    /// One row per file, in input order.
    pub rows: Vec<Row>,
}

impl Summary {
    /// Counts `rows`.
    pub fn new(job: &LodJob, jobs: usize, seconds: f64, rows: Vec<Row>) -> Summary {
        let count = |s| rows.iter().filter(|r| r.status == s).count();
        Summary {
            curvlod_version: VERSION.into(),
            options: job.clone(),
            jobs,
            files: rows.len(),
            made: count(Status::Made),
            skipped: count(Status::Skipped),
            failed: count(Status::Failed),
            seconds,
            rows,
        }
    }

    /// Writes `summary.json` and `summary.csv` into `out_dir`, atomically. The CSV has one line
    /// per file: file, status, triangles, levels, level_triangles and errors (`;`-separated,
    /// finest level first), seconds, output, message.
    pub fn write(&self, out_dir: &Path) -> anyhow::Result<()> {
        std::fs::create_dir_all(out_dir)
            .with_context(|| format!("cannot create the folder {}", out_dir.display()))?;
        let json = serde_json::to_string_pretty(self)?;
        curvlod_io::write_atomic(out_dir.join("summary.json"), |w| writeln!(w, "{json}"))?;
        let csv = self.csv()?;
        curvlod_io::write_atomic(out_dir.join("summary.csv"), |w| w.write_all(&csv))?;
        Ok(())
    }

    fn csv(&self) -> anyhow::Result<Vec<u8>> {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record([
            "file",
            "status",
            "triangles",
            "levels",
            "level_triangles",
            "errors",
            "seconds",
            "output",
            "message",
        ])?;
        let join = |v: Vec<String>| v.join(";");
        for r in &self.rows {
            w.write_record([
                r.file.clone(),
                format!("{:?}", r.status).to_ascii_lowercase(),
                r.triangles.map(|t| t.to_string()).unwrap_or_default(),
                r.levels.map(|t| t.to_string()).unwrap_or_default(),
                join(r.level_triangles.iter().map(|t| t.to_string()).collect()),
                join(r.errors.iter().map(|e| format!("{e:.6e}")).collect()),
                format!("{:.3}", r.seconds),
                r.output.clone(),
                r.message.clone().unwrap_or_default(),
            ])?;
        }
        Ok(w.into_inner()?)
    }
}
