#!/usr/bin/env python3
"""Whether `curvlod simplify` reaches its targets: every mesh of ../shared/meshes (MANIFEST.tsv)
and the built-in shapes, at several ratios, through `curvlod simplify --json`.

Prints a Markdown table (one row per mesh and ratio: input and target triangles, what was
reached, whether it is within 1 % of the target, the stop reason, the most frequent reason
the last collapses were refused, and the output's topology floor: the fewest triangles its
components, holes and genus allow, `simplify`'s `topology_floor`) and a summary per ratio,
over every mesh and over those of at least 1 000 triangles. The summary also counts the rows
that are reached or whose floor is above the target (within 1 %), so that no collapse keeping
the topology could reach it. `--json FILE` also writes every row.

    python3 tools/reach.py --bin target/release/curvlod [--ratios 0.1,0.02,0.005] \
        [--shared ../shared] [--misses] [-- EXTRA SIMPLIFY ARGS]
"""

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time

BUILTINS = ["blob", "sphere", "torus", "cube", "cylinder", "grid"]


def meshes(shared):
    manifest = os.path.join(shared, "meshes", "MANIFEST.tsv")
    out = []
    with open(manifest, newline="") as f:
        for row in csv.DictReader(f, delimiter="\t"):
            if row["triangles"].strip().isdigit():
                out.append((row["file"], int(row["triangles"]),
                            os.path.join(shared, "meshes", row["file"])))
    return out


def dominant(report):
    """The most frequent refusal reason of the report, or '-'."""
    refusals = report.get("blocked") or {}
    blocked = {k: v for k, v in refusals.items() if v}
    if not blocked:
        return "-"
    reason = max(sorted(blocked), key=lambda k: blocked[k])
    return f"{reason} ({blocked[reason]})"


def run(binary, path, ratio, extra, tmp, timeout):
    out = os.path.join(tmp, "out.ply")
    cmd = [binary, "simplify", path, "-o", out, "--ratio", str(ratio), "--json", "--quiet"] + extra
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"error": "timeout"}
    if p.returncode != 0:
        msg = (p.stderr.strip().splitlines() or ["?"])[-1]
        return {"error": f"exit {p.returncode}: {msg[:80]}"}
    return json.loads(p.stdout)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default="target/release/curvlod")
    ap.add_argument("--shared", default=os.environ.get("CURVLOD_SHARED", "../shared"))
    ap.add_argument("--ratios", default="0.1,0.02,0.005")
    ap.add_argument("--timeout", type=float, default=120)
    ap.add_argument("--json", help="write every row here")
    ap.add_argument("--only", help="only meshes whose name contains this")
    ap.add_argument("--misses", action="store_true",
                    help="list only the rows that miss their target (the summary is of all)")
    ap.add_argument("extra", nargs="*", help="extra arguments for simplify (after --)")
    a = ap.parse_args()
    ratios = [float(r) for r in a.ratios.split(",")]
    inputs = [(f"builtin:{b}", None, f"builtin:{b}") for b in BUILTINS] + meshes(a.shared)
    if a.only:
        inputs = [i for i in inputs if a.only in i[0]]
    rows = []
    started = time.time()
    with tempfile.TemporaryDirectory() as tmp:
        for name, _, path in inputs:
            for ratio in ratios:
                r = run(a.bin, path, ratio, a.extra, tmp, a.timeout)
                row = {"mesh": name, "ratio": ratio}
                if "error" in r:
                    row.update(input=None, target=None, triangles=None, ok=None,
                               stop=r["error"], why="-", floor=None, floored=False)
                else:
                    target, got = r["target_triangles"], r["triangles"]
                    within = max(target * 1.01, target + 1)
                    floor = (r.get("topology_floor") or {}).get("triangles")
                    row.update(input=r["input_triangles"], target=target, triangles=got,
                               ok=got <= within, floor=floor,
                               floored=floor is not None and floor > within,
                               stop=r["stop"], why=dominant(r), seams=r.get("seams"),
                               report=r)
                rows.append(row)
                print(f"{name} {ratio}: {row['triangles']}/{row['target']} {row['stop']} {row['why']}",
                      file=sys.stderr)
    print(f"`python3 tools/reach.py {' '.join(sys.argv[1:])}`, "
          f"{time.strftime('%Y-%m-%d %H:%M', time.gmtime())} UTC, {time.time() - started:.0f} s\n")
    print("| mesh | ratio | input | target | reached | within 1 % | stop | most refused by "
          "| topology floor |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        if a.misses and r["ok"] is not False:
            continue
        ok = {True: "yes", False: "**no**", None: "error"}[r["ok"]]
        floor = "-" if r.get("floor") is None else str(r["floor"])
        if r.get("floored"):
            floor = f"**{floor}** (above the target)"
        print(f"| {r['mesh']} | {r['ratio']} | {r['input']} | {r['target']} | {r['triangles']} "
              f"| {ok} | {r['stop']} | {r['why']} | {floor} |")

    def frac(rs, key=lambda r: r["ok"]):
        n = sum(1 for r in rs if key(r))
        return f"{n}/{len(rs)} ({100 * n / max(len(rs), 1):.0f} %)"

    def explained(r):
        return r["ok"] or r.get("floored")

    print("\n| ratio | reached (all meshes) | reached (>= 1 000 triangles) "
          "| reached or floor above the target (>= 1 000 triangles) |")
    print("|---|---|---|---|")
    for ratio in ratios + ["all"]:
        sel = [r for r in rows
               if (ratio == "all" or r["ratio"] == ratio) and r["ok"] is not None]
        big = [r for r in sel if r["input"] >= 1000]
        print(f"| {ratio} | {frac(sel)} | {frac(big)} | {frac(big, explained)} |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
