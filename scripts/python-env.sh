#!/usr/bin/env bash
# Prints the path of the Python venv for training/requirements.txt, creating it when missing.
# The venv lives under ~/.cache, keyed by the requirements' hash, so reruns reuse it.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
req="$root/training/requirements.txt"
venv="${GDP_VENV:-$HOME/.cache/gdp-venv-$(sha256sum "$req" | cut -c1-12)}"
if [ ! -x "$venv/bin/python" ] || [ ! -f "$venv/.complete" ]; then
  echo "creating Python venv $venv (PyTorch is ~3 GB; a few minutes) ..." >&2
  rm -rf "$venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q --upgrade pip >&2
  "$venv/bin/pip" install -q -r "$req" >&2
  touch "$venv/.complete"
fi
echo "$venv"
