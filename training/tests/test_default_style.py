"""The model's default style: chosen by gdp_train.default_style's rule, written into the config, and
what the Rust runtime animates with when no --style is given."""

import json
import math
import subprocess

import numpy as np
import pytest
import torch

from gdp_train.default_style import choose, write_default_style
from gdp_train.features import gdp_binary
from gdp_train.model import GdpNet, GdpNetConfig, load_gdpnet, save_gdpnet


def row(closure: float, r: float, silence: float) -> dict:
    return {"closure_rate": closure, "openness_correlation": r, "silence_gap_mm": silence}


def test_the_best_lip_sync_among_the_styles_whose_mouth_rests_wins():
    rows = {
        "S00": row(0.93, 0.73, 0.18),
        "S05": row(0.92, 0.80, 0.12),  # 1.72
        "S07": row(0.93, 0.79, 0.14),  # 1.72 - 0.01 lower
        "S09": row(0.99, 0.90, 0.70),  # best lip sync, but the jaw hangs in silence
    }
    assert choose(rows) == "S05"


def test_without_a_resting_style_the_quietest_mouth_wins_and_unmeasured_silence_counts_as_resting():
    assert choose({"S00": row(0.93, 0.73, 2.3), "S05": row(0.94, 0.78, 5.3)}) == "S00"
    assert choose({"S00": row(0.93, 0.73, math.nan), "S05": row(0.94, 0.78, math.nan)}) == "S05"
    with pytest.raises(ValueError):
        choose({})


def test_config_json_leaves_the_field_out_when_unset_and_round_trips_it():
    cfg = GdpNetConfig(feature_dim=4, subject_names=["S00", "S01"], num_vertices=3)
    assert "default_style" not in json.loads(cfg.to_json()) and cfg.default_style_index == 0
    cfg.default_style = "S01"
    assert GdpNetConfig.from_json(cfg.to_json()) == cfg and cfg.default_style_index == 1
    cfg.default_style = "S07"
    with pytest.raises(ValueError, match="'S07' is not one of the subjects"):
        cfg.default_style_index


def animate(tmp_path, model, *style: str) -> np.ndarray:
    out = tmp_path / f"anim{'_'.join(style) or '_none'}.npy"
    subprocess.run(
        [str(gdp_binary()), "animate", "--features", str(tmp_path / "feats.npy"), "--features-fps", "60"]
        + ["--model", str(model), "--template", str(tmp_path / "four.obj"), "--out", str(out)]
        + (["--style", *style] if style else []),
        check=True,
        capture_output=True,
    )
    return np.load(out)


def test_rust_animates_in_the_written_default_style_when_none_is_asked_for(tmp_path):
    torch.manual_seed(5)
    cfg = GdpNetConfig(
        feature_dim=6, subject_names=["S00", "S01", "S02"], num_vertices=4, front_end="precomputed", feature_fps=60.0
    )
    model = GdpNet(cfg).eval()
    with torch.no_grad():
        model.input_norm.running_var.uniform_(0.5, 2.0)
    path = tmp_path / "styled.safetensors"
    save_gdpnet(model, str(path))
    np.save(tmp_path / "feats.npy", np.random.default_rng(1).standard_normal((30, 6)).astype(np.float32))
    (tmp_path / "four.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\n")
    assert np.array_equal(animate(tmp_path, path), animate(tmp_path, path, "S00"))  # no field: subject 0

    with pytest.raises(ValueError, match="no training subject 'S09'"):
        write_default_style(path, "S09")
    write_default_style(path, "S02")
    assert load_gdpnet(str(path)).cfg.default_style == "S02"
    info = subprocess.run([str(gdp_binary()), "info", "--model", str(path)], check=True, capture_output=True, text=True)
    assert json.loads(info.stdout)["default_style"] == "S02"
    default = animate(tmp_path, path)
    assert np.array_equal(default, animate(tmp_path, path, "S02"))
    assert np.array_equal(default, animate(tmp_path, path, "default"))
    assert np.abs(default - animate(tmp_path, path, "S00")).max() > 1e-4
