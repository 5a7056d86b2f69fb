"""The smoke corpus, a few training steps on it, and the export: the Rust CLI animating with the
exported weights must reproduce PyTorch's forward pass to 1e-4."""

import json
import subprocess
import tomllib

import numpy as np
import torch

from gdp_train.corpus import generate
from gdp_train.data import window_index
from gdp_train.features import ROOT, cache_path, gdp_binary, resample
from gdp_train.model import load_gdpnet
from gdp_train.train import train


def test_smoke_corpus_has_the_vocaset_layout(smoke):
    meta = json.loads((smoke / "subjects.json").read_text())
    assert [s["split"] for s in meta["subjects"]] == ["train", "val"]
    seq = smoke / "S00" / "sequences" / "000"
    verts, weights = np.load(seq / "verts.npy"), np.load(seq / "weights.npy")
    assert verts.dtype == np.float32 and verts.shape[1:] == (468, 3)
    assert weights.shape == (len(verts), len(meta["shape_names"]))
    phones = (seq / "phones.tsv").read_text().splitlines()
    assert phones[0] == "phone\tstart_s\tend_s" and len(phones) > 10
    duration = float(phones[-1].split("\t")[2])
    assert abs(len(verts) / 60.0 - duration) < 1 / 60 + 1e-6
    # Deterministic from the seed.
    again = smoke.parent / "again"
    generate.generate(again, seed=0, subjects=2, per_subject=2)
    assert np.array_equal(np.load(again / "S00" / "sequences" / "000" / "verts.npy"), verts)


def test_training_steps_export_and_rust_parity(smoke, tmp_path):
    cfg = tomllib.loads((ROOT / "training/configs/default.toml").read_text())
    cfg["train"]["epochs"] = 1
    model_path = tmp_path / "smoke.safetensors"
    report = train(smoke, cfg, model_path)
    assert np.isfinite(report["best_val_mm"])

    seq = smoke / "S01" / "sequences" / "000"
    out = tmp_path / "anim.npy"
    subprocess.run(
        [
            str(gdp_binary()),
            "animate",
            str(seq / "audio.wav"),
            "--model",
            str(model_path),
            "--template",
            str(ROOT / "assets/face/mediapipe_face.obj"),
            "--style",
            "S00",
            "--out",
            str(out),
        ],
        check=True,
    )
    rust = np.load(out)
    template = np.array(
        [
            [float(t) for t in line.split()[1:4]]
            for line in (ROOT / "assets/face/mediapipe_face.obj").read_text().splitlines()
            if line.startswith("v ")
        ],
        np.float32,
    )

    model = load_gdpnet(str(model_path))
    feats = resample(np.load(cache_path(seq / "audio.wav", "whisper-tiny.en")), 50.0, 60.0)
    windows = torch.from_numpy(feats[window_index(len(feats), 16)])
    style = torch.zeros(len(windows), 1)
    style[:, 0] = 1.0
    with torch.no_grad():
        torch_disp = model(windows, style).numpy().reshape(len(windows), -1, 3)
    assert rust.shape == torch_disp.shape
    err = np.abs((rust - template[None]) - torch_disp).max()
    assert err <= 1e-4, f"Rust vs PyTorch: max abs error {err}"
