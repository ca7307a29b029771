"""Benchmarks of the Python package, printed as Markdown for BENCHMARKS.md.

    python crates/python/bench/bench.py [--shared ../shared] [--repeat 7] [--skip-batch]

1. ``curvlod.simplify`` on the turbine blade (199 034 triangles) at 10 % against the Rust call
   itself (``curvlod simplify --json`` reports the seconds of ``curvlod_decimate::simplify``
   alone, reading and writing excluded) and against ``fast_simplification.simplify`` in this
   process. Medians of ``--repeat`` runs, interleaved.
2. ``curvlod batch`` over every mesh file of ../shared/meshes with ``--jobs 1`` and
   ``--jobs 2`` (fresh output folders, defaults otherwise): wall seconds and the ratio.

The machine's load average is printed before and after each part: on a shared machine it says
how far the numbers can be trusted.
"""

import argparse
import datetime
import json
import os
import pathlib
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import curvlod

REPO = pathlib.Path(__file__).resolve().parents[3]


def load() -> str:
    return "/".join(f"{x:.2f}" for x in os.getloadavg())


def cli_binary() -> pathlib.Path:
    env = os.environ.get("CURVLOD_BIN")
    binary = pathlib.Path(env) if env else REPO / "target/release/curvlod"
    if not binary.is_file():
        sys.exit(f"no {binary}: run `cargo build --release` first (or set CURVLOD_BIN)")
    return binary


def simplify_part(shared: pathlib.Path, repeat: int) -> None:
    blade = shared / "meshes/vtk-data/Data/turbineblade.ply"
    points, triangles, _ = curvlod.read(blade)
    with tempfile.TemporaryDirectory() as tmp:
        plain = pathlib.Path(tmp) / "blade.ply"
        curvlod.write(plain, points, triangles)  # positions only, as the Python call sees it
        target = int(0.1 * len(triangles))
        try:
            import fast_simplification
        except ImportError:
            fast_simplification = None
        print(f"load average before: {load()}\n")
        rust, python, passes, fast = [], [], [], []
        for _ in range(repeat):
            out = subprocess.run(
                [str(cli_binary()), "simplify", str(plain), "-o", str(pathlib.Path(tmp) / "o.ply"),
                 "--triangles", str(target), "--json"],
                capture_output=True, text=True, check=True,
            )
            rust.append(json.loads(out.stdout)["simplify_seconds"])
            t = time.perf_counter()
            p, f = curvlod.simplify(points, triangles, target_reduction=0.9)
            python.append(time.perf_counter() - t)
            t = time.perf_counter()
            pp, pf = curvlod.simplify(points, triangles, target_reduction=0.9, engine="passes")
            passes.append(time.perf_counter() - t)
            if fast_simplification is not None:
                t = time.perf_counter()
                fp, ff = fast_simplification.simplify(points, triangles, target_reduction=0.9)
                fast.append(time.perf_counter() - t)
        print(f"load average after: {load()}\n")
    r, py = statistics.median(rust), statistics.median(python)
    print(f"turbine blade, {len(triangles)} -> {len(f)} triangles (target_reduction=0.9), "
          f"median of {repeat}:\n")
    print("| call | median s | min s | vs the Rust call |")
    print("|---|---|---|---|")
    print(f"| Rust `curvlod_decimate::simplify` (CLI `--json` simplify_seconds) | {r:.4f} | {min(rust):.4f} | 1.000 |")
    print(f"| Python `curvlod.simplify` (arrays in, arrays out) | {py:.4f} | {min(python):.4f} | {py / r:.3f} |")
    pa = statistics.median(passes)
    print(f"| Python `curvlod.simplify(engine=\"passes\")` ({len(pf)} triangles) | {pa:.4f} | {min(passes):.4f} | {pa / r:.3f} |")
    if fast:
        fs = statistics.median(fast)
        print(f"| Python `fast_simplification.simplify` ({len(ff)} triangles) | {fs:.4f} | {min(fast):.4f} | {fs / r:.3f} |")
    print()


def batch_part(shared: pathlib.Path) -> None:
    meshes = shared / "meshes"
    with tempfile.TemporaryDirectory() as tmp:
        seconds = {}
        for jobs in (1, 2):
            out = pathlib.Path(tmp) / f"jobs{jobs}"
            before = load()
            t = time.perf_counter()
            run = subprocess.run(
                [str(cli_binary()), "batch", str(meshes), "--out", str(out), "--jobs", str(jobs), "--quiet"],
                capture_output=True, text=True,
            )
            seconds[jobs] = time.perf_counter() - t
            summary = json.loads((out / "summary.json").read_text())
            print(f"`curvlod batch ../shared/meshes --out DIR --jobs {jobs}`: {summary['files']} files, "
                  f"{summary['made']} made, {summary['failed']} failed (exit {run.returncode}), "
                  f"{seconds[jobs]:.1f} s; load average {before} before, {load()} after\n")
        same = all(
            (pathlib.Path(tmp) / "jobs1" / p.relative_to(pathlib.Path(tmp) / "jobs2")).read_bytes() == p.read_bytes()
            for p in (pathlib.Path(tmp) / "jobs2").rglob("*.glb")
        )
        print(f"speed-up with 2 jobs: {seconds[1] / seconds[2]:.2f}x (goal >= 1.8x); "
              f"GLBs identical between the two runs: {same}\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shared", type=pathlib.Path, default=REPO.parent / "shared")
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--skip-batch", action="store_true")
    args = parser.parse_args()
    print(f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, "
          f"{os.cpu_count()} cores, Python {sys.version.split()[0]}, curvlod {curvlod.__version__}, "
          f"numpy {np.__version__}\n")
    simplify_part(args.shared, args.repeat)
    if not args.skip_batch:
        batch_part(args.shared)


if __name__ == "__main__":
    main()
