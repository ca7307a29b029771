#!/usr/bin/env bash
# The Python package's checks, as .ci/run runs them: build the abi3 wheel with maturin, install
# it (with its test dependencies, Ray among them) into the venv .venv-python at the repository
# root (made fresh when missing), build the CLI the results are compared with, run pytest.
# Needs Python >= 3.9 with venv, and PyPI. Exit codes: pytest's; 3 when set-up failed.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
venv="$root/.venv-python"
python="${PYTHON:-python3}"
pip() { "$venv/bin/pip" install --disable-pip-version-check -q "$@"; }

if [ ! -x "$venv/bin/python" ]; then
    "$python" -m venv "$venv" || { echo "python: '$python -m venv' failed (Debian: apt-get install python3-venv)" >&2; exit 3; }
fi
# Pinned at major versions: maturin builds, the rest test (trimesh: example shapes; Ray: the
# cluster executor).
pip "maturin>=1.5,<2" "pytest>=7" "numpy>=1.21" "trimesh>=4" "ray>=2.9" || {
    echo "python: installing the build and test tools into $venv failed" >&2; exit 3; }

echo "python: building the wheel"
rm -rf target/wheels
"$venv/bin/maturin" build --release --strip --quiet -m crates/python/Cargo.toml -o target/wheels
wheel="$(ls target/wheels/curvlod-*.whl)"
echo "python: installing $(basename "$wheel")"
pip --force-reinstall --no-deps "$wheel"

echo "python: building the CLI the results are compared with"
cargo build --release --quiet --bin curvlod

echo "python: pytest"
# Ray must not try to reach the internet for its usage statistics.
export RAY_USAGE_STATS_ENABLED=0
export CURVLOD_BIN="$root/target/release/curvlod"
cd crates/python
exec "$venv/bin/python" -m pytest tests -q -p no:cacheprovider
