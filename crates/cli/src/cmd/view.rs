//! `curvlod view`: one or two LOD chains in Babylon.js, served on 127.0.0.1.
//!
//! Each chain (an `MSFT_lod` GLB) is read with curvlod's own reader and split into its
//! levels (`Scene::lod_level`); every level is served as its own GLB, once as the file holds
//! it and once flattened with its own curvature as vertex colours (`COLOR_0`), with a JSON
//! index of triangles, measured error and coverage. The page enables one level per chain at a
//! time, as its slider says. Paths (`a` is the first chain, `b` the second):
//!
//! | path | what |
//! |---|---|
//! | `/` | the page |
//! | `/chains.json` | `[{ "id": "a", "name": FILE }, …]` |
//! | `/a/levels.json` | per level: `triangles`, `error`, `coverage` |
//! | `/a/level/K.glb` | level K as the file holds it |
//! | `/a/curvature/K.glb` | level K flattened, coloured by its curvature |
//! | `/js/babylon.js`, `/js/babylonjs.loaders.js` | with `--js-dir` only |
//!
//! Anything else is a 404. The server only reads; it never writes a file.

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};
use std::time::Duration;

use anyhow::{bail, Context as _};
use curvlod_curvature::{control_sphere, vertex_colors, ControlSphereOptions};
use curvlod_io::{Format, Mesh, Scene};
use curvlod_metrics::{Comparison, MetricsOptions};
use serde::Serialize;

/// The page, with `{{BABYLON}}` and `{{LOADERS}}` for the scripts' URLs.
const PAGE: &str = include_str!("view.html");
/// Babylon.js's published URLs, used without `--js-dir`.
const CDN_BABYLON: &str = "https://cdn.babylonjs.com/babylon.js";
const CDN_LOADERS: &str = "https://cdn.babylonjs.com/loaders/babylonjs.loaders.min.js";
/// The scripts `--js-dir` serves, each looked for in DIR and in DIR/<npm package>.
const SCRIPTS: [(&str, &str); 2] = [
    ("babylon.js", "babylonjs"),
    ("babylonjs.loaders.js", "babylonjs-loaders"),
];
/// The curvature radii of the colours (fractions of the longest bounding-box side, as `demo`).
const COLOR_RADII: [f64; 3] = [0.02, 0.05, 0.1];
/// The chains' path names.
const CHAIN_IDS: [&str; 2] = ["a", "b"];

/// Show one or two LOD chains (MSFT_lod GLBs, as `lod` and `demo` write them) in Babylon.js:
/// serves a page on 127.0.0.1, prints its URL and runs until Ctrl-C.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  curvlod view bunny.glb
  curvlod view demo/blob-plain.glb demo/blob-guided.glb --port 8080

The page shows each level's triangles, its error (symmetric Hausdorff distance to level 0,
relative to the bounding-box diagonal, measured by `view` with --samples samples) and its
MSFT_screencoverage threshold. The curvature colours are computed by `view` on each level
(the control-sphere measure at radii 0.02, 0.05, 0.1 of the longest bounding-box side, coloured as
`curvature --output x.glb`). Nothing is opened: open the URL in a browser.")]
pub struct Args {
    /// The chains to show: one GLB, or two side by side.
    #[arg(required = true, num_args = 1..=2)]
    pub files: Vec<PathBuf>,
    /// The port to listen on (0: any free port).
    #[arg(long, default_value_t = 0)]
    pub port: u16,
    /// Serve Babylon.js from this folder (babylon.js and babylonjs.loaders.js, directly or in
    /// npm's babylonjs/ and babylonjs-loaders/) instead of its published URLs.
    #[arg(long)]
    pub js_dir: Option<PathBuf>,
    /// Surface samples for measuring each level's error.
    #[arg(long, default_value_t = 20_000)]
    pub samples: usize,
}

/// One level as the page gets it.
#[derive(Serialize)]
struct LevelInfo {
    triangles: usize,
    /// Relative symmetric Hausdorff distance to level 0.
    error: f64,
    /// The file's `MSFT_screencoverage` threshold, if it has one.
    coverage: Option<f64>,
}

/// One chain: what the page is told and the GLBs it loads.
struct Chain {
    name: String,
    levels: Vec<LevelInfo>,
    glb: Vec<Vec<u8>>,
    /// Each level flattened, for its colours.
    meshes: Vec<Mesh>,
    /// Each level's coloured GLB, made when first asked for (the curvature costs more than
    /// everything else `view` does).
    colored: Vec<OnceLock<Result<Vec<u8>, String>>>,
}

