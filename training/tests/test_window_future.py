"""A GdpNet window that looks fewer frames ahead (`window_future_frames`): the trainer's windows,
the config's JSON and the Rust runtime agree."""

import json
import subprocess

import numpy as np
import torch

from gdp_train.data import window_index
from gdp_train.features import gdp_binary
from gdp_train.model import GdpNet, GdpNetConfig, load_gdpnet, save_gdpnet


def test_window_index_reaches_past_frames_back():
    idx = window_index(20, 16, past=14)
    assert idx[15].tolist() == list(range(1, 17))
    assert idx[19, 13:].tolist() == [18, 19, 19]
    assert (window_index(20, 16) == window_index(20, 16, past=8)).all()


def test_config_json_keeps_old_files_and_round_trips_the_field():
    centred = GdpNetConfig(feature_dim=4, subject_names=["S00"], num_vertices=3)
    assert "window_future_frames" not in json.loads(centred.to_json())
    assert centred.past_frames == 8
    ahead = GdpNetConfig(feature_dim=4, subject_names=["S00"], num_vertices=3, window_future_frames=1)
    assert GdpNetConfig.from_json(ahead.to_json()) == ahead
    assert ahead.past_frames == 14


def test_rust_animates_a_one_frame_ahead_window_as_pytorch(tmp_path):
    torch.manual_seed(3)
    cfg = GdpNetConfig(
        feature_dim=6,
        subject_names=["S00", "S01"],
        num_vertices=4,
        front_end="precomputed",
        feature_fps=60.0,
        window_future_frames=1,
    )
    model = GdpNet(cfg).eval()
    with torch.no_grad():
        model.input_norm.running_mean.normal_()
        model.input_norm.running_var.uniform_(0.5, 2.0)
    path = tmp_path / "ahead.safetensors"
    save_gdpnet(model, str(path))
    assert load_gdpnet(str(path)).cfg == cfg

    feats = np.random.default_rng(0).standard_normal((40, 6)).astype(np.float32)
    np.save(tmp_path / "feats.npy", feats)
    template = tmp_path / "four.obj"
    template.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\n")
    out = tmp_path / "anim.npy"
    subprocess.run(
        [
            str(gdp_binary()),
            "animate",
            "--features",
            str(tmp_path / "feats.npy"),
            "--features-fps",
            "60",
            "--model",
            str(path),
            "--template",
            str(template),
            "--style",
            "S01",
            "--out",
            str(out),
        ],
        check=True,
    )
    rust = np.load(out) - np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], np.float32)[None]

    style = torch.zeros(40, 2)
    style[:, 1] = 1.0
    with torch.no_grad():
        ref = model(torch.from_numpy(feats[window_index(40, 16, cfg.past_frames)]), style).numpy().reshape(40, 4, 3)
        centred = model(torch.from_numpy(feats[window_index(40, 16)]), style).numpy().reshape(40, 4, 3)
    assert np.abs(rust - ref).max() <= 1e-4
    # The test can tell the windows apart.
    assert np.abs(rust - centred).max() > 1e-3
