#!/usr/bin/env python3
"""The guidance study (BENCHMARKS.md "Curvature-guided vs plain"): does curvature guidance pay on screen?

Runs `curvlod compare` (plain against guided) on scan and CAD meshes of
../shared/meshes/MANIFEST.tsv (tags `scan-derived` or `cad/...`; a mesh tagged both counts
as a scan), at the ratios 0.1, 0.02 and 0.005, for each guidance setting given, and
tabulates per (mesh, ratio) the image-space metric (mean FLIP over the 14 views, silhouette
mismatch, depth error) beside the geometric ones (Hausdorff, RMS), guided against plain at
equal triangle counts. Then the study's goal per setting: the share of (scan, ratio) cases
where guided beats plain on mean FLIP (goal: >= 70 %), and the median RMS change (goal: no
more than 2 % worse), and one summary row per setting.

Settings are `name=ARGS`, ARGS passed to compare as they are, for example
    --setting "l1=--curvature-weight 1" --setting "q4=--curvature-weight 4 --guidance quadric"

Usage:
    python3 tools/guidance_study.py --binary target/release/curvlod --out study/ \\
        [--shared ../shared] [--meshes bun_zipper,horse,...] [--setting NAME=ARGS ...] \\
        [--screen-resolution 128] [--samples 20000] [--resume]

--meshes picks manifest entries whose path contains one of the given strings (default: a
representative set of scans and CAD meshes that run in minutes; `all` for every one).
Writes OUT/<setting>/<mesh>/report.json (compare's), OUT/study.md (the tables) and
OUT/study.json. With --resume, a setting's mesh whose report.json exists is read, not rerun.
"""

import argparse
import csv
import datetime
import json
import os
import shlex
import statistics
import subprocess
import sys

RATIOS = "0.1,0.02,0.005"
DEFAULT_SETTINGS = [
    "l1=--curvature-weight 1",
    "l4=--curvature-weight 4",
    "l16=--curvature-weight 16",
]
# Scans first (the goal is over them), then CAD; every one under 100k triangles but the
# turbine blade, which the earlier tables used.
DEFAULT_MESHES = [
    "bun_zipper.ply", "horse.ply", "armadillo.off", "camelhead.off", "nefertiti-lowres.obj",
    "bunny10k_textured.obj", "refined_elephant.off", "turbineblade.ply",
    "fandisk.obj", "rocker-arm.obj", "anchor_dense.off", "block.off",
]


def meshes(shared, wanted):
    """(kind, path) of the manifest's scans and CAD meshes, in manifest order."""
    manifest = os.path.join(shared, "meshes", "MANIFEST.tsv")
    out = []
    with open(manifest, newline="") as f:
        rows = csv.reader(f, delimiter="\t")
        header = next(rows)
        tags_at = header.index("tags")
        for row in rows:
            if len(row) <= tags_at or not row[0].endswith((".ply", ".obj", ".off", ".stl")):
                continue
            tags = row[tags_at]
            kind = "scan" if "scan" in tags else "cad" if "cad/" in tags else None
            if kind is None:
                continue
            if wanted != ["all"] and not any(w in row[0] for w in wanted):
                continue
            out.append((kind, os.path.join(shared, "meshes", row[0])))
    return out


def run_compare(args, mesh, setting_args, out):
    report_path = os.path.join(out, "report.json")
    if args.resume and os.path.exists(report_path):
        with open(report_path) as f:
            return json.load(f)
    os.makedirs(out, exist_ok=True)
    cmd = [args.binary, "compare", mesh, "--ratio", RATIOS, "--out", out, "--json", "--quiet",
           "--screen-resolution", str(args.screen_resolution), "--samples", str(args.samples),
           "--picture-size", "64"]
    cmd += shlex.split(setting_args)
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        print(f"FAILED {' '.join(cmd)}:\n{done.stderr}", file=sys.stderr)
        return None
    return json.loads(done.stdout)


def pairs(report):
    """Per ratio, coarsest last: (plain row, guided row)."""
    rows = {}
    for r in report["results"]:
        rows.setdefault(r["ratio"], {})[r["method"]] = r
    for ratio, by in sorted(rows.items(), reverse=True):
        if "curvlod-plain" in by and "curvlod-curvature" in by:
            yield ratio, by["curvlod-plain"], by["curvlod-curvature"]


def change(guided, plain):
    return (guided / plain - 1.0) * 100.0 if plain > 0 else 0.0


