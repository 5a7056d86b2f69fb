#!/usr/bin/env bash
# Runs every test: the Rust workspace (headless) and the Python trainer's pytest suite.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
bash scripts/install-system-packages.sh
venv="$(bash scripts/python-env.sh)"
export NODEVICE_SELECT=1
# The clients that open our files (glTF validator, Blender) are part of the tests, not optional.
NODE_PATH="$(bash scripts/install-gltf-validator.sh)"
export NODE_PATH GDP_REQUIRE_CLIENTS=1
cargo test --workspace
(cd training && "$venv/bin/python" -m pytest -q)
