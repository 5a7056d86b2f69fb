"""The committed golden files in tests/data/gdpnet must equal what gdp_train.golden writes now,
up to float rounding (they were written on another CPU; see gdp_train.tensor_compare)."""

from pathlib import Path

import numpy as np
import pytest
import torch
from safetensors.torch import load_file

from gdp_train import golden
from gdp_train.model import load_gdpnet, save_gdpnet
from gdp_train.tensor_compare import assert_tensors_match, tensor_mismatch

COMMITTED = Path(__file__).resolve().parents[2] / "tests/data/gdpnet"


def test_committed_golden_files_are_fresh(tmp_path):
    for fresh in golden.write_all(tmp_path):
        committed = COMMITTED / fresh.name
        assert committed.exists(), f"{committed} missing: run python -m gdp_train.golden"
        assert_tensors_match(load_file(str(fresh)), load_file(str(committed)), fresh.name, "python -m gdp_train.golden")


@pytest.mark.parametrize("change", ["one value by 1e-3", "shape", "dtype", "integer"])
def test_freshness_check_still_catches_a_real_change(change):
    base = np.linspace(-2.0, 3.0, 24, dtype=np.float32).reshape(4, 6)
    if change == "one value by 1e-3":
        changed = base.copy()
        changed[2, 3] += 1e-3
        message = tensor_mismatch("x", torch.from_numpy(changed), torch.from_numpy(base))
        assert message and "(2, 3)" in message, message
    elif change == "shape":
        assert "shape" in tensor_mismatch("x", base.reshape(6, 4), base)
    elif change == "dtype":
        assert "dtype" in tensor_mismatch("x", base.astype(np.float64), base)
    else:
        ints = np.arange(10, dtype=np.int64)
        other = ints.copy()
        other[7] = 70
        assert "(7,)" in tensor_mismatch("x", other, ints)
    # Rounding noise of another CPU's kernels passes.
    noisy = base * (1 + 3e-7)
    assert tensor_mismatch("x", noisy.astype(np.float32), base) is None


def test_saved_model_round_trips_through_safetensors(tmp_path):
    model, io = golden.make_variant("gdpnet", True, True, seed=3)
    path = tmp_path / "m.safetensors"
    save_gdpnet(model, str(path))
    back = load_gdpnet(str(path))
    with torch.no_grad():
        out = back(io["windows"], io["style"].expand(io["windows"].shape[0], -1))
    assert torch.allclose(out, io["expected"], atol=1e-6)
