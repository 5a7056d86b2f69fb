#!/usr/bin/env bash
# Runs every test: the Rust workspace (headless, every test binary even when one fails), the
# Python trainer's lint and format check (ruff, training/pyproject.toml) and its pytest suite, then
# says what failed and what did not run. Exits non-zero if anything failed.
set -uo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
set -e
bash scripts/install-system-packages.sh
venv="$(bash scripts/python-env.sh)"
export NODEVICE_SELECT=1
# The clients that open our files (glTF validator, Blender) are part of the tests, not optional.
NODE_PATH="$(bash scripts/install-gltf-validator.sh)"
export NODE_PATH GDP_REQUIRE_CLIENTS=1
set +e
log="$(mktemp -d)"
echo "CPU: $(lscpu | sed -n 's/^Model name: *//p'); kernel paths: $(cargo run -q -p gdp-cli -- kernels --names 2>/dev/null | tr '\n' ' ')"
cargo test --workspace --no-fail-fast 2>&1 | tee "$log/cargo.txt"
cargo_rc=${PIPESTATUS[0]}
(cd training && "$venv/bin/ruff" check . && "$venv/bin/ruff" format --check .) 2>&1 | tee "$log/ruff.txt"
ruff_rc=${PIPESTATUS[0]}
(cd training && "$venv/bin/python" -m pytest -q -rs) 2>&1 | tee "$log/pytest.txt"
pytest_rc=${PIPESTATUS[0]}

echo
echo "== summary =="
grep -E '^not run: ' "$log/cargo.txt" | sort -u
echo "Rust checks not run on this machine: $(grep -E '^not run: ' "$log/cargo.txt" | sort -u | wc -l)"
grep -E '^SKIPPED' "$log/pytest.txt" || true
if [ "$cargo_rc" -ne 0 ]; then
  echo "cargo test failed (exit $cargo_rc):"
  grep -E '^test .* FAILED$|^error' "$log/cargo.txt" | sort -u
fi
[ "$ruff_rc" -ne 0 ] && echo "ruff failed (exit $ruff_rc): run 'ruff check --fix' and 'ruff format' in training/"
[ "$pytest_rc" -ne 0 ] && echo "pytest failed (exit $pytest_rc)" && grep -E '^(FAILED|ERROR) ' "$log/pytest.txt"
if [ "$cargo_rc" -ne 0 ] || [ "$ruff_rc" -ne 0 ] || [ "$pytest_rc" -ne 0 ]; then
  exit 1
fi
echo "all tests passed"
