#!/usr/bin/env python3
"""The rows that changed between two `tools/reach.py --json` files (before, after), with the
ladder stages the after run used (`relaxed` in its report) and what it pruned.

    python3 tools/reach_diff.py BEFORE.json AFTER.json
"""
import json
import sys


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    before, after = (json.load(open(p)) for p in sys.argv[1:])
    old = {(r["mesh"], r["ratio"]): r for r in before}
    print("| mesh | ratio | input | target | before | after | within 1 % | stages (from) "
          "| pruned (pieces / triangles) | most refused by (after) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in after:
        b = old.get((r["mesh"], r["ratio"]))
        if b is None or (b["triangles"], b["ok"]) == (r["triangles"], r["ok"]):
            continue
        report = r.get("report") or {}
        stages = ", ".join(f"{s['stage']} ({s['from_triangles']})"
                           for s in report.get("relaxed", [])) or "-"
        pruned = report.get("pruned", {})
        ok = {True: "yes", False: "no", None: "error"}
        print(f"| {r['mesh']} | {r['ratio']} | {r['input']} | {r['target']} | {b['triangles']} "
              f"| {r['triangles']} | {ok[b['ok']]} → {ok[r['ok']]} | {stages} "
              f"| {pruned.get('components', 0)} / {pruned.get('triangles', 0)} | {r['why']} |")


if __name__ == "__main__":
    main()
