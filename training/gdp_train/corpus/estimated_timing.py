"""Phone timings for recordings in languages pocketsphinx cannot align: Whisper base's word timings of
the given transcript (`word_timing`), each word's phones from `phonemize`, spread over the word in
proportion to a phone's typical length (vowels twice a consonant's), and the word trimmed of the
quiet at its edges (Whisper's word spans are contiguous: a pause is given to a neighbouring word).
Written as a lip-sync score set in the real-speech layout, so that

    python -m gdp_train.corpus.estimated_timing --data ../../shared/data/real_speech_multilingual/german \\
        --language de --out ../data/ml-de
    python -m gdp_train.evaluate --corpus ../data/ml-de --model M --splits real --lipsync

scores a model on them; `--check` instead compares the estimate with each clip's own alignment (MFA
TextGrid or pocketsphinx .tsv, English) to say how far off it is.

Shapes: audio [S] float32 @ 16 kHz; phones [(phone, start_s, end_s)].
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from ..audio_io import read_audio_mono, resample_fft, write_wav
from .phonemize import LANGUAGES, word_phones
from .teacher import BILABIALS, SILENCE, VOWELS, normalise_phone
from .word_timing import RATE, word_times

QUIET_DB = 35.0  # below the clip's loud speech (95th percentile of 10 ms RMS) by this much is a pause
MIN_WORD_S = 0.06
MIN_PAUSE_S = 0.04


def frame_db(audio_16k: np.ndarray, hop: int = 160) -> np.ndarray:
    """[F] level in dB of each 10 ms frame."""
    n = len(audio_16k) // hop
    frames = audio_16k[: n * hop].reshape(n, hop)
    return 20 * np.log10(np.sqrt((frames**2).mean(axis=1)) + 1e-6)


def trim_to_speech(start: float, end: float, loud: np.ndarray) -> tuple[float, float]:
    """The word's span without the quiet frames at its start and end, at least MIN_WORD_S long."""
    a, b = int(start * 100), max(int(start * 100) + 1, int(np.ceil(end * 100)))
    inside = np.flatnonzero(loud[a:b])
    if len(inside) == 0:
        return start, end
    s, e = (a + inside[0]) / 100, (a + inside[-1] + 1) / 100
    if e - s < MIN_WORD_S:
        mid = (s + e) / 2
        s, e = max(start, mid - MIN_WORD_S / 2), min(end, mid + MIN_WORD_S / 2)
    return s, e


def phone_timeline(
    words: list[tuple[str, float, float]], phones: list[list[str]], audio_16k: np.ndarray, trim: bool = True
) -> list[tuple[str, float, float]]:
    """Whole-clip phones: `pau` between words, each word's phones spread over its (trimmed) span."""
    db = frame_db(audio_16k)
    loud = db > np.percentile(db, 95) - QUIET_DB
    clip_end = len(audio_16k) / RATE
    out: list[tuple[str, float, float]] = []
    t = 0.0
    for (_, start, end), ph in zip(words, phones):
        if trim:
            start, end = trim_to_speech(start, end, loud)
        start = max(start, t)
        if not ph or end <= start:
            continue
        if start - t >= MIN_PAUSE_S:
            out.append(("pau", t, start))
        elif out:
            start = t  # a gap too short for a pause joins the word
        weights = np.array([2.0 if p in VOWELS else 1.0 for p in ph])
        edges = start + (end - start) * np.concatenate([[0], np.cumsum(weights) / weights.sum()])
        out.extend((p, float(a), float(b)) for p, a, b in zip(ph, edges[:-1], edges[1:]))
        t = end
    if clip_end - t > 0:
        out.append(("pau", t, clip_end))
    return out


def estimate(audio_16k: np.ndarray, text: str, language: str, trim: bool = True) -> list[tuple[str, float, float]]:
    words, ph = word_phones(text, language)
    return phone_timeline(word_times(audio_16k, words, language), ph, audio_16k, trim)


def read_16k(path: Path) -> np.ndarray:
    audio, rate = read_audio_mono(path)
    return audio if rate == RATE else resample_fft(audio, rate, RATE)


def clips_with_text(data: Path) -> list[tuple[Path, str, dict, Path | None]]:
    """(recording, transcript, metadata, reference phones.tsv or None) for each clip of `data`: a
    folder of recordings beside .txt/.lab transcripts, or a corpus in the real-speech layout (each
    sequence's audio, text.txt and phones.tsv; its subjects.json entry kept as the metadata)."""
    from .layout import read_subjects

    if (data / "subjects.json").exists():
        out = []
        for subject in read_subjects(data)["subjects"]:
            for clip in subject["clips"]:
                seq = data / subject["name"] / "sequences" / clip["sequence"]
                text = seq / "text.txt"
                if text.exists():
                    extra = {k: v for k, v in clip.items() if k not in ("sequence", "source", "frames")}
                    out.append(
                        (next(seq.glob("audio.*")), text.read_text(encoding="utf-8").strip(), extra, seq / "phones.tsv")
                    )
        return out
    out = []
    for audio in sorted(p for p in data.iterdir() if p.suffix.lower() in (".wav", ".flac", ".ogg", ".opus")):
        text = next((audio.with_suffix(s) for s in (".txt", ".lab") if audio.with_suffix(s).exists()), None)
        if text is not None:
            out.append((audio, text.read_text(encoding="utf-8").strip(), {}, None))
    return out


