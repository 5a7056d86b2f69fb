"""Golden Whisper front-end outputs for gdp-core's parity test, from the reference stack: the
log-mel computed as openai-whisper's `log_mel_spectrogram` does (torch.stft + librosa-style Slaney
filters, `whisper_mel.py`), and the encoder run by PyPI
`ctranslate2` on the same `model.bin` the Rust weights were converted from.

    python -m gdp_train.whisper_golden     # writes tests/data/whisper/espeak_fox_golden.safetensors
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from .audio_io import read_wav_mono
from .whisper_mel import whisper_log_mel

ROOT = Path(__file__).resolve().parents[2]
CLIP = ROOT / "tests/data/speech/espeak_fox_16k.wav"
OUT = ROOT / "tests/data/whisper/espeak_fox_golden.safetensors"


def read_wav_16k(path: Path) -> np.ndarray:
    """A 16 kHz WAV's samples, as Whisper takes them (no resampling here: the goldens' clip is 16 kHz)."""
    x, rate = read_wav_mono(path)
    if rate != 16000:
        raise ValueError(f"{path}: expected 16 kHz, got {rate} Hz")
    return x


def ct2_encode(mel: np.ndarray, threads: int = 2, model_name: str = "whisper-tiny.en") -> np.ndarray:
    """[80, T] -> [ceil(T/2), d_model] with ctranslate2 on Whisper `model_name` (`whisper_models`)."""
    import ctranslate2

    from .whisper_models import model_dir

    model = ctranslate2.models.Whisper(
        str(model_dir(model_name)), device="cpu", compute_type="float32", intra_threads=threads
    )
    out = model.encode(ctranslate2.StorageView.from_array(np.ascontiguousarray(mel[None])), to_cpu=True)
    return np.array(out)[0]


def write_golden(out: Path = OUT) -> Path:
    from safetensors.numpy import save_file

    mel = whisper_log_mel(read_wav_16k(CLIP))
    feats = ct2_encode(mel)
    out.parent.mkdir(parents=True, exist_ok=True)
    save_file({"mel": np.ascontiguousarray(mel), "features": np.ascontiguousarray(feats.astype(np.float32))}, str(out))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=OUT)
    print(write_golden(ap.parse_args().out))


if __name__ == "__main__":
    main()
