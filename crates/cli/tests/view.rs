//! `curvlod view`: the server over a real socket, bad input, and the page in headless
//! Chromium driven by tools/gltf-check/view.mjs (playwright-core, Babylon.js from the local npm
//! copy, Debian's Chromium). Without those tools the browser test says what is missing and
//! passes; under CI (`CI=true`) that is a failure.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

mod support;
use support::{missing_browser_tools, node_modules, repo, skip};

/// `curvlod lod builtin:blob` with `extra`; returns each level's triangles.
fn lod(output: &Path, extra: &[&str]) -> Vec<u64> {
    let out = Command::new(env!("CARGO_BIN_EXE_curvlod"))
        .args(["lod", "builtin:blob", "-o"])
        .arg(output)
        .args(["--json", "--samples", "20000", "--screen-resolution", "0"])
        .args(extra)
        .output()
        .expect("curvlod runs");
    assert!(
        out.status.success(),
        "curvlod lod failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    report["meshes"][0]["levels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["triangles"].as_u64().unwrap())
        .collect()
}

/// A running `curvlod view`, killed when dropped (also when a test fails).
struct Server {
    child: Child,
    url: String,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Starts `curvlod view FILES… extra…` and reads the URL it prints.
fn serve(files: &[&Path], extra: &[&str]) -> Server {
    let mut child = Command::new(env!("CARGO_BIN_EXE_curvlod"))
        .arg("view")
        .args(files)
        .args(extra)
        .arg("--quiet")
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("curvlod runs");
    let stdout = child.stdout.take().unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut line = String::new();
        let _ = BufReader::new(stdout).read_line(&mut line);
        let _ = tx.send(line);
    });
    let mut server = Server {
        child,
        url: String::new(),
    };
    let line = rx
        .recv_timeout(Duration::from_secs(600))
        .expect("curvlod view prints its URL");
    server.url = line.trim().to_string();
    assert!(
        server.url.starts_with("http://127.0.0.1:") && server.url.ends_with('/'),
        "not a URL on 127.0.0.1: {line:?}"
    );
    server
}

/// One raw HTTP/1.1 request; returns the status code and the body.
fn request(url: &str, request_line: &str) -> (u32, Vec<u8>) {
    let address = url
        .trim_start_matches("http://")
        .trim_end_matches('/')
        .to_string();
    let mut stream = TcpStream::connect(address).unwrap();
    write!(stream, "{request_line}\r\nHost: 127.0.0.1\r\n\r\n").unwrap();
    let mut response = Vec::new();
    stream.read_to_end(&mut response).unwrap();
    let split = response
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .expect("a response head");
    let head = String::from_utf8_lossy(&response[..split]).into_owned();
    let status = head
        .split(' ')
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    (status, response[split + 4..].to_vec())
}

#[test]
fn view_serves_the_levels_and_nothing_else() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.glb");
    let triangles = lod(&a, &["--ratios", "1,0.25,0.05"]);
    let server = serve(&[&a], &[]);
    let url = &server.url;

    let (status, page) = request(url, "GET / HTTP/1.1");
    assert_eq!(status, 200);
    let page = String::from_utf8(page).unwrap();
    assert!(
        page.contains("https://cdn.babylonjs.com/babylon.js"),
        "without --js-dir the page uses the published URLs"
    );
    let (status, levels) = request(url, "GET /a/levels.json HTTP/1.1");
    assert_eq!(status, 200);
    let levels: serde_json::Value = serde_json::from_slice(&levels).unwrap();
    let levels = levels.as_array().unwrap();
    assert_eq!(levels.len(), triangles.len());
    for (k, (level, &t)) in levels.iter().zip(&triangles).enumerate() {
        assert_eq!(level["triangles"].as_u64(), Some(t), "level {k}");
        let error = level["error"].as_f64().unwrap();
        assert!(
            if k == 0 {
                error == 0.0
            } else {
                error > 0.0 && error < 0.1
            },
            "level {k}: error {error}"
        );
        assert!(level["coverage"].as_f64().is_some(), "the file's coverage");
    }
    for k in 0..triangles.len() {
        let (status, glb) = request(url, &format!("GET /a/level/{k}.glb HTTP/1.1"));
        assert_eq!(status, 200);
        assert_eq!(&glb[..4], b"glTF", "level {k} is a GLB");
    }
    let (status, body) = request(url, "HEAD /a/level/0.glb HTTP/1.1");
    assert_eq!((status, body.len()), (200, 0), "HEAD has no body");
    for unknown in [
        "GET /a/level/3.glb HTTP/1.1",
        "GET /b/levels.json HTTP/1.1",
        "GET /js/babylon.js HTTP/1.1",
        "GET /../Cargo.toml HTTP/1.1",
        "GET /favicon.ico HTTP/1.1",
    ] {
        assert_eq!(request(url, unknown).0, 404, "{unknown}");
    }
    assert_eq!(request(url, "POST / HTTP/1.1").0, 405);
    assert_eq!(request(url, "GET nonsense").0, 400);
}