impl Chain {
    /// Level `k`'s coloured GLB, made on first use.
    fn colored(&self, k: usize) -> &Result<Vec<u8>, String> {
        self.colored[k].get_or_init(|| {
            curvature_scene(&self.meshes[k])
                .map(|s| curvlod_io::glb_bytes(&s))
                .map_err(|e| format!("cannot colour level {k} of {}: {e:#}\n", self.name))
        })
    }
}

/// Everything the server answers with, made before it starts.
struct Site {
    page: String,
    chains_json: String,
    chains: Vec<Chain>,
    levels_json: Vec<String>,
    scripts: Option<[Vec<u8>; 2]>,
}

pub fn run(ctx: &super::Context, args: Args) -> anyhow::Result<()> {
    let scripts = args.js_dir.as_deref().map(read_scripts).transpose()?;
    let mut chains = Vec::new();
    for file in &args.files {
        if !ctx.quiet {
            eprintln!("preparing {}", file.display());
        }
        chains.push(chain(file, args.samples)?);
    }
    let site = Arc::new(site(chains, scripts)?);
    let listener = TcpListener::bind(("127.0.0.1", args.port))
        .with_context(|| format!("cannot listen on 127.0.0.1:{}", args.port))?;
    let port = listener.local_addr()?.port();
    println!("http://127.0.0.1:{port}/");
    std::io::stdout().flush()?;
    if !ctx.quiet {
        eprintln!("serving until Ctrl-C");
    }
    for stream in listener.incoming() {
        let Ok(stream) = stream else { continue };
        let site = Arc::clone(&site);
        std::thread::spawn(move || {
            // A client that goes away is its own business.
            let _ = answer(&site, stream);
        });
    }
    Ok(())
}

/// Reads Babylon.js's two scripts from `dir`.
fn read_scripts(dir: &Path) -> anyhow::Result<[Vec<u8>; 2]> {
    let read = |(name, package): (&str, &str)| -> anyhow::Result<Vec<u8>> {
        let candidates = [dir.join(name), dir.join(package).join(name)];
        let path = candidates.iter().find(|p| p.is_file()).with_context(|| {
            format!(
                "--js-dir {}: neither {} nor {} exists",
                dir.display(),
                candidates[0].display(),
                candidates[1].display()
            )
        })?;
        std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))
    };
    Ok([read(SCRIPTS[0])?, read(SCRIPTS[1])?])
}

/// Reads one chain and makes its levels' GLBs, errors and colours.
fn chain(file: &Path, samples: usize) -> anyhow::Result<Chain> {
    let model =
        curvlod_io::read(file).with_context(|| format!("cannot read {}", file.display()))?;
    let (Format::Gltf | Format::Glb, Some(scene)) = (model.format, model.scene.as_ref()) else {
        bail!(
            "cannot view {}: it is not a glTF file (view shows the GLBs `curvlod lod` writes)",
            file.display()
        );
    };
    let coverage = scene.lod_coverage();
    let count = scene.lod_level_count();
    let scenes: Vec<Scene> = (0..count).map(|k| scene.lod_level(k)).collect();
    let meshes = scenes
        .iter()
        .map(Scene::flatten)
        .collect::<Result<Vec<Mesh>, _>>()
        .with_context(|| format!("cannot flatten the levels of {}", file.display()))?;
    let metrics = MetricsOptions::default()
        .with_samples(samples)
        .with_edge_samples(samples);
    let mut levels = Vec::with_capacity(count);
    for (k, mesh) in meshes.iter().enumerate() {
        let error = if k == 0 {
            0.0
        } else {
            Comparison::new(&meshes[0], mesh, &metrics)
                .with_context(|| format!("cannot measure level {k} of {}", file.display()))?
                .distances()
                .symmetric_relative()
                .max
        };
        levels.push(LevelInfo {
            triangles: mesh.triangle_count(),
            error,
            coverage: coverage.as_ref().and_then(|c| c.get(k).copied()),
        });
    }
    Ok(Chain {
        name: file.file_name().map_or_else(
            || file.display().to_string(),
            |n| n.to_string_lossy().into(),
        ),
        levels,
        glb: scenes.iter().map(curvlod_io::glb_bytes).collect(),
        colored: (0..count).map(|_| OnceLock::new()).collect(),
        meshes,
    })
}

/// `mesh` with its curvature colours, as a scene of one node with a matte material.
fn curvature_scene(mesh: &Mesh) -> anyhow::Result<Scene> {
    let options = ControlSphereOptions::default();
    let field = control_sphere(mesh, &COLOR_RADII, &options)?;
    let colored = mesh.clone().with_position_colors(&vertex_colors(&field))?;
    Ok(Scene::from_mesh_matte(&colored, "curvature")?)
}