def summary(cases):
    """The goal's numbers over `cases`."""
    if not cases:
        return None
    n = len(cases)
    return {
        "cases": n,
        "flip_wins": sum(c["flip_guided"] < c["flip_plain"] for c in cases),
        "h_wins": sum(c["hausdorff_change"] < 0 for c in cases),
        "rms_wins": sum(c["rms_change"] < 0 for c in cases),
        "flip_median": statistics.median(c["flip_change"] for c in cases),
        "h_median": statistics.median(c["hausdorff_change"] for c in cases),
        "rms_median": statistics.median(c["rms_change"] for c in cases),
        "seconds_ratio_median": statistics.median(c["seconds_ratio"] for c in cases),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--binary", default="target/release/curvlod")
    ap.add_argument("--shared", default="../shared")
    ap.add_argument("--out", required=True)
    ap.add_argument("--setting", action="append", default=None)
    ap.add_argument("--meshes", default=",".join(DEFAULT_MESHES))
    ap.add_argument("--screen-resolution", type=int, default=128)
    ap.add_argument("--samples", type=int, default=20000)
    ap.add_argument("--resume", action="store_true")
    args = ap.parse_args()
    settings = [s.split("=", 1) for s in (args.setting or DEFAULT_SETTINGS)]
    found = meshes(args.shared, args.meshes.split(","))
    if not found:
        sys.exit(f"no scan or CAD meshes matching --meshes in {args.shared}/meshes/MANIFEST.tsv")
    started = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    study = {}
    lines = ["# Guidance study", "",
             f"`{' '.join(shlex.quote(a) for a in sys.argv)}` (started {started}; "
             f"{args.screen_resolution}-pixel views, {args.samples} samples; FLIP, silhouette, "
             "depth, H and RMS as guided against plain at the same triangle count, negative = "
             "guided better)", ""]
    table = []
    for name, setting_args in settings:
        cases = []
        for kind, mesh in found:
            stem = os.path.splitext(os.path.basename(mesh))[0]
            report = run_compare(args, mesh, setting_args, os.path.join(args.out, name, stem))
            if report is None:
                continue
            for ratio, plain, guided in pairs(report):
                if plain.get("screen") is None:
                    continue
                cases.append({
                    "mesh": stem, "kind": kind, "ratio": ratio,
                    "triangles": guided["triangles"],
                    "plain_triangles": plain["triangles"],
                    "flip_plain": plain["screen"]["flip_mean"],
                    "flip_guided": guided["screen"]["flip_mean"],
                    "flip_change": change(guided["screen"]["flip_mean"],
                                          plain["screen"]["flip_mean"]),
                    "silhouette_change": change(guided["screen"]["silhouette_mean"],
                                                plain["screen"]["silhouette_mean"]),
                    "depth_change": change(guided["screen"]["depth_mean"],
                                           plain["screen"]["depth_mean"]),
                    "hausdorff_change": change(guided["hausdorff"], plain["hausdorff"]),
                    "rms_change": change(guided["rms"], plain["rms"]),
                    "seconds_ratio": guided["seconds"] / max(plain["seconds"], 1e-9),
                })
            print(f"{name} {stem} done", file=sys.stderr, flush=True)
        study[name] = {"args": setting_args, "cases": cases,
                       "scans": summary([c for c in cases if c["kind"] == "scan"]),
                       "all": summary(cases)}
        lines += [f"## {name}: `{setting_args}`", "",
                  "| mesh | kind | ratio | triangles | FLIP plain | FLIP guided | FLIP | "
                  "silhouette | depth | H | RMS |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        for c in cases:
            tris = str(c["triangles"])
            if c["plain_triangles"] != c["triangles"]:
                tris += f" (plain {c['plain_triangles']})"
            lines.append(
                f"| {c['mesh']} | {c['kind']} | {c['ratio']} | {tris} | "
                f"{c['flip_plain']:.4f} | {c['flip_guided']:.4f} | {c['flip_change']:+.1f}% | "
                f"{c['silhouette_change']:+.1f}% | {c['depth_change']:+.1f}% | "
                f"{c['hausdorff_change']:+.1f}% | {c['rms_change']:+.1f}% |")
        s = study[name]["scans"]
        if s:
            lines += ["", f"Scans: guided beats plain on mean FLIP in {s['flip_wins']} of "
                      f"{s['cases']} cases ({100.0 * s['flip_wins'] / s['cases']:.0f} %, goal "
                      f">= 70 %); median RMS change {s['rms_median']:+.2f} % (goal <= +2 %).",
                      ""]
        for group in ("scans", "all"):
            s = study[name][group]
            if s:
                table.append(
                    f"| {name} | `{setting_args}` | {group} | {s['cases']} | "
                    f"{s['flip_wins']} ({100.0 * s['flip_wins'] / s['cases']:.0f} %) | "
                    f"{s['flip_median']:+.2f}% | {s['h_wins']} | {s['h_median']:+.2f}% | "
                    f"{s['rms_wins']} | {s['rms_median']:+.2f}% | "
                    f"{s['seconds_ratio_median']:.2f} |")
    lines += ["## Summary", "",
              "| setting | args | meshes | cases | FLIP wins | median FLIP | H wins | median H "
              "| RMS wins | median RMS | guided/plain seconds |",
              "|---|---|---|---|---|---|---|---|---|---|---|"] + table
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "study.json"), "w") as f:
        json.dump(study, f, indent=1)
    with open(os.path.join(args.out, "study.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
