#!/usr/bin/env bash
# Runs the fuzz targets one after another, each for SECONDS (default 1800), cycling until
# stopped or for ROUNDS rounds (default: forever). One job at a time, at the lowest priority.
#   fuzz/cycle.sh [SECONDS] [ROUNDS]
# Corpora live in fuzz/corpus/<target>/ (not committed); the readers' corpora are seeded with
# the small meshes of ../shared/meshes (or $CURVLOD_SHARED/meshes) and fuzz/seeds/<target>/.
# Logs go to $FUZZ_LOGS (default fuzz/logs)/<target>.log, and one line per run to
# $FUZZ_LOGS/runs.tsv: target, start, end (UTC), seconds, libFuzzer's exit code. After each
# run its saved timeouts are timed again on a plain release build (see `recheck`): only those
# over 1 s of CPU there stay in artifacts/<target>/.
set -uo pipefail
cd "$(dirname "$0")"
seconds=${1:-1800}
rounds=${2:-0}
logs=${FUZZ_LOGS:-$PWD/logs}
shared=${CURVLOD_SHARED:-$PWD/../../shared}/meshes
mkdir -p "$logs" artifacts
targets=(${FUZZ_TARGETS:-read_gltf read_ply read_obj read_glb simplify lod_bundle curvature read_stl read_off})
RUSTC_BOOTSTRAP=1 nice -n 19 cargo fuzz build -s none >>"$logs/build.log" 2>&1 || {
    echo "cargo fuzz build failed; see $logs/build.log" >&2
    exit 1
}
bin=target/x86_64-unknown-linux-gnu/release
nice -n 19 cargo build --release --target-dir target/replay --bins >>"$logs/build.log" 2>&1 || {
    echo "the plain release build (target/replay) failed; see $logs/build.log" >&2
    exit 1
}
replay=target/replay/release

seed() {
    local t=$1 ext=${1#read_}
    mkdir -p "corpus/$t"
    [ -d "seeds/$t" ] && cp -n seeds/"$t"/* "corpus/$t/" 2>/dev/null
    case $t in read_*) ;; *) return ;; esac
    [ -d "$shared" ] || return
    # Small files only: mutation is fast on small inputs, and every format's features show
    # up in small files too.
    find "$shared" -type f -iname "*.$ext" -size -32k | while read -r f; do
        cp -n "$f" "corpus/$t/$(sha1sum "$f" | cut -c1-16).$ext"
    done
}

# A timeout saved by the niced, instrumented run is re-run here on a plain release build of the
# same target (target/replay: no coverage instrumentation, which costs 2-5x) and timed in CPU
# seconds, so that neither the load nor the instrumentation counts: one under 1 s is moved to
# artifacts/<target>/spurious/ (kept for a look), one over it (or one that fails) is real and
# stays. The count of real ones goes to the log.
recheck() {
    local t=$1 real=0 f cpu
    mkdir -p "artifacts/$t/spurious"
    for f in artifacts/"$t"/timeout-*; do
        [ -e "$f" ] || continue
        if (cd "cwd/$t" && /usr/bin/time -o ../../artifacts/.cpu -f '%U %S' \
            "../../$replay/$t" -rss_limit_mb=2048 "../../$f") >/dev/null 2>&1 &&
            cpu=$(awk '{print $1 + $2}' artifacts/.cpu) &&
            awk -v c="$cpu" 'BEGIN {exit !(c < 1)}'; then
            mv "$f" "artifacts/$t/spurious/"
        else
            real=$((real + 1))
        fi
    done
    echo "recheck $t: $real timeout(s) over 1 s of CPU in a plain release build" >>"$logs/$t.log"
}

round=0
while [ "$rounds" = 0 ] || [ "$round" -lt "$rounds" ]; do
    for t in "${targets[@]}"; do
        seed "$t"
        mkdir -p "artifacts/$t"
        start=$(date -u +%FT%TZ)
        s0=$(date +%s)
        # The working directory is an empty folder: files that glTF and OBJ inputs name are
        # looked up there.
        mkdir -p "cwd/$t"
        # -fork=1: one child at a time that libFuzzer restarts after a timeout (saved under
        # artifacts/ to be checked again: on a loaded machine a nice-19 job misses 1 s of
        # wall time now and then), so that a spurious timeout does not end the run; a crash
        # or an out-of-memory still does.
        (cd "cwd/$t" && nice -n 19 "../../$bin/$t" -max_total_time="$seconds" -rss_limit_mb=2048 \
            -timeout=1 -fork=1 -ignore_timeouts=1 -artifact_prefix="../../artifacts/$t/" \
            -print_final_stats=1 "../../corpus/$t") >>"$logs/$t.log" 2>&1
        rc=$?
        recheck "$t"
        printf '%s\t%s\t%s\t%s\t%s\n' "$t" "$start" "$(date -u +%FT%TZ)" "$(( $(date +%s) - s0 ))" "$rc" >>"$logs/runs.tsv"
    done
    round=$((round + 1))
done
