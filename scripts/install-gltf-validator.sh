#!/usr/bin/env bash
# Installs the Khronos glTF validator (npm `gltf-validator`, Apache-2.0) under ~/.cache when missing
# and prints the node_modules folder to put in NODE_PATH. Needs node and npm (Debian `nodejs npm`).
set -euo pipefail
version="2.0.0-dev.3.10"
prefix="${GDP_NPM_PREFIX:-$HOME/.cache/gdp-npm}"
if [ ! -f "$prefix/node_modules/gltf-validator/package.json" ] || ! grep -q "\"version\": \"$version\"" "$prefix/node_modules/gltf-validator/package.json"; then
  mkdir -p "$prefix"
  npm install --silent --no-audit --no-fund --prefix "$prefix" "gltf-validator@$version" >&2
fi
echo "$prefix/node_modules"
