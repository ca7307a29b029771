//! Running the Python peers (peers/peers.py) at curvlod's triangle counts and reading back what
//! they made.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context as _};
use curvlod_mesh::Mesh;
use serde::Deserialize;

use crate::Simplification;

/// The exit code with which peers.py and setup.sh say that Python or a package is missing.
const MISSING: i32 = 3;

/// The methods compare runs by default (peers.py's names); meshoptimizer is left out, as it
/// is a speed anchor rather than a fidelity peer.
pub const METHODS: &str = "fast-simplification,fast-simplification-border,pymeshlab-default,\
                       pymeshlab-quality,pymeshlab-curvature";

/// How to run the peers.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct PeersOptions {
    /// peers.py. Default: peers/peers.py in the source tree this crate was built from.
    pub script: PathBuf,
    /// The Python that runs it. Default `None`: .venv-peers/bin/python beside the script's
    /// folder, created with the script's setup.sh when missing.
    pub python: Option<PathBuf>,
    /// The peers to run (peers.py's names). Default [`METHODS`].
    pub methods: Vec<String>,
    /// Where the peers' working folder (input and outputs, removed afterwards) is made.
    /// Default the system's temporary folder.
    pub work_dir: PathBuf,
}

impl Default for PeersOptions {
    fn default() -> Self {
        PeersOptions {
            script: Path::new(env!("CARGO_MANIFEST_DIR")).join("../../peers/peers.py"),
            python: None,
            methods: METHODS.split(',').map(str::to_string).collect(),
            work_dir: std::env::temp_dir(),
        }
    }
}

/// What a peers run produced.
pub(crate) struct PeersRun {
    /// One result per method and level.
    pub results: Vec<Simplification>,
    /// `versions` and per-method `settings`, for the report.
    pub info: serde_json::Value,
}

#[derive(Deserialize)]
struct PeersJson {
    versions: serde_json::Value,
    results: Vec<PeerResult>,
}

#[derive(Deserialize)]
struct PeerResult {
    method: String,
    settings: serde_json::Value,
    target_triangles: usize,
    seconds: f64,
    output: String,
}

/// Runs every peer at each level's triangle count (`levels` holds `(ratio, triangles)`).
pub(crate) fn run(
    options: &PeersOptions,
    mesh: &Mesh,
    levels: &[(f32, usize)],
    say: &dyn Fn(&str),
) -> anyhow::Result<PeersRun> {
    let script = options.script.clone();
    if !script.is_file() {
        bail!(
            "--peers: the peers script {} does not exist; point --peers-script (or \
             CURVLOD_PEERS_SCRIPT) at peers/peers.py of a curvlod checkout",
            script.display()
        );
    }
    let python = python(options, &script, say)?;
    let work = tempfile::tempdir_in(&options.work_dir).with_context(|| {
        format!(
            "cannot create a working folder in {}",
            options.work_dir.display()
        )
    })?;
    let input = work.path().join("input.ply");
    curvlod_io::write_ply(&input, mesh)?;
    let mut counts: Vec<usize> = levels.iter().map(|&(_, n)| n).collect();
    counts.sort_unstable();
    counts.dedup();
    let counts: Vec<String> = counts.iter().map(usize::to_string).collect();
    let output = Command::new(&python)
        .arg(&script)
        .arg(&input)
        .arg("--triangles")
        .arg(counts.join(","))
        .arg("--methods")
        .arg(options.methods.join(","))
        .arg("--out")
        .arg(work.path())
        .arg("--quiet")
        .output()
        .with_context(|| format!("cannot run {}", python.display()))?;
    let stderr = String::from_utf8_lossy(&output.stderr);
    match output.status.code() {
        Some(0) => {}
        Some(MISSING) => bail!(
            "--peers: Python or a peer package is missing: {}\nRun `bash {}` to install them \
             (into .venv-peers), or point --peers-python at a Python that has them",
            stderr.trim(),
            script.with_file_name("setup.sh").display()
        ),
        _ => bail!(
            "--peers: {} {} failed ({}): {}",
            python.display(),
            script.display(),
            output.status,
            stderr.trim()
        ),
    }
    let json_path = work.path().join("peers.json");
    let json = std::fs::read_to_string(&json_path)
        .with_context(|| format!("cannot read {}", json_path.display()))?;
    let parsed: PeersJson = serde_json::from_str(&json)
        .with_context(|| format!("{} is not what peers.py writes", json_path.display()))?;
    let mut results = Vec::with_capacity(parsed.results.len());
    let mut settings = serde_json::Map::new();
    for r in parsed.results {
        let path = work.path().join(&r.output);
        let model = curvlod_io::read(&path)
            .with_context(|| format!("cannot read {}'s output", r.method))?;
        let mut s = r.settings;
        // The target differs per level; the rest of the settings is the method's.
        if let Some(object) = s.as_object_mut() {
            object.remove("targetfacenum");
            object.remove("target_count");
        }
        settings.insert(r.method.clone(), s);
        // Levels that reached the same count share one peer run.
        for &(ratio, _) in levels.iter().filter(|(_, n)| *n == r.target_triangles) {
            results.push(Simplification {
                method: r.method.clone(),
                ratio,
                target_triangles: r.target_triangles,
                seconds: r.seconds,
                mesh: model.mesh.clone(),
            });
        }
    }
    Ok(PeersRun {
        results,
        info: serde_json::json!({ "versions": parsed.versions, "settings": settings }),
    })
}

/// The Python to run the peers with: `--peers-python` (or `CURVLOD_PEERS_PYTHON`), else the
/// venv beside the script's folder, created with setup.sh on first use.
fn python(options: &PeersOptions, script: &Path, say: &dyn Fn(&str)) -> anyhow::Result<PathBuf> {
    if let Some(p) = &options.python {
        return Ok(p.clone());
    }
    let peers_dir = script.parent().unwrap_or(Path::new("."));
    let root = peers_dir.parent().unwrap_or(Path::new("."));
    let python = root.join(".venv-peers/bin/python");
    if python.exists() {
        return Ok(python);
    }
    let setup = peers_dir.join("setup.sh");
    say(&format!(
        "--peers: {} is missing; installing the pinned peers with {} (pymeshlab is about \
         106 MB, once)",
        python.display(),
        setup.display()
    ));
    // setup.sh talks on stdout, which belongs to --json.
    let status = Command::new("bash")
        .arg(&setup)
        .stdout(std::io::stderr())
        .status()
        .with_context(|| format!("cannot run bash {}", setup.display()))?;
    if !status.success() || !python.exists() {
        bail!(
            "--peers: {} could not create the peers' venv ({status}); see its message above. \
             It needs Python 3.9 or newer with venv, and PyPI",
            setup.display()
        );
    }
    Ok(python)
}