fn site(chains: Vec<Chain>, scripts: Option<[Vec<u8>; 2]>) -> anyhow::Result<Site> {
    let (babylon, loaders) = if scripts.is_some() {
        ("js/babylon.js", "js/babylonjs.loaders.js")
    } else {
        (CDN_BABYLON, CDN_LOADERS)
    };
    let index: Vec<serde_json::Value> = chains
        .iter()
        .zip(CHAIN_IDS)
        .map(|(c, id)| serde_json::json!({ "id": id, "name": c.name }))
        .collect();
    Ok(Site {
        page: PAGE
            .replace("{{BABYLON}}", babylon)
            .replace("{{LOADERS}}", loaders),
        chains_json: serde_json::to_string(&index)?,
        levels_json: chains
            .iter()
            .map(|c| serde_json::to_string(&c.levels))
            .collect::<Result<_, _>>()?,
        chains,
        scripts,
    })
}

/// What a path names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Route {
    Page,
    Chains,
    Levels(usize),
    Level { chain: usize, level: usize },
    Curvature { chain: usize, level: usize },
    Script(usize),
}

/// The route of `path` (query and fragment already removed), given each chain's level count
/// and whether scripts are served; `None` for anything else.
fn route(path: &str, levels: &[usize], scripts: bool) -> Option<Route> {
    match path {
        "/" | "/index.html" => return Some(Route::Page),
        "/chains.json" => return Some(Route::Chains),
        _ => {}
    }
    if let Some(name) = path.strip_prefix("/js/") {
        return SCRIPTS
            .iter()
            .position(|(s, _)| *s == name)
            .filter(|_| scripts)
            .map(Route::Script);
    }
    let mut parts = path.strip_prefix('/')?.split('/');
    let id = parts.next()?;
    let chain = CHAIN_IDS[..levels.len()].iter().position(|c| *c == id)?;
    let route = match (parts.next()?, parts.next()) {
        ("levels.json", None) => Route::Levels(chain),
        (kind @ ("level" | "curvature"), Some(file)) => {
            let k = file.strip_suffix(".glb")?;
            if k.is_empty() || !k.bytes().all(|b| b.is_ascii_digit()) {
                return None;
            }
            let level: usize = k.parse().ok()?;
            if level >= levels[chain] {
                return None;
            }
            if kind == "level" {
                Route::Level { chain, level }
            } else {
                Route::Curvature { chain, level }
            }
        }
        _ => return None,
    };
    parts.next().is_none().then_some(route)
}

/// Why a request is refused.
#[derive(Debug, PartialEq, Eq)]
enum Refusal {
    BadRequest,
    MethodNotAllowed,
}

/// A request's head (up to the blank line): the method (`GET` or `HEAD`) and its path without
/// query or fragment.
fn parse_request(head: &str) -> Result<(&str, &str), Refusal> {
    let line = head.lines().next().ok_or(Refusal::BadRequest)?;
    let mut words = line.split(' ');
    let (Some(method), Some(target), Some(version), None) =
        (words.next(), words.next(), words.next(), words.next())
    else {
        return Err(Refusal::BadRequest);
    };
    if !version.starts_with("HTTP/1.") || !target.starts_with('/') {
        return Err(Refusal::BadRequest);
    }
    if method != "GET" && method != "HEAD" {
        return Err(Refusal::MethodNotAllowed);
    }
    let path = target.split(['?', '#']).next().unwrap_or(target);
    Ok((method, path))
}

/// The most a request head may hold.
const MAX_HEAD: usize = 16 * 1024;

