"""Faster speech in training: the real training voices said again at a higher rate (pitch kept), the
phone times scaled to match, the teacher driven on the scaled phones. Real read speech runs faster
than the training voices (the score sets' 11-13 phones a second against the corpus's ~10), and the
network's misses are its shortest p/b/m (under 50 ms: 84-87 % closed on held-out voices, against 94 %
and more from 80 ms); speed perturbation is the usual remedy in speech recognition.

    cp -a ../data/corpus-many ../data/corpus-tempo   # the corpus without it stays as it is
    python -m gdp_train.corpus.tempo --corpus ../data/corpus-tempo --rate 1.25 [0.9 ...]

Each training clip of `--dataset` (its validation subjects' clips are left alone) is added once more
per rate, to one training subject (round robin, as `real_voices` adds clips), as
`tempo_<clip>_x<rate>` with source.txt "tempo:<dataset>". A rate below 1 says the clips slower. The time stretch is ffmpeg's `atempo` (WSOLA: the voice keeps its
pitch and formants, only its rate changes), so a phone of d seconds lasts d / rate. WSOLA also delays
the speech a little (6-14 ms at 1.25, measured on the training clips), so each clip's delay is
measured, by the lag that best lines up the loudness envelopes of the two recordings, and the phones
are moved by it.

Shapes: audio [S] float32; phones [(phone, start_s, end_s)].
"""

from __future__ import annotations

import argparse
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from ..audio_io import read_audio_mono
from .alignments import read_phones_tsv
from .layout import read_subjects
from .real_voices import add_aligned, summary_markdown

RATES = (0.5, 2.0)  # one atempo stage's range; beyond it the stretch is not one WSOLA pass
ENVELOPE_HOP_S = 0.005
ENVELOPE_WINDOW_S = 0.010
MAX_LAG_S = 0.03
LAG_STEP_S = 0.002
MIN_ENVELOPE_R = 0.8  # a stretch whose loudness does not follow the original's is refused


def stretch_audio(src: Path, dst: Path, rate: float) -> None:
    """Writes `src` said `rate` times faster (pitch kept) to the 16-bit wav `dst`, at src's own rate."""
    if not RATES[0] <= rate <= RATES[1]:
        raise ValueError(f"tempo rate {rate}: must be within {RATES[0]}-{RATES[1]}")
    run = subprocess.run(
        [
            "ffmpeg",
            "-v",
            "error",
            "-y",
            "-i",
            str(src),
            "-ac",
            "1",
            "-filter:a",
            f"atempo={rate}",
            "-c:a",
            "pcm_s16le",
            str(dst),
        ],
        capture_output=True,
        text=True,
    )
    if run.returncode != 0:
        raise ValueError(f"{src}: ffmpeg could not stretch it ({run.stderr.strip()})")


def log_envelope(x: np.ndarray, hz: int, times_s: np.ndarray) -> np.ndarray:
    """Log RMS of `x` [S] over ENVELOPE_WINDOW_S from each time, in the shape of `times_s` (any)."""
    energy = np.concatenate([[0.0], np.cumsum(x.astype(np.float64) ** 2)])
    start = np.clip((times_s * hz).astype(int), 0, len(x))
    end = np.clip(start + int(ENVELOPE_WINDOW_S * hz), 0, len(x))
    return np.log((energy[end] - energy[start]) / np.maximum(end - start, 1) + 1e-10)


def stretch_lag_s(original: np.ndarray, original_hz: int, fast: np.ndarray, fast_hz: int, rate: float) -> float:
    """How much later than t / rate the `fast` recording says what `original` says at t: the lag within
    ±MAX_LAG_S whose loudness envelopes correlate best. Raises when even the best lag correlates below
    MIN_ENVELOPE_R (the stretch did not keep the speech)."""
    times = np.arange(0.0, len(fast) / fast_hz - MAX_LAG_S - ENVELOPE_WINDOW_S, ENVELOPE_HOP_S)
    reference = log_envelope(original, original_hz, times * rate)
    lags = np.arange(-MAX_LAG_S, MAX_LAG_S + 1e-9, LAG_STEP_S)
    shifted = log_envelope(fast, fast_hz, times[None, :] + lags[:, None])  # [lags, times], one pass over `fast`
    r = [np.corrcoef(envelope, reference)[0, 1] for envelope in shifted]
    best = int(np.nanargmax(r))
    if not r[best] >= MIN_ENVELOPE_R:
        raise ValueError(f"the {rate:g}x stretch does not follow the original (envelope r {r[best]:.2f})")
    return float(lags[best])


