"""ctranslate2 peer for `gdp bench-front-end`: times Whisper tiny.en's encoder in ctranslate2 on
4 s and 60 s clips (mel from whisper_golden's reference code, timed separately), cut into the same
encoder windows as gdp-core (`EncoderWindow::starts`; `gdp bench-front-end` passes its window), and
prints one JSON line per configuration.

    python -m gdp_train.bench_ct2 --dir /tmp/b --secs 4,60 --threads 1,2 --window-mel 600 --overlap-mel 100
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from .audio_io import write_wav
from .whisper_golden import CLIP, read_wav_16k
from .whisper_mel import whisper_log_mel


def numbers(text: str) -> list[float]:
    return [float(x) for x in text.split(",") if x]


def window_count(t_mel: int, window: int, overlap: int) -> int:
    """How many encoder windows a clip of `t_mel` mel frames is cut into, as gdp_core's EncoderWindow."""
    return 1 if t_mel <= window else -(-(t_mel - overlap) // (window - overlap))


def window_length(t_mel: int, window: int, overlap: int) -> int:
    """Each window's length in mel frames, as gdp_core's EncoderWindow::length."""
    n = window_count(t_mel, window, overlap)
    if n == 1:
        return t_mel
    length = -(-(t_mel + (n - 1) * overlap) // n)
    return min(length + (length & 1), window)


def window_starts(t_mel: int, window: int, overlap: int) -> list[int]:
    """First mel frame of each encoder window, as gdp_core's EncoderWindow::starts: spread evenly,
    each rounded up to an even frame."""
    n = window_count(t_mel, window, overlap)
    if n == 1:
        return [0]
    span = t_mel - window_length(t_mel, window, overlap)
    return [s + (s & 1) for s in (-(-(k * span) // (n - 1)) for k in range(n))]


def main() -> None:
    import ctranslate2

    from .whisper_models import model_dir

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dir", type=Path, required=True)
    ap.add_argument("--secs", type=numbers, default=[4.0, 60.0])
    ap.add_argument("--threads", type=lambda t: [int(x) for x in t.split(",")], default=[1, 2])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--window-mel", type=int, default=600, help="longest encoder window in mel frames (gdp-core's)")
    ap.add_argument("--overlap-mel", type=int, default=100)
    args = ap.parse_args()
    args.dir.mkdir(parents=True, exist_ok=True)
    speech = read_wav_16k(CLIP)
    for secs in args.secs:
        n = int(secs * 16000)
        audio = np.tile(speech, n // len(speech) + 1)[:n]
        write_wav(args.dir / f"clip_{secs:g}s.wav", audio)
        for threads in args.threads:
            model = ctranslate2.models.Whisper(
                str(model_dir("whisper-tiny.en")), device="cpu", compute_type="float32", intra_threads=threads
            )
            import torch

            torch.set_num_threads(threads)
            best_mel = best_enc = float("inf")
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                mel = whisper_log_mel(audio)
                t1 = time.perf_counter()
                length = window_length(mel.shape[1], args.window_mel, args.overlap_mel)
                for s in window_starts(mel.shape[1], args.window_mel, args.overlap_mel):
                    chunk = np.ascontiguousarray(mel[None, :, s : s + length])
                    model.encode(ctranslate2.StorageView.from_array(chunk), to_cpu=True)
                t2 = time.perf_counter()
                best_mel, best_enc = min(best_mel, t1 - t0), min(best_enc, t2 - t1)
            print(
                json.dumps({"secs": secs, "threads": threads, "mel_secs": best_mel, "encode_secs": best_enc}),
                flush=True,
            )


if __name__ == "__main__":
    main()