#[test]
fn view_refuses_bad_input_before_serving() {
    let dir = tempfile::tempdir().unwrap();
    let junk = dir.path().join("junk.glb");
    std::fs::write(&junk, b"not a glb at all").unwrap();
    let ply = dir.path().join("mesh.ply");
    let out = Command::new(env!("CARGO_BIN_EXE_curvlod"))
        .args(["simplify", "builtin:blob", "--ratio", "0.5", "-o"])
        .arg(&ply)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let missing = dir.path().join("missing.glb");
    for (file, says) in [
        (&missing, "missing.glb"),
        (&junk, "junk.glb"),
        (&ply, "not a glTF file"),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_curvlod"))
            .arg("view")
            .arg(file)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1), "{}", file.display());
        assert!(out.stdout.is_empty(), "no URL for bad input");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(says), "{stderr}");
    }
    let out = Command::new(env!("CARGO_BIN_EXE_curvlod"))
        .args(["view", "--js-dir"])
        .arg(dir.path())
        .arg(&ply)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("babylon.js"));
    // Three files are a usage error.
    let out = Command::new(env!("CARGO_BIN_EXE_curvlod"))
        .arg("view")
        .args([&ply, &ply, &ply])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// Pixels of `image` unlike the background (its top-left pixel).
fn foreground(image: &image::RgbaImage) -> usize {
    let background = image.get_pixel(0, 0);
    image
        .pixels()
        .filter(|p| {
            p.0.iter()
                .zip(background.0)
                .any(|(&a, b)| a.abs_diff(b) > 16)
        })
        .count()
}

/// Pixels where two images differ.
fn differing(a: &image::RgbaImage, b: &image::RgbaImage) -> usize {
    assert_eq!(a.dimensions(), b.dimensions());
    a.pixels()
        .zip(b.pixels())
        .filter(|(p, q)| p.0.iter().zip(q.0).any(|(&x, y)| x.abs_diff(y) > 16))
        .count()
}

/// Pixels with a colour (not grey): the largest channel 60 above the smallest.
fn coloured(image: &image::RgbaImage) -> usize {
    image
        .pixels()
        .filter(|p| {
            let [r, g, b, _] = p.0;
            r.max(g).max(b) - r.min(g).min(b) > 60
        })
        .count()
}

