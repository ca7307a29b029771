"""curvlod.simplify and curvlod.replay: the CLI's results bit for bit, every dtype and layout,
bad input raising, and the GIL released while it computes."""

import json
import os
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import curvlod
from conftest import IN_CI, shared_meshes, sphere


def cli_simplify(cli, path, out, *flags):
    cli("simplify", path, "-o", out, "--quiet", *flags)
    points, triangles, _ = curvlod.read(out)
    return points, triangles


def assert_same(a, b):
    (pa, ta), (pb, tb) = a[:2], b[:2]
    assert pa.dtype == pb.dtype and ta.dtype == tb.dtype
    assert pa.shape == pb.shape and ta.shape == tb.shape
    assert np.array_equal(pa, pb), "positions differ"
    assert np.array_equal(ta, tb), "triangles differ"


@pytest.mark.parametrize(
    "python, flags",
    [
        (dict(target_count=2000), ["--triangles", "2000"]),
        (dict(target_reduction=0.75), ["--triangles", str(int(0.25 * 20480))]),
        (dict(target_count=1000, curvature_weight=4.0), ["--triangles", "1000", "--curvature-weight", "4"]),
        (
            dict(target_count=500, radii=(0.03, 0.08), curvature_weight=2.0, lock_border=True),
            ["--triangles", "500", "--radius", "0.03,0.08", "--curvature-weight", "2", "--lock-border"],
        ),
        (dict(max_error=0.002), ["--max-error", "0.002"]),
    ],
)
def test_results_equal_the_cli_bit_for_bit(blob, cli, tmp_path, python, flags):
    points, triangles, path = blob
    expected = cli_simplify(cli, path, tmp_path / "cli.ply", *flags)
    got = curvlod.simplify(points, triangles, **python)
    assert got[0].dtype == np.float64 and got[1].dtype == np.int32  # as fast_simplification
    assert_same(got, expected)
    assert len(got[1]) < len(triangles)


def test_a_real_scan_equals_the_cli_bit_for_bit(cli, tmp_path):
    meshes = shared_meshes()
    if meshes is None:
        pytest.skip("../shared/meshes is absent")
    points, triangles, _ = curvlod.read(meshes / "draco/testdata/bun_zipper.ply")
    path = tmp_path / "bunny.ply"
    curvlod.write(path, points, triangles)
    expected = cli_simplify(cli, path, tmp_path / "cli.ply", "--triangles", "6945")
    assert_same(curvlod.simplify(points, triangles, target_count=6945), expected)


def test_every_dtype_and_layout_gives_the_same_result(blob):
    points, triangles, _ = blob
    reference = curvlod.simplify(points, triangles, target_count=3000)
    wide = np.zeros((len(points), 6))
    wide[:, ::2] = points
    strided_points = wide[:, ::2]  # a non-contiguous view
    assert not strided_points.flags["C_CONTIGUOUS"]
    reversed_triangles = np.ascontiguousarray(triangles[::-1])[::-1]  # negative strides
    assert reversed_triangles.strides[0] < 0
    variants = [
        (points.astype(np.float32), triangles.astype(np.int32)),
        (points.astype(np.float64), triangles.astype(np.int64)),
        (points.astype(np.float32), triangles.astype(np.uint32)),
        (np.asfortranarray(points), np.asfortranarray(triangles)),
        (strided_points, reversed_triangles),
        (points.tolist(), triangles.tolist()),
    ]
    for p, t in variants:
        assert_same(curvlod.simplify(p, t, target_count=3000), reference)


BAD = [
    ("NaN", lambda p, t: (np.where(np.arange(len(p))[:, None] == 7, np.nan, p), t), "position 7 is not finite"),
    ("inf", lambda p, t: (np.where(np.arange(len(p))[:, None] == 3, np.inf, p), t), "position 3 is not finite"),
    ("index too large", lambda p, t: (p, np.where(t == t.max(), len(p), t)), "refers to position"),
    ("negative index", lambda p, t: (p, np.where(t == 0, -1, t)), "refers to position -1"),
    ("points (n, 2)", lambda p, t: (p[:, :2], t), r"shape \(n, 3\)"),
    ("points 1-D", lambda p, t: (p.reshape(-1), t), r"shape \(n, 3\)"),
    ("points 3-D", lambda p, t: (p[None], t), r"shape \(n, 3\)"),
    ("triangles (n, 4)", lambda p, t: (p, np.hstack([t, t[:, :1]])), r"shape \(n, 3\)"),
    ("float triangles", lambda p, t: (p, t.astype(np.float64)), "integers"),
    ("empty points", lambda p, t: (np.zeros((0, 3)), t), "empty"),
    ("empty triangles", lambda p, t: (p, np.zeros((0, 3), dtype=np.int64)), "empty"),
    ("empty lists", lambda p, t: ([], []), "shape"),
    ("strings", lambda p, t: (np.array([["a", "b", "c"]]), t), "numbers"),
]


