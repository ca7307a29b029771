#!/usr/bin/env python3
"""GLB bytes of `curvlod lod` per output mode: per level and in total (from `lod --json`),
and what quantization costs in measured error (the symmetric Hausdorff distance of LOD0 and
of the coarsest level, relative to the diagonal). Prints a Markdown table."""

import argparse
import json
import os
import subprocess
import sys
import tempfile

MODES = [("GPU order", []), ("--quantize", ["--quantize"]),
         ("--compress", ["--compress"]), ("--quantize --compress", ["--quantize", "--compress"])]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("inputs", nargs="+")
    ap.add_argument("--binary", default="target/release/curvlod")
    ap.add_argument("--samples", default="20000")
    a = ap.parse_args()
    print("| input | mode | bytes per level (geometry) | file bytes | Hausdorff LOD0 | Hausdorff coarsest |")
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for src in a.inputs:
            for label, flags in MODES:
                out = os.path.join(tmp, "out.glb")
                r = subprocess.run([a.binary, "lod", src, "-o", out, "--json", "--samples", a.samples,
                                    "--screen-resolution", "0"] + flags, capture_output=True, text=True)
                if r.returncode != 0:
                    sys.exit(r.stderr)
                rep = json.loads(r.stdout)
                levels = rep["meshes"][0]["levels"] if len(rep["meshes"]) == 1 else []
                h0 = f"{levels[0]['hausdorff']:.2e}" if levels else "-"
                hn = f"{levels[-1]['hausdorff']:.2e}" if levels else "-"
                print(f"| {os.path.basename(src)} | {label} | {', '.join(map(str, rep['level_bytes']))} | "
                      f"{rep['bytes']} | {h0} | {hn} |")


if __name__ == "__main__":
    main()