#[test]
fn the_page_shows_each_level_the_slider_asks_for() {
    if let Some(why) = missing_browser_tools(&["babylonjs", "babylonjs-loaders", "playwright-core"])
    {
        skip(&format!("skipping the viewer's browser test: {why}"));
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("plain.glb"), dir.path().join("guided.glb"));
    let plain = lod(&a, &[]);
    let guided = lod(&b, &["--curvature-weight", "4", "--ratios", "1,0.3,0.1"]);
    assert_eq!((plain.len(), guided.len()), (5, 3));
    let js = node_modules();
    let server = serve(&[&a, &b], &["--js-dir", js.to_str().unwrap()]);
    assert!(request(&server.url, "GET /js/babylon.js HTTP/1.1").0 == 200);

    let shots = dir.path().join("shots");
    std::fs::create_dir(&shots).unwrap();
    let out = Command::new("node")
        .arg(repo().join("tools/gltf-check/view.mjs"))
        .arg(&server.url)
        .arg(&shots)
        .output()
        .expect("node runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let text = format!("{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "the page failed: {text}");
    let report: serde_json::Value =
        serde_json::from_str(stdout.lines().next().unwrap_or("null")).unwrap();
    assert_eq!(report["levelCount"], 5, "{text}");
    let positions = report["positions"].as_array().unwrap();
    assert_eq!(positions.len(), 5, "{text}");
    for p in positions {
        let k = p["slider"].as_u64().unwrap() as usize;
        assert_eq!(p["shown"]["level"].as_u64(), Some(k as u64), "{p}");
        let g = k.min(guided.len() - 1);
        let chains = p["perChain"].as_array().unwrap();
        assert_eq!(chains[0]["current"].as_u64(), Some(k as u64), "{p}");
        assert_eq!(chains[1]["current"].as_u64(), Some(g as u64), "{p}");
        assert_eq!(chains[0]["triangles"].as_u64(), Some(plain[k]), "{p}");
        assert_eq!(chains[1]["triangles"].as_u64(), Some(guided[g]), "{p}");
        assert_eq!(p["triangles"].as_u64(), Some(plain[k] + guided[g]), "{p}");
    }
    // The page's tables hold the files' levels.
    for (c, expected) in [&plain, &guided].into_iter().enumerate() {
        let levels: Vec<u64> = report["chains"][c]["levels"]
            .as_array()
            .unwrap()
            .iter()
            .map(|l| l["triangles"].as_u64().unwrap())
            .collect();
        assert_eq!(&levels, expected);
    }

    let load = |name: &str| {
        image::open(shots.join(name))
            .unwrap_or_else(|e| panic!("{name}: {e}"))
            .to_rgba8()
    };
    let images: Vec<_> = (0..5).map(|k| load(&format!("level-{k}.png"))).collect();
    let area = (images[0].width() * images[0].height()) as usize;
    for (k, image) in images.iter().enumerate() {
        let shown = foreground(image);
        assert!(
            shown > area / 50,
            "level {k}'s screenshot is blank: {shown} of {area} pixels drawn"
        );
        assert_eq!(coloured(image), 0, "level {k} without colours is grey");
    }
    // The same level twice gives the same image, so the differences between levels are
    // the levels'.
    let again = differing(&images[0], &load("level-0-again.png"));
    assert_eq!(again, 0, "level 0 rendered twice differs in {again} pixels");
    for k in 1..5 {
        let d = differing(&images[k - 1], &images[k]);
        assert!(d > 0, "levels {} and {k} look the same", k - 1);
    }
    let colors = load("colors-0.png");
    assert!(
        coloured(&colors) > area / 100,
        "the curvature colours show no colour"
    );
    let c = &report["colors"];
    assert_eq!(
        c["perChain"][0]["triangles"].as_u64(),
        Some(plain[0]),
        "{c}"
    );
    assert_eq!(
        c["perChain"][1]["triangles"].as_u64(),
        Some(guided[0]),
        "{c}"
    );
    eprintln!(
        "viewer: pixels differing between consecutive levels {:?}",
        (1..5)
            .map(|k| differing(&images[k - 1], &images[k]))
            .collect::<Vec<_>>()
    );
    drop(server);
}

#[test]
fn demo_prints_the_view_command_for_its_chains() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_curvlod"))
        .args(["demo", "-o"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let command = stdout
        .lines()
        .find_map(|l| l.strip_prefix("to see both chains: curvlod view "))
        .unwrap_or_else(|| panic!("no view command in: {stdout}"));
    let files: Vec<PathBuf> = command.split(' ').map(PathBuf::from).collect();
    assert_eq!(
        files,
        [
            dir.path().join("blob-plain.glb"),
            dir.path().join("blob-guided.glb")
        ]
    );
    let server = serve(&[&files[0], &files[1]], &[]);
    assert_eq!(request(&server.url, "GET /b/levels.json HTTP/1.1").0, 200);
}
