"""Makes assets/noise/babble.wav: six TTS voices (4 flite, 2 espeak-ng) saying different sentences
at once, 8 s at 16 kHz, for the NoiseInjector's babble noise. Deterministic.

    python -m gdp_train.corpus.babble
"""

from __future__ import annotations

import subprocess
import tempfile
from pathlib import Path

import numpy as np

from ..audio_io import read_wav_mono, resample_fft, write_wav
from .rig import ROOT
from .sentences import make_sentences

OUT = ROOT / "assets/noise/babble.wav"
SECONDS = 8.0
RATE = 16000


def main() -> None:
    texts = make_sentences(18, seed=1234)
    voices = [["flite", "-voice", v] for v in ("slt", "rms", "awb", "kal16")] + [
        ["espeak-ng", "-v", v] for v in ("en-us", "en-gb")
    ]
    n = int(SECONDS * RATE)
    mix = np.zeros(n, np.float32)
    with tempfile.TemporaryDirectory() as tmp:
        for i, voice in enumerate(voices):
            track = np.zeros(0, np.float32)
            k = 0
            while len(track) < n:
                wav = Path(tmp) / f"{i}_{k}.wav"
                text = texts[(3 * i + k) % len(texts)]
                cmd = voice + (["-t", text, "-o", str(wav)] if voice[0] == "flite" else ["-w", str(wav), text])
                subprocess.run(cmd, check=True, capture_output=True)
                track = np.concatenate([track, resample_fft(*read_wav_mono(wav), RATE)])  # espeak-ng: 22.05 kHz
                k += 1
            start = (i * 4321) % RATE  # stagger the voices
            track = np.roll(track[:n], start)
            mix += track / (np.sqrt(np.mean(track**2)) + 1e-9)
    mix *= 0.25 / np.abs(mix).max()
    OUT.parent.mkdir(parents=True, exist_ok=True)
    write_wav(OUT, mix, RATE)
    print(f"{OUT}: {SECONDS} s, {len(voices)} voices")


if __name__ == "__main__":
    main()
