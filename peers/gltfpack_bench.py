#!/usr/bin/env python3
"""curvlod against gltfpack (meshoptimizer's glTF tool, npm `gltfpack`) on the same inputs.

For each input and each output mode (quantized; quantized + compressed), gltfpack simplifies
to --ratio of the triangles (`-si R`, plus `-c` for compression; gltfpack quantizes by
default, positions 14 bits, normals 8, UVs 12), then `curvlod simplify --triangles N` makes
the same triangle count N as gltfpack's output with `--quantize` (and `--compress`). Both
files are checked by the Khronos glTF-Validator (tools/gltf-check/validate.mjs) and measured
against the input by curvlod's metrics (tools/harness/src/bin/glb_error.rs: symmetric Hausdorff, RMS,
relative to the input's bounding-box diagonal, full samples). Prints a Markdown table.

`--reach` is the comparison of issue 16 instead: unquantized files (gltfpack `-noq`), gltfpack
with `--gltfpack-flags` (default `-sa`, its aggressive mode that ignores seams and borders) at
each of `--ratios`, curvlod with `--curvlod-flags` (default `--seams auto`, the LOD chains'
default) at gltfpack's triangle count, and also at the ratio itself (what curvlod reaches on
its own). Its table adds the texture deviation (glb_error's `texture_rms`, `texture_max`,
`off_atlas`; see curvlod_metrics::texture_deviation).

Needs tools/gltf-check set up (`bash tools/gltf-check/setup.sh`) and a release build of
curvlod and of the glb_error example.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
TOOLS = os.path.join(ROOT, "tools", "gltf-check")


def run(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        sys.exit(f"failed ({r.returncode}): {' '.join(cmd)}\n{r.stdout}\n{r.stderr}")
    return r.stdout


def validate(path):
    r = subprocess.run(["node", os.path.join(TOOLS, "validate.mjs"), path],
                       capture_output=True, text=True)
    first = (r.stdout.splitlines() or ["{}"])[0]
    try:
        report = json.loads(first)
    except json.JSONDecodeError:
        return "?"
    return f"{report.get('errors', '?')} errors, {report.get('warnings', '?')} warnings"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("inputs", nargs="+")
    ap.add_argument("--ratio", type=float, default=0.25)
    ap.add_argument("--binary", default=os.path.join(ROOT, "target/release/curvlod"))
    ap.add_argument("--error-binary",
                    default=os.path.join(ROOT, "target/release/glb_error"))
    ap.add_argument("--reach", action="store_true")
    ap.add_argument("--ratios", default="0.1,0.02,0.005")
    ap.add_argument("--gltfpack-flags", default="-sa")
    ap.add_argument("--curvlod-flags", default="--seams auto")
    args = ap.parse_args()
    gltfpack = os.path.join(TOOLS, "node_modules", "gltfpack", "cli.js")
    if args.reach:
        return reach(args, gltfpack)
    print(f"Ratio {args.ratio}; errors relative to the input's bounding-box diagonal.\n")
    print("| input | mode | tool | triangles | bytes | validator | Hausdorff | RMS |")
    print("|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for src in args.inputs:
            name = os.path.splitext(os.path.basename(src))[0]
            if src.startswith("builtin:"):
                glb = os.path.join(tmp, f"{name.split(':')[-1]}.glb")
                run([args.binary, "simplify", src, "--ratio", "1", "-o", glb, "--quiet"])
                src, name = glb, src
            for mode, gp_flags, cl_flags in [
                ("quantized", [], ["--quantize"]),
                ("quantized + compressed", ["-c"], ["--quantize", "--compress"]),
            ]:
                gp = os.path.join(tmp, f"{os.path.basename(name)}-gltfpack.glb")
                run(["node", gltfpack, "-i", src, "-o", gp, "-si", str(args.ratio)] + gp_flags)
                measured = json.loads(run([args.error_binary, src, gp]).splitlines()[0])
                cl = os.path.join(tmp, f"{os.path.basename(name)}-curvlod.glb")
                run([args.binary, "simplify", src, "-o", cl, "--quiet",
                     "--triangles", str(measured["triangles"])] + cl_flags)
                mine = json.loads(run([args.error_binary, src, cl]).splitlines()[0])
                for tool, m, path in [("gltfpack", measured, gp), ("curvlod", mine, cl)]:
                    print(f"| {os.path.basename(name)} | {mode} | {tool} | {m['triangles']} | "
                          f"{m['bytes']} | {validate(path)} | {m['hausdorff']:.3e} | "
                          f"{m['rms']:.3e} |")


def fmt(x):
    return "-" if x is None else f"{x:.3e}"


def reach(args, gltfpack):
    gp_flags = args.gltfpack_flags.split()
    cl_flags = args.curvlod_flags.split()
    print(f"gltfpack `{args.gltfpack_flags} -noq`, curvlod `simplify {args.curvlod_flags}`; "
          "distances relative to the input's bounding-box diagonal; texture deviation likewise, "
          "off-atlas as a share of the level's samples.\n")
    print("| input | ratio | tool | triangles | Hausdorff | RMS | texture RMS | "
          "texture max | off atlas |")
    print("|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for src in args.inputs:
            name = os.path.basename(src)
            for ratio in [float(r) for r in args.ratios.split(",")]:
                gp = os.path.join(tmp, "gp.glb")
                run(["node", gltfpack, "-i", src, "-o", gp, "-si", str(ratio), "-noq"] + gp_flags)
                g = json.loads(run([args.error_binary, src, gp]).splitlines()[0])
                rows = [("gltfpack " + args.gltfpack_flags, g)]
                for label, target in [("curvlod, gltfpack's count", ["--triangles", str(g["triangles"])]),
                                      ("curvlod, the ratio", ["--ratio", str(ratio)])]:
                    cl = os.path.join(tmp, "cl.glb")
                    run([args.binary, "simplify", src, "-o", cl, "--quiet"] + target + cl_flags)
                    rows.append((label, json.loads(run([args.error_binary, src, cl]).splitlines()[0])))
                for tool, m in rows:
                    off = m.get("off_atlas")
                    print(f"| {name} | {ratio} | {tool} | {m['triangles']} | "
                          f"{m['hausdorff']:.3e} | {m['rms']:.3e} | {fmt(m.get('texture_rms'))} | "
                          f"{fmt(m.get('texture_max'))} | {'-' if off is None else f'{off:.3f}'} |")


if __name__ == "__main__":
    main()
