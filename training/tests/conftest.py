"""Fixtures shared by the trainer's tests."""

import pytest

from gdp_train.corpus import generate

# Fixtures that make a test slow (a corpus generated and trained on, or one run per kernel path):
# tests taking them are marked `slow`, left out by `scripts/test.sh --fast`.
SLOW_FIXTURES = {"smoke", "reports", "kernel_path", "f32_kernel_path"}


def pytest_collection_modifyitems(items):
    for item in items:
        if SLOW_FIXTURES & set(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.slow)


@pytest.fixture(scope="session")
def smoke(tmp_path_factory):
    """The smoke corpus: 2 subjects (S00 train, S01 val) x 2 clips of the MediaPipe rig."""
    out = tmp_path_factory.mktemp("smoke")
    generate.generate(out, seed=0, subjects=2, per_subject=2)
    return out


# The Rust kernel paths (`gdp kernels`): tests that compare the binary's output with another
# computation take the `kernel_path` fixture and run once per path, each path the CPU lacks skipped
# by name (pytest counts and lists skips with -rs).
KERNEL_PATHS = ["gemm", "avx2-f32", "avx2-f16", "avx512", "amx"]


@pytest.fixture(scope="session")
def kernel_paths_here() -> dict[str, str]:
    """`gdp kernels`: each path's line, by name."""
    import subprocess

    from gdp_train.features import gdp_binary

    out = subprocess.run([str(gdp_binary()), "kernels"], check=True, capture_output=True, text=True).stdout
    lines = {line.split()[0]: line for line in out.splitlines() if line.strip()}
    assert sorted(lines) == sorted(KERNEL_PATHS), f"gdp kernels lists {sorted(lines)}; this list {KERNEL_PATHS}"
    return lines


@pytest.fixture(params=KERNEL_PATHS)
def kernel_path(request, kernel_paths_here) -> dict[str, str]:
    """The environment that makes `gdp` compute on one kernel path (skipped where the CPU lacks it)."""
    import os

    line = kernel_paths_here[request.param]
    if "not on this CPU" in line:
        pytest.skip(f"not run: kernel path {line}")
    return {**os.environ, "GDP_KERNELS": request.param}


@pytest.fixture
def f32_kernel_path(kernel_path, request) -> dict[str, str]:
    """As `kernel_path`, for tests of f32 products against PyTorch's: the bf16 tiles round inputs
    to 8 bits and are checked against ctranslate2 on their own (whisper_parity.rs,
    bf16_tiles_stay_close_to_ctranslate2)."""
    if kernel_path["GDP_KERNELS"] == "amx":
        pytest.skip("not run: kernel path amx rounds to bf16; this test compares f32 products")
    return kernel_path
