#!/usr/bin/env python3
"""Time `curvlod curvature` against pymeshlab's curvature filters in one run.

For every mesh, each method runs --repeat times back to back and the median is kept, so that
the numbers share the machine's load of the moment:

* curvlod: `curvlod curvature MESH --radius 0.02,0.05,0.1 --json --quiet` (three scales, one
  call); the time is the `seconds` it reports for the computation (octree and all scales,
  not the file read), and the peak memory comes from `/usr/bin/time -v` (whole process);
* pymeshlab: `compute_curvature_principal_directions_per_vertex` with the methods
  "Scale Dependent Quadric Fitting" and "Principal Component Analysis" at scale 2 % (one
  scale each), timing the filter call alone on a freshly loaded mesh.

Usage (from the repo root, after `bash peers/setup.sh` and `cargo build --release`):

    .venv-peers/bin/python peers/curvature_bench.py MESH... [--repeat 5] [--binary PATH]

Prints a Markdown table; the ratios are pymeshlab time / curvlod time.
"""

import argparse
import json
import re
import statistics
import subprocess
import sys
import time

METHODS = ["Scale Dependent Quadric Fitting", "Principal Component Analysis"]
RADII = "0.02,0.05,0.1"


def curvlod_run(binary, mesh):
    """(computation seconds, peak RSS in MB) of one curvlod run."""
    proc = subprocess.run(
        ["/usr/bin/time", "-v", binary, "curvature", mesh, "--radius", RADII, "--json", "--quiet"],
        capture_output=True,
        text=True,
    )
    if proc.returncode != 0:
        sys.exit(f"curvlod failed on {mesh}: {proc.stderr.strip()}")
    report = json.loads(proc.stdout)
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", proc.stderr)
    return report["seconds"], int(rss.group(1)) / 1024 if rss else float("nan")


def pymeshlab_run(pymeshlab, mesh, method):
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(mesh)
    start = time.perf_counter()
    ms.compute_curvature_principal_directions_per_vertex(
        method=method, scale=pymeshlab.PercentageValue(2.0)
    )
    return time.perf_counter() - start


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("meshes", nargs="+")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--binary", default="target/release/curvlod")
    args = ap.parse_args()
    import pymeshlab

    print(f"| mesh | curvlod 3 scales (s) | peak MB | " + " | ".join(f"{m} 2 % (s) | ratio" for m in METHODS) + " |")
    print("|---" * (3 + 2 * len(METHODS)) + "|")
    for mesh in args.meshes:
        runs = [curvlod_run(args.binary, mesh) for _ in range(args.repeat)]
        ours = statistics.median(r[0] for r in runs)
        peak = max(r[1] for r in runs)
        cells = [f"{mesh.split('/')[-1]}", f"{ours:.3f}", f"{peak:.0f}"]
        for method in METHODS:
            theirs = statistics.median(pymeshlab_run(pymeshlab, mesh, method) for _ in range(args.repeat))
            cells += [f"{theirs:.3f}", f"{theirs / ours:.1f}x"]
        print("| " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