def bilabial_centres(phones: list[tuple[str, float, float]]) -> np.ndarray:
    return np.array([(a + b) / 2 for p, a, b in phones if normalise_phone(p) in BILABIALS])


def compare(estimated: list, reference: list) -> dict:
    """How far the estimate is from a reference alignment of the same clip: the distance from each
    reference p/b/m's centre to the nearest estimated p/b/m's centre, and the share of frames (10 ms)
    whose phone class (silence, bilabial, open vowel, other) agrees."""
    ref_c, est_c = bilabial_centres(reference), bilabial_centres(estimated)
    offsets = [float(np.min(np.abs(est_c - c))) for c in ref_c] if len(est_c) else []
    end = min(reference[-1][2], estimated[-1][2])

    def classes(phones):
        t = np.arange(0, end, 0.01)
        out = np.zeros(len(t), dtype=int)
        for p, a, b in phones:
            q = normalise_phone(p)
            k = 0 if q in SILENCE else 1 if q in BILABIALS else 2 if q in VOWELS else 3
            out[(t >= a) & (t < b)] = k
        return out

    agree = float((classes(estimated) == classes(reference)).mean())
    return {"bilabials": len(ref_c), "estimated_bilabials": len(est_c), "offsets_s": offsets, "class_agreement": agree}


def main() -> None:
    from .alignments import read_phones_tsv
    from .real_speech import aligned_clips, write_real_corpus

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, required=True, help="a folder of recordings with .txt/.lab transcripts")
    ap.add_argument("--language", choices=LANGUAGES, required=True)
    ap.add_argument("--out", type=Path, help="write the score set (real-speech layout) here")
    ap.add_argument("--check", action="store_true", help="compare with each clip's own alignment (English)")
    ap.add_argument("--no-trim", action="store_true", help="keep Whisper's contiguous word spans")
    ap.add_argument("--every", type=int, default=1, help="every N-th clip only (a quicker check)")
    args = ap.parse_args()
    clips = clips_with_text(args.data)[:: args.every]
    if args.check:
        references = {a: p for a, p in aligned_clips(args.data)} if not (args.data / "subjects.json").exists() else {}
        rows = []
        for audio, text, _, tsv in clips:
            reference = read_phones_tsv(tsv) if tsv is not None else references.get(audio)
            if reference is None:
                continue
            row = compare(estimate(read_16k(audio), text, args.language, not args.no_trim), reference)
            rows.append({"clip": str(audio), **row})
            off = np.array(row["offsets_s"])
            print(
                f"{audio}: {row['bilabials']} p/b/m (estimated {row['estimated_bilabials']}), centre offset "
                f"median {1000 * np.median(off) if len(off) else float('nan'):.0f} ms; "
                f"frame classes agree {row['class_agreement']:.0%}"
            )
        off = np.concatenate([r["offsets_s"] for r in rows])
        agree = np.mean([r["class_agreement"] for r in rows])
        print(
            f"all: {len(rows)} clips, {len(off)} p/b/m, median offset {1000 * np.median(off):.0f} ms, "
            f"{np.mean(off <= 0.05):.0%} within 50 ms, {np.mean(off <= 0.1):.0%} within 100 ms; "
            f"frame classes agree {agree:.0%} (mean over clips)"
        )
        return
    if args.out is None:
        raise SystemExit("give --out (write the score set) or --check")
    with tempfile.TemporaryDirectory() as tmp:
        written = []
        for audio, text, extra, _ in clips:
            audio_16k = read_16k(audio)
            # Named after the clip's folder in a corpus (its audio is audio.*), else after the file.
            wav = Path(tmp) / f"{audio.parent.name if audio.stem == 'audio' else audio.stem}.wav"
            write_wav(wav, audio_16k)
            try:
                phones = estimate(audio_16k, text, args.language, not args.no_trim)
            except ValueError as e:
                print(f"skipping {audio}: {e}")
                continue
            written.append((wav, phones, {"language": args.language, **extra, "text": text}))
            print(f"{audio}: {sum(normalise_phone(p) in BILABIALS for p, _, _ in phones)} p/b/m")
        write_real_corpus(args.out, written)
    print(f"{args.out}: {len(written)} clips")


if __name__ == "__main__":
    main()
