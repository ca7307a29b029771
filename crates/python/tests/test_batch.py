"""curvlod.batch: the local executor runs what `curvlod batch` runs, and the Ray executor (one
task per file on a local two-worker Ray cluster) writes the same files."""

import json
import os
import pathlib

import pytest

import curvlod
from conftest import missing, shared_meshes

OPTIONS = dict(ratios=[1, 0.5, 0.2], samples=3000, curvature_weight=1.5)
FLAGS = ["--ratios", "1,0.5,0.2", "--samples", "3000", "--curvature-weight", "1.5"]


@pytest.fixture(scope="module")
def library(tmp_path_factory, cli):
    """Built-in shapes in nested folders, a broken file, and (when ../shared is there) a few
    real assets of several formats."""
    root = tmp_path_factory.mktemp("library")
    (root / "props/round").mkdir(parents=True)
    for shape, rel in [
        ("builtin:torus", "props/round/torus.ply"),
        ("builtin:cube", "props/cube.obj"),
        ("builtin:cylinder", "cylinder.glb"),
        ("builtin:blob", "blob.ply"),
    ]:
        cli("simplify", shape, "-o", root / rel, "--ratio", "0.5", "--quiet")
    (root / "props/broken.off").write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n")
    meshes = shared_meshes()
    if meshes is not None:
        (root / "shared").mkdir()
        for rel in ["common3d/data/spot.obj", "trimesh/models/Duck.glb", "geometry-central/test/assets/bob_small.ply"]:
            src = meshes / rel
            if src.is_file():
                (root / "shared" / src.name).write_bytes(src.read_bytes())
    return root


def outputs(out: pathlib.Path):
    """Every GLB under ``out`` by relative path, with its bytes."""
    return {p.relative_to(out).as_posix(): p.read_bytes() for p in sorted(out.rglob("*.glb"))}


def statuses(summary):
    return sorted((pathlib.Path(r["file"]).name, r["status"]) for r in summary["rows"])


def test_local_batch_is_the_cli_batch(library, cli, tmp_path):
    out_cli, out_py = tmp_path / "cli", tmp_path / "py"
    run = cli("batch", library, "--out", out_cli, "--jobs", "2", "--quiet", *FLAGS, check=False)
    assert run.returncode == 1 and "1 of" in run.stderr, run.stderr
    summary = curvlod.batch(library, out_py, jobs=2, **OPTIONS)
    assert summary["failed"] == 1 and summary["made"] == summary["files"] - 1
    assert outputs(out_py) == outputs(out_cli)
    cli_summary = json.loads((out_cli / "summary.json").read_text())
    assert statuses(summary) == statuses(cli_summary)
    assert json.loads((out_py / "summary.json").read_text())["rows"] == summary["rows"]
    broken = next(r for r in summary["rows"] if r["status"] == "failed")
    assert "broken.off" in broken["message"]
    # Resumed: nothing is made again.
    again = curvlod.batch(library, out_py, jobs=1, **OPTIONS)
    assert again["skipped"] == summary["made"] and again["made"] == 0


def test_ray_batch_writes_what_the_local_batch_writes(library, tmp_path):
    os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
    try:
        import ray
    except ImportError:
        missing("ray is not installed (pip install 'ray>=2.9')")
    out_local, out_ray = tmp_path / "local", tmp_path / "ray"
    local = curvlod.batch(library, out_local, jobs=2, **OPTIONS)
    # A local head on loopback with two worker CPUs, no dashboard.
    ray.init(
        address="local",
        num_cpus=2,
        include_dashboard=False,
        _node_ip_address="127.0.0.1",
        log_to_driver=False,
    )
    try:
        assert ray.cluster_resources().get("CPU") == 2
        summary = curvlod.batch([library], out_ray, executor="ray", **OPTIONS)
        resumed = curvlod.batch([library], out_ray, executor="ray", jobs=1, **OPTIONS)
    finally:
        ray.shutdown()
    assert outputs(out_ray) == outputs(out_local)
    assert len(outputs(out_ray)) == local["made"] >= 4
    assert statuses(summary) == statuses(local)
    assert summary["jobs"] == 2
    assert resumed["skipped"] == local["made"] and resumed["failed"] == 1
    strip = lambda rows: [{k: v for k, v in r.items() if k not in ("seconds", "output")} for r in rows]
    assert strip(summary["rows"]) == strip(local["rows"])
    csv = (out_ray / "summary.csv").read_text().splitlines()
    assert len(csv) == 1 + local["files"]


def test_batch_arguments_are_checked(library, tmp_path):
    with pytest.raises(ValueError, match="unknown executor"):
        curvlod.batch(library, tmp_path / "o", executor="spark")
    with pytest.raises(ValueError, match="jobs must be >= 1"):
        curvlod.batch(library, tmp_path / "o", jobs=0)
    with pytest.raises(ValueError, match="no such file or folder"):
        curvlod.batch(tmp_path / "nothing", tmp_path / "o")
    with pytest.raises(TypeError, match="unknown LOD option"):
        curvlod.batch(library, tmp_path / "o", ratio=0.5)
