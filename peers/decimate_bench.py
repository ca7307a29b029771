#!/usr/bin/env python3
"""Time curvlod's decimator against the peers in one run, and optionally compare quality.

For every mesh and ratio, curvlod (the `simplify_file` program of tools/harness, which times
its own `simplify` call) and each peer run back to back, each --repeat times, median kept, so
that the numbers share the machine's load of the moment. Throughput is (input triangles -
output triangles) per second of the simplification call alone.

With --hausdorff, curvlod's result and both pymeshlab results are measured against the original
with peers.py's `hausdorff` (pymeshlab's get_hausdorff_distance both ways, vertex + face + edge
samples); "H" is the larger one-sided max and "RMS" the larger one-sided RMS, both in percent
of the original's bounding-box diagonal.

Usage (from the repo root, after `bash peers/setup.sh` and building it with
`cargo build --release -p curvlod-harness --bin simplify_file`):

    .venv-peers/bin/python peers/decimate_bench.py MESH... [--ratios 0.5,0.1,0.02] [--repeat 5]
        [--hausdorff] [--geometry-only] [--engines greedy,passes] [--binary PATH] [--out DIR]

Each of curvlod's --engines runs and gets its own columns.

Prints a Markdown table.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import peers  # noqa: E402

METHODS = ["meshoptimizer", "fast-simplification", "pymeshlab-default", "pymeshlab-quality"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("meshes", nargs="+")
    ap.add_argument("--ratios", default="0.5,0.1,0.02")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--hausdorff", action="store_true")
    ap.add_argument("--geometry-only", action="store_true",
                    help="run curvlod with --no-attributes (the peers ignore normals and UVs)")
    ap.add_argument("--samples", type=int, default=200_000)
    ap.add_argument("--engines", default="greedy,passes", help="curvlod's engines, each its own columns")
    ap.add_argument("--binary", default=os.environ.get("CARGO_TARGET_DIR", "target") + "/release/simplify_file")
    ap.add_argument("--out", default=None, help="keep curvlod's results here")
    args = ap.parse_args()
    modules = peers.import_peers(METHODS)
    np = modules["numpy"]
    out_dir = args.out or tempfile.mkdtemp(prefix="decimate-bench-")
    os.makedirs(out_dir, exist_ok=True)
    rows = []
    engines = args.engines.split(",")
    for path in args.meshes:
        vertices, faces = peers.read_mesh(np, modules["pymeshlab"], path, None)
        stem = os.path.splitext(os.path.basename(path))[0]
        for ratio in [float(r) for r in args.ratios.split(",")]:
            target = round(ratio * len(faces))
            row = {"mesh": stem, "ratio": ratio, "input": len(faces), "engines": engines}
            for engine in engines:
                result = os.path.join(out_dir, f"{stem}.curvlod-{engine}.{ratio}.ply")
                ours = json.loads(subprocess.run(
                    [args.binary, path, str(ratio), result, "--repeat", str(args.repeat), "--engine", engine]
                    + (["--no-attributes"] if args.geometry_only else []),
                    check=True, capture_output=True, text=True).stdout)
                key = f"curvlod-{engine}"
                row[key] = {"seconds": ours["seconds"], "triangles": ours["triangles"],
                            "boundary": ours["boundary_edges_out"]}
                if args.hausdorff:
                    ms = modules["pymeshlab"].MeshSet()
                    ms.load_new_mesh(result)
                    m = ms.current_mesh()
                    row[key]["quality"] = quality(modules, vertices, faces, m.vertex_matrix(), m.face_matrix(), args.samples)
            for method in METHODS:
                runs = [peers.run_method(modules, method, vertices, faces, target, None) for _ in range(args.repeat)]
                _, _, v, f = runs[-1]
                row[method] = {"seconds": statistics.median(r[1] for r in runs), "triangles": len(f)}
                if args.hausdorff and method.startswith("pymeshlab"):
                    row[method]["quality"] = quality(modules, vertices, faces, v, f, args.samples)
            rows.append(row)
            print(json.dumps(row), file=sys.stderr)
    print(table(rows, args.hausdorff))


def quality(modules, vertices, faces, rv, rf, samples):
    h = peers.hausdorff(modules, vertices, faces, rv, rf, samples)
    d = h["diagonal"]
    a, b = h["original_to_result"], h["result_to_original"]
    return {"H": 100 * max(a["max"], b["max"]) / d, "RMS": 100 * max(a["rms"], b["rms"]) / d}


def table(rows, with_quality):
    engines = rows[0]["engines"] if rows else []
    ours = [f"curvlod-{e}" for e in engines]
    head = ["mesh", "ratio", "triangles in"]
    for o in ours:
        head += [f"{o} s", f"{o} M/s"]
    head += ["meshopt M/s", "fast-simpl M/s", "pymeshlab-q M/s"]
    for o in ours:
        head += [f"{o} vs fast-simpl", f"{o} vs meshopt"]
    if with_quality:
        head += [f"{m} H / RMS %" for m in ours + ["pymeshlab-default", "pymeshlab-quality"]]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        def mps(m):
            return (r["input"] - r[m]["triangles"]) / r[m]["seconds"] / 1e6
        cells = [r["mesh"], f"{r['ratio']}", f"{r['input']}"]
        for o in ours:
            cells += [f"{r[o]['seconds']:.3f}", f"{mps(o):.2f}"]
        cells += [f"{mps('meshoptimizer'):.2f}", f"{mps('fast-simplification'):.2f}", f"{mps('pymeshlab-quality'):.3f}"]
        for o in ours:
            cells += [f"{mps(o) / mps('fast-simplification'):.2f}x", f"{mps(o) / mps('meshoptimizer'):.2f}x"]
        if with_quality:
            for m in ours + ["pymeshlab-default", "pymeshlab-quality"]:
                q = r[m]["quality"]
                mark = ""
                if m in ours and not (holds(r, m, "H") and holds(r, m, "RMS")):
                    mark = " ✗"
                tri = f" ({r[m]['triangles']} tri)" if r[m]["triangles"] > round(r["ratio"] * r["input"]) + 1 else ""
                cells.append(f"{q['H']:.3f} / {q['RMS']:.4f}{mark}{tri}")
        lines.append("| " + " | ".join(cells) + " |")
    if with_quality and rows:
        lines.append("")
        for o in ours:
            both = sum(holds(r, o, "H") and holds(r, o, "RMS") for r in rows)
            lines.append(f"{o} no worse than the better pymeshlab setting: H in {sum(holds(r, o, 'H') for r in rows)} of "
                         f"{len(rows)}, RMS in {sum(holds(r, o, 'RMS') for r in rows)} of {len(rows)}, both in {both} of "
                         f"{len(rows)} ({100 * both / len(rows):.0f} %)  ")
        if len(ours) == 2:
            import statistics as st
            for key in ("H", "RMS"):
                a = st.median(r[ours[0]]["quality"][key] for r in rows)
                b = st.median(r[ours[1]]["quality"][key] for r in rows)
                per = st.median(r[ours[1]]["quality"][key] / r[ours[0]]["quality"][key] for r in rows)
                lines.append(f"median {key}: {ours[0]} {a:.4f} %, {ours[1]} {b:.4f} % ({100 * (b / a - 1):+.1f} %); "
                             f"median per-case ratio {ours[1]}/{ours[0]} {per:.3f}  ")
    return "\n".join(lines)


def holds(r, method, key):
    """Issue 4's quality goal: no worse than the better pymeshlab setting."""
    best = min(r[m]["quality"][key] for m in ("pymeshlab-default", "pymeshlab-quality"))
    return r[method]["quality"][key] <= best


if __name__ == "__main__":
    main()
