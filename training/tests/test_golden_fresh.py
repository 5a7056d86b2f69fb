"""The committed golden files in tests/data/gdpnet must equal what gdp_train.golden writes now."""

from pathlib import Path

import torch
from safetensors.torch import load_file

from gdp_train import golden
from gdp_train.model import load_gdpnet

COMMITTED = Path(__file__).resolve().parents[2] / "tests/data/gdpnet"


def test_committed_golden_files_are_fresh(tmp_path):
    for fresh in golden.write_all(tmp_path):
        committed = COMMITTED / fresh.name
        assert committed.exists(), f"{committed} missing: run python -m gdp_train.golden"
        a, b = load_file(str(fresh)), load_file(str(committed))
        assert a.keys() == b.keys(), f"{fresh.name}: tensor names changed; rerun python -m gdp_train.golden"
        for k in a:
            assert torch.equal(a[k], b[k]), f"{fresh.name}:{k} is stale; rerun python -m gdp_train.golden"


def test_saved_model_round_trips_through_safetensors(tmp_path):
    model, io = golden.make_variant("gdpnet", True, True, seed=3)
    path = tmp_path / "m.safetensors"
    from gdp_train.model import save_gdpnet

    save_gdpnet(model, str(path))
    back = load_gdpnet(str(path))
    with torch.no_grad():
        out = back(io["windows"], io["style"].expand(io["windows"].shape[0], -1))
    assert torch.allclose(out, io["expected"], atol=1e-6)
