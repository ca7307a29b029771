#!/usr/bin/env python3
"""Time curvlod's decimator against the peers in one run, and optionally compare quality.

For every mesh and ratio, curvlod (the `simplify_file` example of crates/decimate, which times
its own `simplify` call) and each peer run back to back, each --repeat times, median kept, so
that the numbers share the machine's load of the moment. Throughput is (input triangles -
output triangles) per second of the simplification call alone.

With --hausdorff, curvlod's result and both pymeshlab results are measured against the original
with peers.py's `hausdorff` (pymeshlab's get_hausdorff_distance both ways, vertex + face + edge
samples); "H" is the larger one-sided max and "RMS" the larger one-sided RMS, both in percent
of the original's bounding-box diagonal.

Usage (from the repo root, after `bash peers/setup.sh` and building the example with
`cargo build --release -p curvlod-decimate --example simplify_file`):

    .venv-peers/bin/python peers/decimate_bench.py MESH... [--ratios 0.5,0.1,0.02] [--repeat 5]
        [--hausdorff] [--geometry-only] [--binary PATH] [--out DIR]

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
    ap.add_argument("--binary", default=os.environ.get("CARGO_TARGET_DIR", "target") + "/release/examples/simplify_file")
    ap.add_argument("--out", default=None, help="keep curvlod's results here")
    args = ap.parse_args()
    modules = peers.import_peers(METHODS)
    np = modules["numpy"]
    out_dir = args.out or tempfile.mkdtemp(prefix="decimate-bench-")
    os.makedirs(out_dir, exist_ok=True)
    rows = []
    for path in args.meshes:
        vertices, faces = peers.read_mesh(np, modules["pymeshlab"], path, None)
        stem = os.path.splitext(os.path.basename(path))[0]
        for ratio in [float(r) for r in args.ratios.split(",")]:
            target = round(ratio * len(faces))
            result = os.path.join(out_dir, f"{stem}.curvlod.{ratio}.ply")
            ours = json.loads(subprocess.run(
                [args.binary, path, str(ratio), result, "--repeat", str(args.repeat)]
                + (["--no-attributes"] if args.geometry_only else []),
                check=True, capture_output=True, text=True).stdout)
            row = {"mesh": stem, "ratio": ratio, "input": len(faces),
                   "curvlod": {"seconds": ours["seconds"], "triangles": ours["triangles"],
                               "boundary": ours["boundary_edges_out"]}}
            if args.hausdorff:
                ms = modules["pymeshlab"].MeshSet()
                ms.load_new_mesh(result)
                m = ms.current_mesh()
                row["curvlod"]["quality"] = quality(modules, vertices, faces, m.vertex_matrix(), m.face_matrix(), args.samples)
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
    head = ["mesh", "ratio", "triangles in", "curvlod s", "curvlod M/s", "meshopt M/s", "fast-simpl M/s",
            "pymeshlab-q M/s", "vs fast-simpl", "vs meshopt"]
    if with_quality:
        head += ["curvlod H %", "pml-default H %", "pml-quality H %", "curvlod RMS %", "pml-default RMS %", "pml-quality RMS %"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        def mps(m):
            return (r["input"] - r[m]["triangles"]) / r[m]["seconds"] / 1e6
        cells = [r["mesh"], f"{r['ratio']}", f"{r['input']}", f"{r['curvlod']['seconds']:.3f}",
                 f"{mps('curvlod'):.2f}", f"{mps('meshoptimizer'):.2f}", f"{mps('fast-simplification'):.2f}",
                 f"{mps('pymeshlab-quality'):.3f}", f"{mps('curvlod') / mps('fast-simplification'):.2f}x",
                 f"{mps('curvlod') / mps('meshoptimizer'):.2f}x"]
        if with_quality:
            q = [r[m]["quality"] for m in ("curvlod", "pymeshlab-default", "pymeshlab-quality")]
            cells += [f"{x['H']:.3f}" for x in q] + [f"{x['RMS']:.4f}" for x in q]
        lines.append("| " + " | ".join(cells) + " |")
    if with_quality and rows:
        # Issue 4's quality goal: no worse than the better pymeshlab setting, in both H and RMS.
        def holds(r, key):
            best = min(r[m]["quality"][key] for m in ("pymeshlab-default", "pymeshlab-quality"))
            return r["curvlod"]["quality"][key] <= best
        both = sum(holds(r, "H") and holds(r, "RMS") for r in rows)
        lines.append("")
        lines.append(f"curvlod no worse than the better pymeshlab setting: H in {sum(holds(r, 'H') for r in rows)} of "
                     f"{len(rows)}, RMS in {sum(holds(r, 'RMS') for r in rows)} of {len(rows)}, both in {both} of "
                     f"{len(rows)} ({100 * both / len(rows):.0f} %)")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
