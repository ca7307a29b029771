"""Shared helpers: the CLI binary the results are compared with, meshes to work on, and the
rule for missing tools (a skip on a user's machine, a failure in CI)."""

import os
import pathlib
import subprocess

import numpy as np
import pytest

# Ray must never try to reach the internet (usage statistics), wherever it is imported.
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")

REPO = pathlib.Path(__file__).resolve().parents[3]
IN_CI = os.environ.get("CI", "").lower() == "true"


def missing(what: str):
    """Skip on a user's machine, fail in CI (where every tool must be there)."""
    if IN_CI:
        pytest.fail(f"{what} (CI=true: every test must run)")
    pytest.skip(what)


def cli_binary() -> pathlib.Path:
    env = os.environ.get("CURVLOD_BIN")
    candidates = [pathlib.Path(env)] if env else []
    candidates += [REPO / "target/release/curvlod", REPO / "target/debug/curvlod"]
    for c in candidates:
        if c.is_file():
            return c
    missing("no curvlod binary: build it with `cargo build --release` or set CURVLOD_BIN")


@pytest.fixture(scope="session")
def cli():
    binary = cli_binary()

    def run(*args, check=True):
        out = subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True)
        if check and out.returncode != 0:
            raise AssertionError(f"curvlod {' '.join(map(str, args))} failed:\n{out.stderr}")
        return out

    return run


def shared_meshes():
    root = os.environ.get("CURVLOD_SHARED")
    base = pathlib.Path(root) if root else REPO.parent / "shared"
    meshes = base / "meshes"
    return meshes if meshes.is_dir() else None


@pytest.fixture(scope="session")
def blob(tmp_path_factory, cli):
    """The CLI's built-in demo model (20 480 triangles) as positions and triangles, and the
    positions-only PLY that holds exactly them."""
    import curvlod

    d = tmp_path_factory.mktemp("blob")
    cli("simplify", "builtin:blob", "-o", d / "full.ply", "--ratio", "1", "--quiet")
    points, triangles, _ = curvlod.read(d / "full.ply")
    path = d / "blob.ply"
    curvlod.write(path, points, triangles)
    return points, triangles, path


def sphere(subdivisions: int):
    """A unit icosphere (trimesh), float64 points and int64 triangles."""
    import trimesh

    m = trimesh.creation.icosphere(subdivisions=subdivisions)
    return np.asarray(m.vertices, dtype=np.float64), np.asarray(m.faces, dtype=np.int64)