def scale_phones(
    phones: list[tuple[str, float, float]], rate: float, lag_s: float = 0.0
) -> list[tuple[str, float, float]]:
    """The phones of the same speech said `rate` times faster and `lag_s` later: t -> t / rate + lag_s,
    the first phone still starting at 0 (a lead-in pause stretched or shrunk to meet it)."""
    moved = [(p, s / rate + lag_s, e / rate + lag_s) for p, s, e in phones]
    if moved:
        p, _, e = moved[0]
        moved[0] = (p, 0.0, e)
    return moved


def training_clips(corpus: Path, dataset: str) -> list[Path]:
    """The sequence folders of `dataset`'s clips spoken by training subjects (one folder per clip)."""
    meta = read_subjects(corpus)
    voices = meta.get("real_voices", {}).get(dataset)
    if voices is None:
        raise ValueError(
            f"{corpus}: no real voices from {dataset!r} (has: {', '.join(meta.get('real_voices', {})) or 'none'})"
        )
    split = {s["name"]: s["split"] for s in meta["subjects"]}
    folders = []
    for clip in voices["clips"]:
        name = next((n for n in clip["subjects"] if split.get(n) == "train"), None)
        if name is not None:
            folders.append(corpus / name / "sequences" / f"real_{Path(clip['clip']).stem}")
    return folders


def add_tempo(corpus: Path, dataset: str, rate: float) -> dict:
    """Adds every training clip of `dataset` said `rate` times faster; returns the corpus's metadata."""
    folders = training_clips(corpus, dataset)
    if not folders:
        raise ValueError(f"{corpus}: {dataset!r} has no clips spoken by training subjects")
    with tempfile.TemporaryDirectory() as tmp:
        clips, lags = [], []
        for folder in folders:
            audio = next(folder.glob("audio.*"), None)
            if audio is None:
                raise FileNotFoundError(f"{folder}: no audio file")
            fast = Path(tmp) / f"{folder.name.removeprefix('real_')}_x{rate:g}.wav"
            stretch_audio(audio, fast, rate)
            try:
                lag = stretch_lag_s(*read_audio_mono(audio), *read_audio_mono(fast), rate)
            except ValueError as e:
                raise ValueError(f"{audio}: {e}") from e
            text = (folder / "text.txt").read_text().strip()
            clips.append((fast, text, scale_phones(read_phones_tsv(folder / "phones.tsv"), rate, lag), False))
            lags.append(lag)
        print(
            f"stretch lag: median {np.median(lags) * 1000:.1f} ms, {np.min(lags) * 1000:.1f}-{np.max(lags) * 1000:.1f} ms"
        )
        return add_aligned(corpus, clips, 1, f"{dataset}@{rate:g}", source=f"tempo:{dataset}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--corpus", type=Path, required=True, help="a corpus with real voices (corpus.many_voices)")
    ap.add_argument("--dataset", default="real_speech_train", help="whose clips to say faster")
    ap.add_argument("--rate", type=float, nargs="+", default=[1.25], help="how many times faster (one or more)")
    args = ap.parse_args()
    if len(set(args.rate)) != len(args.rate):
        ap.error(f"--rate {' '.join(map(str, args.rate))}: a rate given twice would add the same clips twice")
    for rate in args.rate:
        add_tempo(args.corpus, args.dataset, rate)
    print(summary_markdown(args.corpus))


if __name__ == "__main__":
    main()
