#!/usr/bin/env python3
"""The error of the rows two reach runs (`tools/reach.py --json`) disagree on: for every mesh
and ratio whose reached triangle count differs, both binaries simplify it again (`simplify
--ratio R` plus the extra arguments), and `glb_error` measures each output against the input
(symmetric Hausdorff and RMS relative to the input's bounding-box diagonal, the full sample
set; with UVs also the texture deviation's RMS). Prints a Markdown table; an output that
reaches further at a higher error shows what the extra reach cost.

    python3 tools/reach_quality.py BEFORE.json AFTER.json --before-bin A --after-bin B \
        --error-bin target/release/glb_error [--shared ../shared] [--min-triangles 1000] \
        [-- EXTRA SIMPLIFY ARGS]
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time


def measure(binary, error_bin, path, ratio, extra, out):
    subprocess.run([binary, "simplify", path, "-o", out, "--ratio", str(ratio), "--quiet"] + extra,
                   check=True)
    line = subprocess.run([error_bin, path, out], check=True, capture_output=True,
                          text=True).stdout.splitlines()[0]
    return json.loads(line)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("--before-bin", required=True)
    ap.add_argument("--after-bin", required=True)
    ap.add_argument("--error-bin", default="target/release/glb_error")
    ap.add_argument("--shared", default=os.environ.get("CURVLOD_SHARED", "../shared"))
    ap.add_argument("--min-triangles", type=int, default=1000)
    argv = sys.argv[1:]
    extra = argv[argv.index("--") + 1:] if "--" in argv else []
    a = ap.parse_args(argv[:argv.index("--")] if "--" in argv else argv)
    a.extra = extra
    key = lambda r: (r["mesh"], r["ratio"])
    before = {key(r): r for r in json.load(open(a.before))}
    rows = [r for r in json.load(open(a.after))
            if key(r) in before and r["triangles"] != before[key(r)]["triangles"]
            and (r["input"] or 0) >= a.min_triangles]
    print(f"`python3 tools/reach_quality.py {' '.join(sys.argv[1:])}`, "
          f"{time.strftime('%Y-%m-%d %H:%M', time.gmtime())} UTC\n")
    print("| mesh | ratio | target | triangles before → after | Hausdorff before → after "
          "| RMS before → after | texture RMS before → after |")
    print("|---|---|---|---|---|---|---|")
    fmt = lambda x: "-" if x is None else f"{x:.3e}"
    with tempfile.TemporaryDirectory() as tmp:
        for r in rows:
            name = r["mesh"]
            path = name if name.startswith("builtin:") else os.path.join(a.shared, "meshes", name)
            ext = ".glb" if name.endswith((".gltf", ".glb")) else ".ply"
            m0 = measure(a.before_bin, a.error_bin, path, r["ratio"], a.extra,
                         os.path.join(tmp, "before" + ext))
            m1 = measure(a.after_bin, a.error_bin, path, r["ratio"], a.extra,
                         os.path.join(tmp, "after" + ext))
            print(f"| {name} | {r['ratio']} | {r['target']} | {m0['triangles']} → {m1['triangles']} "
                  f"| {fmt(m0['hausdorff'])} → {fmt(m1['hausdorff'])} "
                  f"| {fmt(m0['rms'])} → {fmt(m1['rms'])} "
                  f"| {fmt(m0['texture_rms'])} → {fmt(m1['texture_rms'])} |")


if __name__ == "__main__":
    main()
