#!/usr/bin/env bash
# Creates .venv-peers at the repository root with the pinned peers (peers/requirements.txt),
# unless it is already there and complete. pymeshlab's wheel is about 106 MB: installed once,
# reused after. Exit codes: 0 ready; 3 no usable python3 or the install failed.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$root/.venv-peers"
requirements="$root/peers/requirements.txt"
python="${PYTHON:-python3}"

if [ -x "$venv/bin/python" ] && "$venv/bin/python" -c "import numpy, fast_simplification, pymeshlab, meshoptimizer" 2>/dev/null; then
    echo "peers: $venv is ready"
    exit 0
fi

if ! command -v "$python" >/dev/null 2>&1; then
    echo "peers: no $python found; install Python 3.9 or newer (e.g. apt-get install python3 python3-venv)" >&2
    exit 3
fi
if ! "$python" -c 'import sys; sys.exit(sys.version_info < (3, 9))'; then
    echo "peers: $("$python" --version 2>&1) is too old; Python 3.9 or newer is needed" >&2
    exit 3
fi
if ! "$python" -m venv "$venv"; then
    echo "peers: '$python -m venv' failed; on Debian install python3-venv" >&2
    exit 3
fi
if ! "$venv/bin/pip" install --disable-pip-version-check -q -r "$requirements"; then
    echo "peers: installing $requirements into $venv failed" >&2
    exit 3
fi
echo "peers: $venv is ready"
