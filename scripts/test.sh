#!/usr/bin/env bash
# Runs every test: the Rust workspace (headless, every test binary even when one fails, in a temporary
# folder of their own that they must leave empty), rustfmt and
# clippy (warnings are errors), the Python trainer's lint and format check (ruff,
# training/pyproject.toml) and its pytest suite, then says what failed and what did not run. Exits
# non-zero if anything failed.
#
#   bash scripts/test.sh          # everything (what CI runs)
#   bash scripts/test.sh --fast   # the local loop: lints, Rust unit tests and the architecture
#                                 # check, pytest without the tests marked slow (conftest.py)
set -uo pipefail
fast=0
case "${1:-}" in
  --fast) fast=1 ;;
  "") ;;
  *) echo "usage: bash scripts/test.sh [--fast]" >&2; exit 2 ;;
esac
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
(cargo fmt --all -- --check && cargo clippy -q --workspace --all-targets -- -D warnings) 2>&1 | tee "$log/lint.txt"
lint_rc=${PIPESTATUS[0]}
# The Rust tests get a temporary folder of their own: whatever they leave in it is a test that does
# not clean up after itself (gdp_core::testing::Scratch does), and fails the run.
rust_tmp="$(mktemp -d)"
if [ "$fast" -eq 1 ]; then
  TMPDIR="$rust_tmp" cargo test --workspace --no-fail-fast --lib --bins --test architecture 2>&1 | tee "$log/cargo.txt"
else
  TMPDIR="$rust_tmp" cargo test --workspace --no-fail-fast 2>&1 | tee "$log/cargo.txt"
fi
cargo_rc=${PIPESTATUS[0]}
left_rc=0
if [ -n "$(ls -A "$rust_tmp")" ]; then
  left_rc=1
else
  rmdir "$rust_tmp"
fi
(cd training && "$venv/bin/ruff" check . && "$venv/bin/ruff" format --check .) 2>&1 | tee "$log/ruff.txt"
ruff_rc=${PIPESTATUS[0]}
pytest_args=(-q -rs)
[ "$fast" -eq 1 ] && pytest_args+=(-m "not slow")
(cd training && "$venv/bin/python" -m pytest "${pytest_args[@]}") 2>&1 | tee "$log/pytest.txt"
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
[ "$left_rc" -ne 0 ] && echo "the Rust tests left files in their temporary folder $rust_tmp (use gdp_core::testing::Scratch):" && ls -A "$rust_tmp"
[ "$lint_rc" -ne 0 ] && echo "cargo fmt --check or clippy failed (exit $lint_rc): run 'cargo fmt --all' and 'cargo clippy --workspace --all-targets'"
[ "$ruff_rc" -ne 0 ] && echo "ruff failed (exit $ruff_rc): run 'ruff check --fix' and 'ruff format' in training/"
[ "$pytest_rc" -ne 0 ] && echo "pytest failed (exit $pytest_rc)" && grep -E '^(FAILED|ERROR) ' "$log/pytest.txt"
if [ "$cargo_rc" -ne 0 ] || [ "$left_rc" -ne 0 ] || [ "$lint_rc" -ne 0 ] || [ "$ruff_rc" -ne 0 ] || [ "$pytest_rc" -ne 0 ]; then
  exit 1
fi
[ "$fast" -eq 1 ] && echo "fast checks passed (integration tests and slow pytest cases not run: bash scripts/test.sh runs them)" && exit 0
echo "all tests passed"
