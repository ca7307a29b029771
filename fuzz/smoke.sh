#!/usr/bin/env bash
# A short smoke of every fuzz target: each runs its committed regression inputs
# (fuzz/regressions/<target>/, crashes found earlier and fixed) and then 2000 fresh inputs.
# Needs cargo-fuzz (`cargo install cargo-fuzz`); without it, says so and skips, except under
# CI=true, where it installs it (crates.io).
set -euo pipefail
cd "$(dirname "$0")"
if ! cargo fuzz --version >/dev/null 2>&1; then
    if [ "${CI:-}" = true ]; then
        cargo install cargo-fuzz --locked
    else
        echo "skipping the fuzz smoke: cargo-fuzz is not installed (cargo install cargo-fuzz)"
        exit 0
    fi
fi
# cargo fuzz passes nightly flags to rustc; RUSTC_BOOTSTRAP lets the stable toolchain take them.
export RUSTC_BOOTSTRAP=1
cargo fuzz build -s none
bin=$PWD/target/x86_64-unknown-linux-gnu/release
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for t in $(cargo fuzz list); do
    if [ -d "regressions/$t" ]; then
        "$bin/$t" -rss_limit_mb=2048 -timeout=10 regressions/"$t"/* >"$work/$t-regressions.log" 2>&1 || {
            cat "$work/$t-regressions.log"
            echo "fuzz smoke: $t fails on a committed regression input" >&2
            exit 1
        }
    fi
    mkdir -p "$work/$t" "$work/cwd"
    [ -d "seeds/$t" ] && cp seeds/"$t"/* "$work/$t/"
    (cd "$work/cwd" && "$bin/$t" -runs=2000 -rss_limit_mb=2048 -timeout=10 -seed=1 \
        -artifact_prefix="$work/" "$work/$t") >"$work/$t.log" 2>&1 || {
        tail -40 "$work/$t.log"
        echo "fuzz smoke: $t failed" >&2
        exit 1
    }
    echo "fuzz smoke: $t ok ($(grep -o 'Done [0-9]* runs' "$work/$t.log" || echo 'runs done'))"
done
