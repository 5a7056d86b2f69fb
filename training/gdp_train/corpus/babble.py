"""Makes assets/noise/babble.wav: six TTS voices (4 flite, 2 espeak-ng) saying different sentences
at once, 8 s at 16 kHz, for the NoiseInjector's babble noise. Deterministic.

    python -m gdp_train.corpus.babble
"""

from __future__ import annotations

import subprocess
import tempfile
import wave
from pathlib import Path

import numpy as np

from .rig import ROOT
from .sentences import make_sentences

OUT = ROOT / "assets/noise/babble.wav"
SECONDS = 8.0
RATE = 16000


def read_wav(path: Path) -> np.ndarray:
    with wave.open(str(path)) as w:
        x = np.frombuffer(w.readframes(w.getnframes()), dtype="<i2").astype(np.float32) / 32768.0
        rate = w.getframerate()
    if rate != RATE:  # espeak-ng speaks at 22.05 kHz: linear interpolation is enough for noise
        t = np.arange(int(len(x) * RATE / rate)) * rate / RATE
        x = np.interp(t, np.arange(len(x)), x).astype(np.float32)
    return x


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
                track = np.concatenate([track, read_wav(wav)])
                k += 1
            start = (i * 4321) % RATE  # stagger the voices
            track = np.roll(track[:n], start)
            mix += track / (np.sqrt(np.mean(track**2)) + 1e-9)
    mix *= 0.25 / np.abs(mix).max()
    OUT.parent.mkdir(parents=True, exist_ok=True)
    with wave.open(str(OUT), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(RATE)
        w.writeframes((mix * 32767).astype("<i2").tobytes())
    print(f"{OUT}: {SECONDS} s, {len(voices)} voices")


if __name__ == "__main__":
    main()
