"""Rest clips: no speech at all (digital silence, or low room noise), with the teacher's rest target
(one pause: the lips relax to closed). A character waiting to speak should rest its lips; a network
that has only heard speech hangs its jaw half open in silence (regression to the mean).

    python -m gdp_train.corpus.rests --corpus ../data/corpus-many --clips 48      # training sequences
    python -m gdp_train.corpus.rests --out ../data/rest-test --clips 12 --seed 1  # a scored set

Room noise is white noise shaped towards low frequencies (a one-pole low-pass, as hum and ventilation
are), scaled to an RMS level between -60 and -40 dBFS; one clip in four is digital silence. With
`--corpus`, each clip goes to one training subject (round robin), spoken in its style; with `--out`,
the clips form a real-speech-layout set (subject "real") that `gdp_train.evaluate --lipsync` scores
by its rest gap.

Shapes: audio [S] float32 @ 16 kHz; per sequence verts.npy [T, N, 3], weights.npy [T, K], phones.tsv.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from ..audio_io import write_wav
from .real_speech import write_real_corpus
from .real_voices import add_aligned

RATE = 16000
LEVELS_DBFS = (-60.0, -40.0)
SECONDS = (2.0, 5.0)
LOWPASS_POLE = 0.95


def rest_audio(rng: np.random.Generator, seconds: float, level_dbfs: float | None) -> np.ndarray:
    """[S]: digital silence (level None) or low-frequency room noise at `level_dbfs` RMS."""
    n = int(seconds * RATE)
    if level_dbfs is None:
        return np.zeros(n, dtype=np.float32)
    white = rng.normal(0.0, 1.0, n)
    shaped = np.empty(n)
    acc = 0.0
    for i, v in enumerate(white):  # one-pole low-pass: y[i] = a y[i-1] + (1 - a) x[i]
        acc = LOWPASS_POLE * acc + (1 - LOWPASS_POLE) * v
        shaped[i] = acc
    shaped *= 10 ** (level_dbfs / 20) / np.sqrt(np.mean(shaped**2))
    return shaped.astype(np.float32)


def make_clips(folder: Path, clips: int, seed: int) -> list[tuple[Path, list[tuple[str, float, float]], str]]:
    """(wav, phones, kind) of `clips` rest clips written under `folder`."""
    rng = np.random.default_rng(seed)
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for k in range(clips):
        seconds = float(rng.uniform(*SECONDS))
        level = None if k % 4 == 0 else float(rng.uniform(*LEVELS_DBFS))
        wav = folder / f"{seed}_{k:03d}.wav"
        write_wav(wav, rest_audio(rng, seconds, level), RATE)
        out.append(
            (wav, [("pau", 0.0, seconds)], "digital silence" if level is None else f"room noise {level:.0f} dBFS")
        )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    target = ap.add_mutually_exclusive_group(required=True)
    target.add_argument("--corpus", type=Path, help="add the clips to this generated corpus's training subjects")
    target.add_argument("--out", type=Path, help="write a scored rest set (real-speech layout) here")
    ap.add_argument("--clips", type=int, default=48)
    ap.add_argument("--seed", type=int, default=0, help="training sets and scored sets should differ")
    args = ap.parse_args()
    if args.corpus:
        with tempfile.TemporaryDirectory() as tmp:
            clips = make_clips(Path(tmp), args.clips, args.seed)
            add_aligned(args.corpus, [(wav, "", phones, False) for wav, phones, _ in clips], 1, "rests", source="rest")
        print(f"{args.corpus}: added {len(clips)} rest clips")
    else:
        clips = make_clips(args.out / "audio", args.clips, args.seed)
        write_real_corpus(args.out, [(wav, phones, {"speaker": kind}) for wav, phones, kind in clips])
        print(f"{args.out}: {len(clips)} rest clips")


if __name__ == "__main__":
    main()