@pytest.mark.parametrize("name, bad, message", BAD, ids=[b[0] for b in BAD])
def test_bad_input_raises_value_error(blob, name, bad, message):
    points, triangles, _ = blob
    p, t = bad(points, triangles)
    with pytest.raises(ValueError, match=message):
        curvlod.simplify(p, t, target_count=100)


@pytest.mark.parametrize(
    "options, message",
    [
        (dict(target_reduction=1.5), "between 0 and 1"),
        (dict(target_count=-1), ">= 0"),
        (dict(target_reduction=0.5, target_count=10), "not both"),
        (dict(), "target_reduction, target_count or max_error"),
        (dict(target_count=10, curvature_weight=-1.0), "curvature_weight"),
        (dict(target_count=10, max_error=-1.0), "max_error"),
        (dict(target_count=10, engine="fastest"), "unknown engine"),
    ],
)
def test_bad_options_raise_value_error(blob, options, message):
    points, triangles, _ = blob
    with pytest.raises(ValueError, match=message):
        curvlod.simplify(points, triangles, **options)


def test_engine_greedy_is_the_default_and_passes_is_another_engine(blob):
    points, triangles, _ = blob
    default = curvlod.simplify(points, triangles, target_count=800)
    assert_same(curvlod.simplify(points, triangles, target_count=800, engine="greedy"), default)
    p, t = curvlod.simplify(points, triangles, target_count=800, engine="passes")
    assert 800 <= len(t) <= 802
    assert not (p.shape == default[0].shape and np.array_equal(p, default[0]))


def test_collapses_replay_the_run(blob):
    points, triangles, _ = blob
    p, t, collapses = curvlod.simplify(points, triangles, target_count=1000, return_collapses=True)
    pairs = np.asarray(collapses)
    assert pairs.shape == (len(collapses), 2) and pairs.dtype == np.int32
    assert len(collapses) > 0 and pairs.max() < len(points)
    assert np.all(np.diff(collapses.triangles_after) <= 0)
    assert_same(curvlod.replay(points, triangles, collapses, 1000), (p, t))
    p4, t4 = curvlod.replay(points, triangles, collapses, 4000)
    assert 4000 <= len(t4) <= 4002 and len(p4) > len(p)
    assert_same(curvlod.replay(points, triangles, collapses, len(triangles)), (points, triangles))
    with pytest.raises(ValueError, match="mesh given to simplify"):
        curvlod.replay(points[:-1], triangles[:-10], collapses, 10)


def timed_simplify(points, triangles, spans, k):
    start = time.perf_counter()
    curvlod.simplify(points, triangles, target_reduction=0.9)
    spans[k] = (start, time.perf_counter())


def test_the_gil_is_released_while_simplifying():
    """While a thread simplifies, the main thread keeps running Python code: with the GIL held,
    a long native call would stop every other Python thread until it returned."""
    points, triangles = sphere(7)  # 327 680 triangles
    spans = {}
    worker = threading.Thread(target=timed_simplify, args=(points, triangles, spans, 0))
    ticks = []
    worker.start()
    while worker.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    worker.join()
    start, end = spans[0]
    inside = [t for t in ticks if start + 0.05 < t < end - 0.05]
    assert end - start > 0.2, "the run is too short to tell"
    # At a 1 ms sleep the loop ticks hundreds of times a second; with the GIL held, zero.
    assert len(inside) >= 0.25 * (end - start - 0.1) * 1000 / 5, (len(inside), end - start)


SIDE_BY_SIDE = """
import json, threading, time
import numpy as np, curvlod
from conftest import sphere
points, triangles = sphere(7)
def run(spans, k):
    t = time.perf_counter()
    curvlod.simplify(points, triangles, target_reduction=0.9)
    spans[k] = time.perf_counter() - t
run({}, 0)  # warm up
singles, pairs = [], []
for _ in range(3):
    spans = {}
    run(spans, 0)
    singles.append(spans[0])
for _ in range(2):
    threads = [threading.Thread(target=run, args=({}, k)) for k in range(2)]
    t = time.perf_counter()
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    pairs.append(time.perf_counter() - t)
print(json.dumps({"single": min(singles), "pair": min(pairs)}))
"""


def test_two_threads_simplify_side_by_side():
    """Two threads finish two runs in clearly less time than one after the other: under 1.6x
    one run (held GIL: 2x). Each run is kept to one thread of curvlod's own
    (RAYON_NUM_THREADS=1, in a fresh interpreter), so that two runs have two cores to share."""
    if (os.cpu_count() or 1) < 2:
        pytest.skip("one core: nothing can run side by side")
    load = os.getloadavg()[0]
    if load > 0.5 and not IN_CI:
        pytest.skip(f"the machine is busy (load average {load:.1f}): timing would say nothing")
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    out = subprocess.run(
        [sys.executable, "-c", SIDE_BY_SIDE],
        capture_output=True, text=True, env=env, cwd=os.path.dirname(__file__), check=True,
    )
    t = json.loads(out.stdout)
    assert t["pair"] < 1.6 * t["single"], f"two threads took {t['pair']:.3f} s, one run {t['single']:.3f} s"
