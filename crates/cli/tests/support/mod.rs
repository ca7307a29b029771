//! What the end-to-end tests share: where the repository and ../shared are, how a test that
//! cannot run here skips, and what the browser checks need. Each test binary uses part of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// A test that cannot run here skips with `why` on a user's machine; under CI (`CI=true`),
/// which has every tool and ../shared, what is missing is a failure instead.
pub fn skip(why: &str) {
    assert!(
        std::env::var("CI").as_deref() != Ok("true"),
        "CI=true, but this test cannot run: {why}"
    );
    eprintln!("{why}");
}

/// The repository root: this crate is crates/cli.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// ../shared (or `$CURVLOD_SHARED`), when it has its meshes.
pub fn shared() -> Option<PathBuf> {
    let dir = std::env::var_os("CURVLOD_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo().join("../shared"));
    dir.join("meshes").is_dir().then_some(dir)
}

/// tools/gltf-check's npm packages.
pub fn node_modules() -> PathBuf {
    repo().join("tools/gltf-check/node_modules")
}

/// What is missing for a check in headless Chromium with the npm `packages` of
/// tools/gltf-check, if anything.
pub fn missing_browser_tools(packages: &[&str]) -> Option<String> {
    if Command::new("node").arg("--version").output().is_err() {
        return Some("node is not installed".into());
    }
    for package in packages {
        if !node_modules().join(package).is_dir() {
            return Some(format!(
                "{package} is not installed (run `npm ci` in tools/gltf-check)"
            ));
        }
    }
    let chromium = std::env::var("CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".into());
    if !Path::new(&chromium).exists() {
        return Some(format!(
            "Chromium is not at {chromium} (apt-get install chromium)"
        ));
    }
    None
}
