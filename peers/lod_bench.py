#!/usr/bin/env python3
"""Cost and error bars of measuring an LOD chain (`curvlod lod --measure scaled|full`).

Part 1, cost: on each mesh given, `curvlod simplify --ratio R` (R the chain's lowest ratio)
and `curvlod lod` with the scaled and the full measure run back to back, --repeat times each,
interleaved, so that all three share the machine's load; medians of wall and user+system CPU
time, and the ratio of each `lod` to `simplify`. (`lod` runs with `--json
--screen-resolution 0`: the per-level report without the image-space metric.)

Part 2, small meshes: `lod` on a multi-mesh file (e.g. trimesh's boolean.glb, 28 meshes of
~140 triangles): seconds of measurement per level, from `--json`.

Part 3, error bars: on every mesh given, both measures of the same chain (same decimation,
bit for bit), and per level the relative difference of the scaled measure's symmetric
Hausdorff, RMS and mean distance against the full one's; the table gives each mesh's
largest |difference| over its levels.

Usage (from the repo root, after `cargo build --release`):

    python3 peers/lod_bench.py --cost MESH... --small MULTI.glb --bars MESH... [--repeat 5]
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
# Relative to the diagonal: full-measure values under this are rounding, left out of the bars.
FLOOR = 1e-6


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
    # --screen-resolution 0: the image-space metric that `--json` adds is another measure
    # (14 rendered views per level), not the distances this script is about.
    return [binary, "lod", mesh, "-o", out, "--ratios", RATIOS, "--measure", measure,
            "--json", "--screen-resolution", "0", *extra]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cost", nargs="*", default=[])
    ap.add_argument("--small")
    ap.add_argument("--bars", nargs="*", default=[])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--binary", default="target/release/curvlod")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="lod-bench-")
    glb = os.path.join(tmp, "out.glb")

    if a.cost:
        print(f"Cost, {a.repeat} interleaved runs of each command, medians (CPU = user + system):\n")
        print("| mesh | triangles | `simplify` wall | CPU | `lod --measure scaled` wall | CPU "
              "| scaled / simplify, wall | CPU | `lod --measure full` / simplify, wall | CPU |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        for mesh in a.cost:
            runs = {"simplify": [], "scaled": [], "full": []}
            tris = None
            for _ in range(a.repeat):
                runs["simplify"].append(timed([a.binary, "simplify", mesh, "-o",
                                               os.path.join(tmp, "s.ply"), "--ratio", "0.0625",
                                               "--quiet"])[:2])
                for m in ("scaled", "full"):
                    wall, cpu, out = timed(lod(a.binary, mesh, glb, m))
                    runs[m].append((wall, cpu))
                    tris = sum(x["levels"][0]["triangles"] for x in json.loads(out)["meshes"])
            med = {k: (statistics.median(w for w, _ in v), statistics.median(c for _, c in v))
                   for k, v in runs.items()}
            (sw, sc), (lw, lc), (fw, fc) = med["simplify"], med["scaled"], med["full"]
            print(f"| {os.path.basename(mesh)} | {tris} | {sw:.2f} s | {sc:.2f} s | {lw:.2f} s "
                  f"| {lc:.2f} s | {lw / sw:.2f}× | {lc / sc:.2f}× | {fw / sw:.2f}× "
                  f"| {fc / sc:.2f}× |")
        print()

    if a.small:
        means, worsts, wholes = [], [], []
        for _ in range(a.repeat):
            _, _, out = timed(lod(a.binary, a.small, glb, "scaled"))
            r = json.loads(out)
            per_level = []
            for m in r["meshes"]:
                measured = m["levels"][1:]
                if measured:
                    per_level.append((m["measure_seconds"] / len(measured),
                                      m["levels"][0]["triangles"]))
            worsts.append(max(s for s, _ in per_level))
            means.append(statistics.mean(s for s, _ in per_level))
            wholes.append(r["seconds"])
            tris = statistics.median(t for _, t in per_level)
        print(f"Small meshes: {os.path.basename(a.small)}, {len(per_level)} meshes (median "
              f"{tris:.0f} triangles), 4 measured levels each, medians of {a.repeat} runs: "
              f"measurement per level mean {statistics.median(means) * 1000:.2f} ms, worst mesh "
              f"{statistics.median(worsts) * 1000:.2f} ms; bundle seconds "
              f"{statistics.median(wholes):.2f} s.\n")

    if a.bars:
        print("Error bars, scaled against full (largest |relative difference| over the 4 "
              "measured levels, where the full value is at least 1e-6 of the diagonal; "
              "negative = scaled under full):\n")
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
                        # Below FLOOR the values are the f32 rounding of the positions (a
                        # level that keeps the input's surface): their ratio means nothing.
                        if lf[k] >= FLOOR:
                            d = ls[k] / lf[k] - 1
                            if abs(d) > abs(worst[k]):
                                worst[k] = d
            tris = sum(m["levels"][0]["triangles"] for m in res["full"])
            print(f"| {os.path.basename(mesh)} | {tris} | {worst['hausdorff'] * 100:+.1f} % | "
                  f"{worst['rms'] * 100:+.1f} % | {worst['mean'] * 100:+.1f} % | "
                  f"{secs[0]:.2f} / {secs[1]:.2f} |")


if __name__ == "__main__":
    main()
