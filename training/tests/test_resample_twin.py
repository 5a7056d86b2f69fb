"""The trainer's one resampler (`audio_io.resample_fft`, which the corpus tools use for espeak-ng's
22.05 kHz speech and for real clips) against the Rust front-end's (`gdp features` on a WAV at any
rate, Kaiser sinc), compared where a model sees them: the Whisper features of the same speech.

Measured on the fox clip taken to 22.05 kHz: the features of the two 16 kHz versions differ by
3.8 % of their norm (relative L2; the 16 -> 22.05 -> 16 kHz round trip through `resample_fft`
alone: 0.15 %), the difference of the two resamplers' pass bands near 8 kHz. Bound: 5 %. Measured
for a delay in the Python path: 1 sample 3.85 % (the features' 10 ms hop hides it), 8 samples
(0.5 ms) 5.7 %, 40 samples 18 %."""

import subprocess

import numpy as np

from gdp_train.audio_io import read_wav_mono, resample_fft, write_wav
from gdp_train.features import ROOT, gdp_binary


def features(wav, out):
    subprocess.run([str(gdp_binary()), "features", str(wav), "--out", str(out)], check=True, capture_output=True)
    return np.load(out)


def relative(a, b):
    return float(np.linalg.norm(a - b) / np.linalg.norm(a))


def test_python_and_rust_resamplers_give_the_same_features(tmp_path):
    x, rate = read_wav_mono(ROOT / "tests/data/speech/espeak_fox_16k.wav")
    assert rate == 16000
    x22 = resample_fft(x, 16000, 22050)
    write_wav(tmp_path / "at22k.wav", x22, 22050)
    write_wav(tmp_path / "python16k.wav", resample_fft(x22, 22050, 16000), 16000)
    rust = features(tmp_path / "at22k.wav", tmp_path / "rust.npy")
    python = features(tmp_path / "python16k.wav", tmp_path / "python.npy")
    assert rust.shape == python.shape, (rust.shape, python.shape)
    difference = relative(rust, python)
    print({"rust_vs_python_resampler_relative_l2": difference})
    assert difference <= 0.05, difference
    # The check can fail: half a millisecond of delay in the Python path is outside the bound.
    late = np.concatenate([np.zeros(8), resample_fft(x22, 22050, 16000)[:-8]])
    write_wav(tmp_path / "late.wav", late, 16000)
    assert relative(rust, features(tmp_path / "late.wav", tmp_path / "late.npy")) > 0.05
