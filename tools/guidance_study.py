#!/usr/bin/env python3
"""The guidance study of issue 11: does curvature guidance pay on screen?

Runs `curvlod compare` (plain against guided) on every scan and CAD mesh of
../shared/meshes/MANIFEST.tsv whose tags say so, at the ratios 0.1, 0.02 and 0.005, for each
guidance setting given, and tabulates per (mesh, ratio) the image-space metric (mean FLIP over
the 14 views, silhouette mismatch, depth error) beside the geometric ones (Hausdorff, RMS),
guided against plain at equal triangle counts. Then the issue's goal per setting: the share of
(scan, ratio) cases where guided beats plain on mean FLIP (goal: >= 70 %), and the median RMS
change (goal: no more than 2 % worse).

Settings are `name=ARGS`, ARGS passed to compare as they are, for example
    --setting "l1=--curvature-weight 1" --setting "l4-small=--curvature-weight 4 --radius 0.01,0.02"
New guidance forms (quadric scaling, locking, ...) become settings once the CLI has them.

Usage:
    python3 tools/guidance_study.py --binary target/release/curvlod --out study/ \
        [--shared ../shared] [--setting NAME=ARGS ...] [--limit N]

Writes OUT/<setting>/<mesh>/report.json (compare's), OUT/study.md (the tables) and
OUT/study.json. Takes long: each compare renders every level from 14 views.
"""

import argparse
import csv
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


def meshes(shared, limit):
    """(kind, path) of the manifest's scans and CAD meshes, in manifest order."""
    manifest = os.path.join(shared, "meshes", "MANIFEST.tsv")
    out = []
    with open(manifest, newline="") as f:
        for row in csv.reader(f, delimiter="\t"):
            if len(row) < 26 or not row[0].endswith((".ply", ".obj", ".off", ".stl")):
                continue
            tags = " ".join(row[24:27])
            kind = "scan" if "scan" in tags else "cad" if "cad/" in tags else None
            if kind:
                out.append((kind, os.path.join(shared, "meshes", row[0])))
    return out[:limit] if limit else out


def run_compare(binary, mesh, setting_args, out):
    os.makedirs(out, exist_ok=True)
    cmd = [binary, "compare", mesh, "--ratio", RATIOS, "--out", out, "--json", "--quiet"]
    cmd += shlex.split(setting_args)
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        print(f"FAILED {' '.join(cmd)}:\n{done.stderr}", file=sys.stderr)
        return None
    return json.loads(done.stdout)


def pairs(report):
    """Per ratio: (plain row, guided row)."""
    rows = {}
    for r in report["results"]:
        rows.setdefault(r["ratio"], {})[r["method"]] = r
    for ratio, by in sorted(rows.items(), reverse=True):
        if "curvlod-plain" in by and "curvlod-curvature" in by:
            yield ratio, by["curvlod-plain"], by["curvlod-curvature"]


def change(guided, plain):
    return (guided / plain - 1.0) * 100.0 if plain > 0 else 0.0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--binary", default="target/release/curvlod")
    ap.add_argument("--shared", default="../shared")
    ap.add_argument("--out", required=True)
    ap.add_argument("--setting", action="append", default=None)
    ap.add_argument("--limit", type=int, default=0)
    args = ap.parse_args()
    settings = [s.split("=", 1) for s in (args.setting or DEFAULT_SETTINGS)]
    found = meshes(args.shared, args.limit)
    if not found:
        sys.exit(f"no scan or CAD meshes in {args.shared}/meshes/MANIFEST.tsv")
    study = {}
    lines = ["# Guidance study", ""]
    for name, setting_args in settings:
        cases = []
        for kind, mesh in found:
            stem = os.path.splitext(os.path.basename(mesh))[0]
            report = run_compare(args.binary, mesh, setting_args,
                                 os.path.join(args.out, name, stem))
            if report is None:
                continue
            for ratio, plain, guided in pairs(report):
                if plain.get("screen") is None:
                    continue
                cases.append({
                    "mesh": stem, "kind": kind, "ratio": ratio,
                    "triangles": guided["triangles"],
                    "flip_plain": plain["screen"]["flip_mean"],
                    "flip_guided": guided["screen"]["flip_mean"],
                    "silhouette_change": change(guided["screen"]["silhouette_mean"],
                                                plain["screen"]["silhouette_mean"]),
                    "depth_change": change(guided["screen"]["depth_mean"],
                                           plain["screen"]["depth_mean"]),
                    "hausdorff_change": change(guided["hausdorff"], plain["hausdorff"]),
                    "rms_change": change(guided["rms"], plain["rms"]),
                })
        study[name] = cases
        lines += [f"## {name}: `{setting_args}`", "",
                  "| mesh | kind | ratio | triangles | FLIP plain | FLIP guided | FLIP | "
                  "silhouette | depth | H | RMS |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        for c in cases:
            lines.append(
                f"| {c['mesh']} | {c['kind']} | {c['ratio']} | {c['triangles']} | "
                f"{c['flip_plain']:.4f} | {c['flip_guided']:.4f} | "
                f"{change(c['flip_guided'], c['flip_plain']):+.1f}% | "
                f"{c['silhouette_change']:+.1f}% | {c['depth_change']:+.1f}% | "
                f"{c['hausdorff_change']:+.1f}% | {c['rms_change']:+.1f}% |")
        scans = [c for c in cases if c["kind"] == "scan"]
        if scans:
            wins = sum(c["flip_guided"] < c["flip_plain"] for c in scans)
            median_rms = statistics.median(c["rms_change"] for c in scans)
            lines += ["", f"Scans: guided beats plain on mean FLIP in {wins} of {len(scans)} "
                      f"cases ({100.0 * wins / len(scans):.0f} %, goal >= 70 %); median RMS "
                      f"change {median_rms:+.2f} % (goal <= +2 %).", ""]
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "study.json"), "w") as f:
        json.dump(study, f, indent=1)
    with open(os.path.join(args.out, "study.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
