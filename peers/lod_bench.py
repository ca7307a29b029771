#!/usr/bin/env python3
"""Cost and error bars of measuring an LOD chain (`curvlod lod --measure scaled|full`).

Part 1, cost: on one mesh, `curvlod simplify --ratio R` (R the chain's lowest ratio) and
`curvlod lod` with the scaled and the full measure run back to back, --repeat times each,
interleaved, so that all three share the machine's load; medians of wall and user+system CPU
time, and the ratio of each `lod` to `simplify`.

Part 2, small meshes: `lod` on a multi-mesh file (e.g. trimesh's boolean.glb, 28 meshes of
~140 triangles): seconds of measurement per level, from `--json`.

Part 3, error bars: on every mesh given, both measures of the same chain (same decimation,
bit for bit), and per level the relative difference of the scaled measure's symmetric
Hausdorff, RMS and mean distance against the full one's; the table gives each mesh's
largest |difference| over its levels.

Usage (from the repo root, after `cargo build --release`):

    python3 peers/lod_bench.py --cost MESH --small MULTI.glb --bars MESH... [--repeat 5]
        [--binary target/release/curvlod]

Prints Markdown.
"""

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

RATIOS = "1,0.5,0.25,0.125,0.0625"


def timed(cmd):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if out.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed: {out.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, out.stdout


def lod(binary, mesh, out, measure, extra=()):
    return [binary, "lod", mesh, "-o", out, "--ratios", RATIOS, "--measure", measure,
            "--json", *extra]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cost")
    ap.add_argument("--small")
    ap.add_argument("--bars", nargs="*", default=[])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--binary", default="target/release/curvlod")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="lod-bench-")
    glb = os.path.join(tmp, "out.glb")

    if a.cost:
        runs = {"simplify": [], "scaled": [], "full": []}
        for _ in range(a.repeat):
            runs["simplify"].append(timed([a.binary, "simplify", a.cost, "-o",
                                           os.path.join(tmp, "s.ply"), "--ratio", "0.0625",
                                           "--quiet"])[:2])
            for m in ("scaled", "full"):
                runs[m].append(timed(lod(a.binary, a.cost, glb, m))[:2])
        med = {k: (statistics.median(w for w, _ in v), statistics.median(c for _, c in v))
               for k, v in runs.items()}
        print(f"Cost on {os.path.basename(a.cost)}, {a.repeat} interleaved runs, medians:\n")
        print("| command | wall | CPU | wall / simplify | CPU / simplify |")
        print("|---|---|---|---|---|")
        sw, sc = med["simplify"]
        for k, label in [("simplify", "`simplify --ratio 0.0625`"),
                         ("scaled", "`lod --measure scaled` (default)"),
                         ("full", "`lod --measure full`")]:
            w, c = med[k]
            print(f"| {label} | {w:.2f} s | {c:.2f} s | {w / sw:.2f}× | {c / sc:.2f}× |")
        print()

    if a.small:
        _, _, out = timed(lod(a.binary, a.small, glb, "scaled"))
        r = json.loads(out)
        per_level = []
        for m in r["meshes"]:
            measured = [l for l in m["levels"] if l["hausdorff"] > 0 or l["triangles"] < l["target_triangles"] or True][1:]
            if measured:
                per_level.append((m["measure_seconds"] / len(measured), m["levels"][0]["triangles"]))
        worst = max(s for s, _ in per_level)
        mean = statistics.mean(s for s, _ in per_level)
        tris = statistics.median(t for _, t in per_level)
        print(f"Small meshes: {os.path.basename(a.small)}, {len(per_level)} meshes (median "
              f"{tris:.0f} triangles), 4 measured levels each: measurement per level mean "
              f"{mean * 1000:.2f} ms, worst mesh {worst * 1000:.2f} ms; whole command "
              f"{r['seconds']:.2f} s.\n")

    if a.bars:
        print("Error bars, scaled against full (largest |relative difference| over the 4 "
              "measured levels; negative = scaled under full):\n")
        print("| mesh | triangles | Hausdorff | RMS | mean | measure s scaled / full |")
        print("|---|---|---|---|---|---|")
        for mesh in a.bars:
            res = {}
            for m in ("scaled", "full"):
                _, _, out = timed(lod(a.binary, mesh, glb, m))
                res[m] = json.loads(out)["meshes"]
            worst = {"hausdorff": 0.0, "rms": 0.0, "mean": 0.0}
            secs = [0.0, 0.0]
            for ms, mf in zip(res["scaled"], res["full"]):
                secs[0] += ms["measure_seconds"]
                secs[1] += mf["measure_seconds"]
                for ls, lf in zip(ms["levels"], mf["levels"]):
                    for k in worst:
                        if lf[k] > 0:
                            d = ls[k] / lf[k] - 1
                            if abs(d) > abs(worst[k]):
                                worst[k] = d
            tris = sum(m["levels"][0]["triangles"] for m in res["full"])
            print(f"| {os.path.basename(mesh)} | {tris} | {worst['hausdorff'] * 100:+.1f} % | "
                  f"{worst['rms'] * 100:+.1f} % | {worst['mean'] * 100:+.1f} % | "
                  f"{secs[0]:.2f} / {secs[1]:.2f} |")


if __name__ == "__main__":
    main()
