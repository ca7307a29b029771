#!/usr/bin/env bash
# Installs what tests/gltf_check.rs needs: the npm packages pinned in package-lock.json
# (Khronos glTF-Validator, Babylon.js and its loaders, playwright-core, meshoptimizer's decoder
# for Babylon, gltfpack as a peer) and Debian's Chromium.
# Safe to run again: it does only what is missing.
set -euo pipefail
cd "$(dirname "$0")"
if ! command -v node >/dev/null 2>&1; then
  echo "gltf-check: node is not installed; the glTF check will be skipped" >&2
  exit 0
fi
if [ ! -d node_modules/gltf-validator ] || [ ! -d node_modules/babylonjs-loaders ] || [ ! -d node_modules/playwright-core ] \
  || [ ! -d node_modules/meshoptimizer ] || [ ! -d node_modules/gltfpack ]; then
  npm ci --no-audit --no-fund --loglevel=error
fi
if [ ! -x "${CHROMIUM:-/usr/bin/chromium}" ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
  else
    echo "gltf-check: Chromium is missing and cannot be installed here (needs root and apt-get)" >&2
  fi
fi
