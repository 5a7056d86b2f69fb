"""The multilingual front-end: Whisper base's encoder in gdp-core against ctranslate2 on the same
model.bin, on every kernel path, and the front-end refusing another model's weights."""

import subprocess

import numpy as np

from gdp_train.features import gdp_binary
from gdp_train.whisper_golden import CLIP, ct2_encode, read_wav_16k
from gdp_train.whisper_mel import whisper_log_mel
from gdp_train.whisper_convert import encoder_weights


def test_base_encoder_matches_ctranslate2(tmp_path, kernel_path):
    weights = encoder_weights("whisper-base")
    out = tmp_path / "f.npy"
    subprocess.run(
        [
            str(gdp_binary()),
            "features",
            str(CLIP),
            "--front-end",
            "whisper-base",
            "--whisper",
            str(weights),
            "-o",
            str(out),
        ],
        check=True,
        capture_output=True,
        env=kernel_path,
    )
    ours = np.load(out)
    ref = ct2_encode(whisper_log_mel(read_wav_16k(CLIP)), model_name="whisper-base")
    assert ours.shape == ref.shape == (255, 512)
    cos = (ours * ref).sum(1) / (np.linalg.norm(ours, axis=1) * np.linalg.norm(ref, axis=1))
    err = np.abs(ours - ref).max() / np.abs(ref).max()
    print(f"{kernel_path['GDP_KERNELS']}: min per-frame cosine {cos.min():.7f}, max abs error {err:.2e} of the largest")
    # Measured on Zen 3 (gemm, avx2-f32, avx2-f16): cosine 0.9999998, 8.5e-6. The amx path's bf16
    # tiles are held to the bound of tiny.en's (whisper_parity.rs): cosine 0.998.
    if kernel_path["GDP_KERNELS"] == "amx":
        assert cos.min() >= 0.998
    else:
        assert cos.min() >= 0.9999 and err < 1e-4


def test_a_front_end_refuses_another_models_weights(tmp_path):
    run = subprocess.run(
        [
            str(gdp_binary()),
            "features",
            str(CLIP),
            "--front-end",
            "whisper-tiny.en",
            "--whisper",
            str(encoder_weights("whisper-base")),
            "-o",
            str(tmp_path / "f.npy"),
        ],
        capture_output=True,
        text=True,
        env={"RUST_BACKTRACE": "0"},
    )
    assert run.returncode != 0
    assert "these are whisper-base's encoder weights" in run.stderr and "whisper-tiny.en" in run.stderr
    assert not (tmp_path / "f.npy").exists()
