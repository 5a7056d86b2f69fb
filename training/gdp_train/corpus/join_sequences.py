"""Long training clips: a copy of a corpus whose sequences are its own sequences joined back to back, per
subject and voice source, up to `--max-s` seconds each (Whisper's 30 s at most). It is the alternative to
a fixed encoder window (#11): train and infer with the encoder seeing a whole clip of up to 30 s, so that
training clips give the encoder as much context as long recordings do at inference.

    python -m gdp_train.corpus.join_sequences --corpus ../data/corpus-real --out ../data/corpus-joined --max-s 30

Each piece's audio is resampled to 16 kHz and cut or zero-padded to exactly its frames' span (T / fps),
so the joined frames, phones and audio stay aligned; phones are shifted by the pieces before them.
Shapes per joined sequence: verts.npy [sum T, N, 3] (when the corpus stores vertices), weights.npy
[sum T, K], phones.tsv, audio.wav (16 kHz), text.txt, source.txt, pieces.txt (the sequences joined).
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import numpy as np

from ..audio_io import read_wav_mono, resample_fft, write_wav
from .alignments import read_phones_tsv, write_phones_tsv
from .layout import read_subjects, sequence_source, write_subjects

RATE = 16_000
WHISPER_MAX_S = 30.0


def groups(frames: list[int], fps: float, max_s: float) -> list[list[int]]:
    """Consecutive runs of sequence indices whose total duration stays within max_s (a sequence longer
    than max_s on its own stays alone)."""
    out: list[list[int]] = []
    total = 0.0
    for i, n in enumerate(frames):
        seconds = n / fps
        if out and total + seconds <= max_s:
            out[-1].append(i)
            total += seconds
        else:
            out.append([i])
            total = seconds
    return out


def join(pieces: list[Path], fps: float, dest: Path, source: str) -> int:
    """Writes one joined sequence into `dest`; returns its frame count."""
    dest.mkdir(parents=True, exist_ok=True)
    weights = [np.load(p / "weights.npy") for p in pieces]
    has_verts = all((p / "verts.npy").exists() for p in pieces)
    audio, phones, texts, t0 = [], [], [], 0.0
    for p, w in zip(pieces, weights):
        x, rate = read_wav_mono(next(p.glob("audio.*")))
        x = resample_fft(x, rate, RATE)
        span = int(round(len(w) / fps * RATE))
        audio.append(np.pad(x[:span], (0, max(0, span - len(x)))))
        phones += [(ph, s + t0, e + t0) for ph, s, e in read_phones_tsv(p / "phones.tsv") if s < len(w) / fps]
        if (p / "text.txt").exists():
            texts.append((p / "text.txt").read_text().strip())
        t0 += len(w) / fps
    # A phone running past its piece's frames is clipped to the piece's end.
    phones = [(ph, s, min(e, t0)) for ph, s, e in phones]
    write_wav(dest / "audio.wav", np.concatenate(audio), RATE)
    np.save(dest / "weights.npy", np.concatenate(weights))
    if has_verts:
        np.save(dest / "verts.npy", np.concatenate([np.load(p / "verts.npy") for p in pieces]))
    write_phones_tsv(dest / "phones.tsv", phones)
    (dest / "text.txt").write_text(" ".join(texts) + "\n")
    (dest / "source.txt").write_text(source + "\n")
    (dest / "pieces.txt").write_text("".join(f"{p.parent.parent.name}/{p.name}\n" for p in pieces))
    return sum(len(w) for w in weights)


def join_corpus(corpus: Path, out: Path, max_s: float) -> dict:
    if not 0 < max_s <= WHISPER_MAX_S:
        raise ValueError(f"--max-s {max_s}: Whisper's encoder sees at most {WHISPER_MAX_S:g} s")
    if out.exists():
        raise FileExistsError(f"{out}: exists; give a new folder")
    meta = read_subjects(corpus)
    fps = float(meta["fps"])
    made = 0
    for s in meta["subjects"]:
        (out / s["name"] / "sequences").mkdir(parents=True)
        for f in (corpus / s["name"]).iterdir():
            if f.is_file():
                shutil.copyfile(f, out / s["name"] / f.name)
        by_source: dict[str, list[Path]] = {}
        for folder in sorted((corpus / s["name"] / "sequences").iterdir()):
            by_source.setdefault(sequence_source(s, folder), []).append(folder)
        for source, folders in by_source.items():
            frames = [len(np.load(f / "weights.npy", mmap_mode="r")) for f in folders]
            for k, run in enumerate(groups(frames, fps, max_s)):
                name = f"joined_{source.replace(':', '-')}_{k:03d}"
                join([folders[i] for i in run], fps, out / s["name"] / "sequences" / name, source)
                made += 1
    meta["joined"] = {"from": str(corpus.resolve()), "max_s": max_s, "sequences": made}
    return write_subjects(out, meta)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--corpus", type=Path, required=True)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--max-s", type=float, default=WHISPER_MAX_S, help="longest joined clip, seconds")
    args = ap.parse_args()
    meta = join_corpus(args.corpus, args.out, args.max_s)
    print(f"{meta['joined']['sequences']} joined sequences -> {args.out}")


if __name__ == "__main__":
    main()
