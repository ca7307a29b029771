//! The corpus sweep: every mesh of `../shared/meshes` (or `$CURVLOD_SHARED/meshes`) through
//! `info`, `simplify --ratio 0.1`, `lod` and `curvature` with the built binary, as a new user
//! would run them. Each run must end ok (exit 0, and every file it wrote reads back with
//! triangles) or with a clean error (exit 1, a message that names the input file), within
//! 10 s and 1 GB of resident memory.
//!
//! Ignored by default, since it needs the release binary to stay within its limits and
//! minutes of CPU: `.ci/run` runs it as
//! `cargo test --release --test sweep -- --ignored`. Without the shared meshes it skips with
//! a message, except under CI (`CI=true`), where they must be there.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The most a run may take.
const MAX_SECONDS: f64 = 10.0;
/// The most resident memory a run may use.
const MAX_RSS_BYTES: u64 = 1 << 30;
/// A run still going after this is killed (and has failed).
const KILL_AFTER: Duration = Duration::from_secs(60);

const MESH_EXTENSIONS: &[&str] = &["obj", "ply", "stl", "off", "gltf", "glb"];

fn shared_meshes() -> Option<PathBuf> {
    let dir = std::env::var_os("CURVLOD_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared"))
        .join("meshes");
    if dir.is_dir() {
        return Some(dir);
    }
    assert!(
        std::env::var("CI").as_deref() != Ok("true"),
        "CI=true, but {} is missing",
        dir.display()
    );
    eprintln!("skipping the corpus sweep: {} not found", dir.display());
    None
}

fn mesh_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            mesh_files(&p, out);
        } else if p
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| MESH_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
        {
            out.push(p);
        }
    }
}

/// The largest resident set of any waited-for child so far, in bytes.
#[cfg(unix)]
fn children_max_rss() -> u64 {
    // SAFETY: getrusage only writes the struct it is given.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut usage) };
    usage.ru_maxrss as u64 * 1024
}

#[cfg(not(unix))]
fn children_max_rss() -> u64 {
    0
}

struct Run {
    code: Option<i32>,
    stderr: String,
    seconds: f64,
    /// The children's largest resident set after this run, when this run raised it.
    rss: Option<u64>,
}

fn run(args: &[&std::ffi::OsStr]) -> Run {
    let before = children_max_rss();
    let started = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_curvlod"))
        .args(args)
        .arg("--quiet")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let mut stderr = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut stderr, &mut s).ok();
        s
    });
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > KILL_AFTER {
            child.kill().ok();
            break child.wait().unwrap();
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let seconds = started.elapsed().as_secs_f64();
    let after = children_max_rss();
    Run {
        code: status.code(),
        stderr: reader.join().unwrap(),
        seconds,
        rss: (after > before).then_some(after),
    }
}

#[test]
#[ignore = "minutes of CPU on the shared corpus; .ci/run runs it with --release"]
fn every_shared_mesh_ends_ok_or_with_a_clean_error_within_10_s_and_1_gb() {
    let Some(dir) = shared_meshes() else {
        return;
    };
    let mut files = Vec::new();
    mesh_files(&dir, &mut files);
    assert!(!files.is_empty(), "no meshes in {}", dir.display());
    let out = tempfile::tempdir().unwrap();
    let mut failures = Vec::new();
    let mut counts = [0usize; 2];
    let mut slowest = (0.0, String::new());
    let mut largest = (0u64, String::new());
    let sweep_started = Instant::now();
    for (n, file) in files.iter().enumerate() {
        let rel = file.strip_prefix(&dir).unwrap().display().to_string();
        let name = file.file_name().unwrap().to_string_lossy().into_owned();
        let glb = out.path().join(format!("{n}-simplified.glb"));
        let lod = out.path().join(format!("{n}-lod.glb"));
        let ply = out.path().join(format!("{n}-curvature.ply"));
        let f = file.as_os_str();
        let o = |p: &Path| p.as_os_str().to_owned();
        let commands: [(&str, Vec<std::ffi::OsString>, Option<&Path>); 4] = [
            ("info", vec!["info".into(), f.into()], None),
            (
                "simplify",
                vec![
                    "simplify".into(),
                    f.into(),
                    "-o".into(),
                    o(&glb),
                    "--ratio".into(),
                    "0.1".into(),
                ],
                Some(&glb),
            ),
            (
                "lod",
                vec!["lod".into(), f.into(), "-o".into(), o(&lod)],
                Some(&lod),
            ),
            (
                "curvature",
                vec![
                    "curvature".into(),
                    f.into(),
                    "--radius".into(),
                    "0.05".into(),
                    "-o".into(),
                    o(&ply),
                ],
                Some(&ply),
            ),
        ];
        for (command, args, output) in commands {
            let args: Vec<&std::ffi::OsStr> = args.iter().map(|a| a.as_os_str()).collect();
            let r = run(&args);
            let what = format!("{command} {rel}");
            if r.seconds > slowest.0 {
                slowest = (r.seconds, what.clone());
            }
            if let Some(rss) = r.rss {
                largest = (rss, what.clone());
                if rss > MAX_RSS_BYTES {
                    failures.push(format!("{what}: {} MB resident", rss >> 20));
                }
            }
            if r.seconds > MAX_SECONDS {
                failures.push(format!("{what}: took {:.1} s", r.seconds));
            }
            match r.code {
                Some(0) => {
                    counts[0] += 1;
                    if let Some(p) = output {
                        match curvlod_io::read(p) {
                            Ok(m) if m.mesh.triangle_count() > 0 => {}
                            Ok(_) => failures.push(format!("{what}: its output has no triangles")),
                            Err(e) => {
                                failures.push(format!("{what}: its output does not read back: {e}"))
                            }
                        }
                    }
                }
                Some(1) => {
                    counts[1] += 1;
                    let message = r.stderr.trim();
                    if !message.starts_with("error: ") || !message.contains(&name) {
                        failures.push(format!(
                            "{what}: exit 1 without a clean error naming the file: {message:?}"
                        ));
                    }
                    if message.contains("panicked") {
                        failures.push(format!("{what}: panicked: {message}"));
                    }
                    eprintln!("  {what}: {message}");
                }
                code => failures.push(format!(
                    "{what}: exit {code:?} (1 is the failure code): {}",
                    r.stderr.trim()
                )),
            }
        }
    }
    println!(
        "swept {} meshes in {:.0} s: {} runs ok, {} clean errors; slowest {:.2} s ({}), largest {} MB ({})",
        files.len(),
        sweep_started.elapsed().as_secs_f64(),
        counts[0],
        counts[1],
        slowest.0,
        slowest.1,
        largest.0 >> 20,
        largest.1
    );
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
