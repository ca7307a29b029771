#!/usr/bin/env python3
"""The error of the rows two reach runs (`tools/reach.py --json`) disagree on: for every mesh
and ratio whose reached triangle count differs, both binaries simplify it again (`simplify
--ratio R` plus the extra arguments), and `glb_error` measures each output against the input
(symmetric Hausdorff and RMS relative to the input's bounding-box diagonal, the full sample
set; with UVs also the texture deviation's RMS). Prints a Markdown table; an output that
reaches further at a higher error shows what the extra reach cost.

With `--peers PYTHON` (the interpreter of peers/setup.sh's .venv-peers), the peers of
peers/peers.py (fast-simplification, pymeshlab-default, meshoptimizer) also simplify each
input's positions (written by the after binary as PLY, unsimplified) to the after run's
triangle count, and `glb_error` measures them the same way: a second table.

    python3 tools/reach_quality.py BEFORE.json AFTER.json --before-bin A --after-bin B \
        --error-bin target/release/glb_error [--shared ../shared] [--min-triangles 1000] \
        [--peers .venv-peers/bin/python] [-- EXTRA SIMPLIFY ARGS]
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
    ap.add_argument("--peers", help="python with the peers installed (peers/setup.sh)")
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
    reached = []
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
            reached.append((name, path, r["ratio"], m1))
        if a.peers:
            peers_table(a, reached, tmp, fmt)


PEERS = ["fast-simplification", "pymeshlab-default", "meshoptimizer"]


def peers_table(a, reached, tmp, fmt):
    """The peers at the after run's triangle counts (see the module doc)."""
    here = os.path.dirname(os.path.abspath(__file__))
    script = os.path.join(here, "..", "peers", "peers.py")
    print("\nThe peers at the after run's triangle counts (Hausdorff / RMS, the same measure):\n")
    print("| mesh | ratio | curvlod after | " + " | ".join(PEERS) + " |")
    print("|---|---|---|" + "---|" * len(PEERS))
    for name, path, ratio, m1 in reached:
        n = m1["triangles"]
        src = os.path.join(tmp, "positions.ply")
        subprocess.run([a.after_bin, "simplify", path, "-o", src, "--ratio", "1",
                        "--no-attributes", "--quiet"], check=True)
        out = os.path.join(tmp, "peers")
        subprocess.run([a.peers, script, src, "--triangles", str(n), "--out", out,
                        "--methods", ",".join(PEERS), "--quiet"], check=True)
        cells = []
        for method in PEERS:
            result = os.path.join(out, f"positions.{method}.{n}.ply")
            line = subprocess.run([a.error_bin, path, result], check=True, capture_output=True,
                                  text=True).stdout.splitlines()[0]
            m = json.loads(line)
            cells.append(f"{m['triangles']}: {fmt(m['hausdorff'])} / {fmt(m['rms'])}")
        print(f"| {name} | {ratio} | {n}: {fmt(m1['hausdorff'])} / {fmt(m1['rms'])} | "
              + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
