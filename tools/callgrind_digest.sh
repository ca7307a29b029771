#!/usr/bin/env bash
# One line per callgrind output file: its total instruction count and the inclusive count of
# the function named by $FUNCTION (default `BallGrid::sample_block`, the curvature's ball
# queries; empty when the run never called it). BENCHMARKS.md's callgrind blocks are its output.
#   tools/callgrind_digest.sh cg.a cg.b ...
set -eu
function=${FUNCTION:-BallGrid::sample_block}
# The default's label is the one BENCHMARKS.md's earlier blocks carry; another function is
# labelled by its own name.
label="ball queries"
if [ -n "${FUNCTION:-}" ]; then label="$FUNCTION"; fi
for f in "$@"; do
    total=$(callgrind_annotate "$f" 2>/dev/null | awk '/PROGRAM TOTALS/ {print $1; exit}')
    part=$(callgrind_annotate --inclusive=yes "$f" 2>/dev/null |
        awk -v fn="$function " 'index($0, fn) {print $1; exit}')
    printf '%-12s total %s  %s %s\n' "$(basename "$f")" "$total" "$label" "$part"
done