/// Reads one request from `stream` and answers it; the connection is closed after.
fn answer(site: &Site, mut stream: TcpStream) -> std::io::Result<()> {
    stream.set_read_timeout(Some(Duration::from_secs(10)))?;
    let mut head = Vec::new();
    let mut buf = [0u8; 2048];
    while !head.windows(4).any(|w| w == b"\r\n\r\n") {
        let n = stream.read(&mut buf)?;
        if n == 0 {
            return Ok(());
        }
        head.extend_from_slice(&buf[..n]);
        if head.len() > MAX_HEAD {
            return respond(
                &mut stream,
                "431 Request Header Fields Too Large",
                "text/plain",
                b"",
                false,
            );
        }
    }
    let head = String::from_utf8_lossy(&head);
    let (method, path) = match parse_request(&head) {
        Ok(r) => r,
        Err(Refusal::BadRequest) => {
            return respond(
                &mut stream,
                "400 Bad Request",
                "text/plain",
                b"bad request\n",
                true,
            )
        }
        Err(Refusal::MethodNotAllowed) => {
            return respond(
                &mut stream,
                "405 Method Not Allowed",
                "text/plain",
                b"GET only\n",
                true,
            )
        }
    };
    let levels: Vec<usize> = site.chains.iter().map(|c| c.levels.len()).collect();
    let body = method == "GET";
    let (kind, bytes): (&str, &[u8]) = match route(path, &levels, site.scripts.is_some()) {
        None => {
            return respond(
                &mut stream,
                "404 Not Found",
                "text/plain",
                b"not found\n",
                body,
            )
        }
        Some(Route::Page) => ("text/html; charset=utf-8", site.page.as_bytes()),
        Some(Route::Chains) => ("application/json", site.chains_json.as_bytes()),
        Some(Route::Levels(c)) => ("application/json", site.levels_json[c].as_bytes()),
        Some(Route::Level { chain, level }) => {
            ("model/gltf-binary", &site.chains[chain].glb[level])
        }
        Some(Route::Curvature { chain, level }) => match site.chains[chain].colored(level) {
            Ok(glb) => ("model/gltf-binary", glb),
            Err(e) => {
                return respond(
                    &mut stream,
                    "500 Internal Server Error",
                    "text/plain",
                    e.as_bytes(),
                    body,
                )
            }
        },
        Some(Route::Script(i)) => (
            "text/javascript",
            site.scripts.as_ref().map_or(&[][..], |s| &s[i][..]),
        ),
    };
    respond(&mut stream, "200 OK", kind, bytes, body)
}

fn respond(
    stream: &mut TcpStream,
    status: &str,
    kind: &str,
    bytes: &[u8],
    body: bool,
) -> std::io::Result<()> {
    write!(
        stream,
        "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\n\
         Cache-Control: no-store\r\nConnection: close\r\n\r\n",
        bytes.len()
    )?;
    if body {
        stream.write_all(bytes)?;
    }
    stream.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_parse_to_method_and_path() {
        let get = "GET /a/level/2.glb?x=1 HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
        assert_eq!(parse_request(get), Ok(("GET", "/a/level/2.glb")));
        assert_eq!(
            parse_request("HEAD /#top HTTP/1.0\r\n\r\n"),
            Ok(("HEAD", "/"))
        );
        for bad in [
            "",
            "GET\r\n\r\n",
            "GET / \r\n\r\n",
            "GET  / HTTP/1.1\r\n\r\n",
            "GET / HTTP/1.1 extra\r\n\r\n",
            "GET a HTTP/1.1\r\n\r\n",
            "GET / SPDY/3\r\n\r\n",
        ] {
            assert_eq!(parse_request(bad), Err(Refusal::BadRequest), "{bad:?}");
        }
        assert_eq!(
            parse_request("POST / HTTP/1.1\r\n\r\n"),
            Err(Refusal::MethodNotAllowed)
        );
    }

    #[test]
    fn only_the_known_paths_route() {
        let levels = [5, 3];
        let r = |p| route(p, &levels, true);
        assert_eq!(r("/"), Some(Route::Page));
        assert_eq!(r("/chains.json"), Some(Route::Chains));
        assert_eq!(r("/a/levels.json"), Some(Route::Levels(0)));
        assert_eq!(r("/b/levels.json"), Some(Route::Levels(1)));
        assert_eq!(
            r("/a/level/4.glb"),
            Some(Route::Level { chain: 0, level: 4 })
        );
        assert_eq!(
            r("/b/curvature/2.glb"),
            Some(Route::Curvature { chain: 1, level: 2 })
        );
        assert_eq!(r("/js/babylon.js"), Some(Route::Script(0)));
        assert_eq!(r("/js/babylonjs.loaders.js"), Some(Route::Script(1)));
        for unknown in [
            "/a/level/5.glb",
            "/b/level/3.glb",
            "/a/level/+1.glb",
            "/a/level/.glb",
            "/a/level/1.gltf",
            "/a/level/1.glb/x",
            "/a/levels.json/",
            "/c/levels.json",
            "/a",
            "/a/",
            "/js/other.js",
            "/js/../../etc/passwd",
            "/../Cargo.toml",
            "/a/level/99999999999999999999999.glb",
            "//",
        ] {
            assert_eq!(r(unknown), None, "{unknown}");
        }
        // One chain: no `b`; no --js-dir: no scripts.
        assert_eq!(route("/b/levels.json", &[5], true), None);
        assert_eq!(route("/js/babylon.js", &levels, false), None);
    }
}
