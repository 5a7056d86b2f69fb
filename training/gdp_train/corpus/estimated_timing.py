"""Phone timings for recordings in languages pocketsphinx cannot align, two ways:

- `synthesis` (the default where espeak-ng speaks the language: en, de, fr, es, pt, ja): espeak-ng says
  the transcript and its phones' times are warped onto the recording (`tts_alignment`);
- `whisper` (Mandarin's only way: espeak-ng cannot read hanzi): Whisper base's word timings of the
  transcript (`word_timing`), each word's phones from `phonemize` spread over it in proportion to a
  phone's typical length (vowels twice a consonant's), each word trimmed of the quiet at its edges
  (Whisper's word spans are contiguous: a pause goes to a neighbouring word).

Written as a lip-sync score set in the real-speech layout, so that

    python -m gdp_train.corpus.estimated_timing --data ../../shared/data/real_speech_multilingual/german \\
        --language de --out ../data/ml-de
    python -m gdp_train.evaluate --corpus ../data/ml-de --model M --splits real --lipsync

scores a model on them; `--check` instead compares the estimate with each clip's own alignment (MFA
TextGrid or pocketsphinx, English: a folder, or a corpus in the real-speech layout) to say how far
off it is.

Shapes: audio [S] float32 @ 16 kHz; phones [(phone, start_s, end_s)].
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from ..audio_io import read_audio_16k, write_wav
from .phonemize import ESPEAK_VOICES, LANGUAGES, word_phones
from .teacher import BILABIALS, SILENCE, VOWELS, normalise_phone
from .word_timing import RATE, word_times

QUIET_DB = 35.0  # below the clip's loud speech (95th percentile of 10 ms RMS) by this much is a pause...
FLOOR_DB = 12.0  # ...and so is anything within this much of its noise floor (5th percentile)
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


def loud_frames(audio_16k: np.ndarray) -> np.ndarray:
    """[F] whether each 10 ms frame is speech: louder than QUIET_DB below the clip's loud speech
    and FLOOR_DB above its noise floor."""
    db = frame_db(audio_16k)
    return db > max(np.percentile(db, 95) - QUIET_DB, np.percentile(db, 5) + FLOOR_DB)


def speech_span(audio_16k: np.ndarray) -> tuple[int, int]:
    """(first, last + 1) 10 ms frame of speech (the whole clip if none is)."""
    loud = np.flatnonzero(loud_frames(audio_16k))
    return (int(loud[0]), int(loud[-1]) + 1) if len(loud) else (0, len(audio_16k) // 160)


def with_pauses(phones: list[tuple[str, float, float]], clip_end: float) -> list[tuple[str, float, float]]:
    """The clip's timeline from phones in order: overlaps cut, gaps of MIN_PAUSE_S or more a `pau`,
    shorter gaps joined to the phone after them, a `pau` to the clip's end."""
    out: list[tuple[str, float, float]] = []
    t = 0.0
    for p, a, b in phones:
        a, b = max(a, t), min(b, clip_end)
        if b <= a:
            continue
        if a - t >= MIN_PAUSE_S:
            out.append(("pau", t, a))
        elif out:
            a = t
        out.append((p, float(a), float(b)))
        t = b
    if clip_end > t:
        out.append(("pau", t, clip_end))
    return out


def spread_over_words(
    words: list[tuple[str, float, float]], phones: list[list[str]], audio_16k: np.ndarray
) -> list[tuple[str, float, float]]:
    """Each word's phones spread over its span trimmed to speech (the `whisper` way)."""
    loud = loud_frames(audio_16k)
    if loud.any():
        # Whisper ends the last word where it expects the end of text, often before the speech ends.
        last = words[-1]
        words = [*words[:-1], (last[0], last[1], max(last[2], (np.flatnonzero(loud)[-1] + 1) / 100))]
    out = []
    for (_, start, end), ph in zip(words, phones):
        start, end = trim_to_speech(start, end, loud)
        if not ph or end <= start:
            continue
        weights = np.array([2.0 if p in VOWELS else 1.0 for p in ph])
        edges = start + (end - start) * np.concatenate([[0], np.cumsum(weights) / weights.sum()])
        out.extend(zip(ph, edges[:-1], edges[1:]))
    return with_pauses(out, len(audio_16k) / RATE)


def by_synthesis(audio_16k: np.ndarray, text: str, language: str) -> list[tuple[str, float, float]]:
    """espeak-ng's rendition of `text` warped onto the recording, speech span to speech span (the
    `synthesis` way); synthetic time before or after its speech keeps its distance from the span."""
    from .tts_alignment import normalised_log_mel, spoken_text, synthesize_ipa, warp

    synth, phones = synthesize_ipa(ESPEAK_VOICES[language], spoken_text(text, language))
    (r0, r1), (s0, s1) = speech_span(audio_16k), speech_span(synth)
    frame_of = warp(normalised_log_mel(audio_16k[r0 * 160 : r1 * 160]), normalised_log_mel(synth[s0 * 160 : s1 * 160]))

    def real_time(t: float) -> float:
        j = int(round(t * 100)) - s0
        if j < 0:
            return (r0 + j) / 100
        if j >= len(frame_of):
            return (r0 + frame_of[-1] + 1 + j - len(frame_of)) / 100
        return (r0 + frame_of[j]) / 100

    mapped = [(p, max(0.0, real_time(a)), real_time(b)) for p, a, b in phones if p != "pau"]
    return with_pauses(mapped, len(audio_16k) / RATE)


METHODS = ("synthesis", "whisper")


def estimate(
    audio_16k: np.ndarray, text: str, language: str, method: str = "synthesis"
) -> list[tuple[str, float, float]]:
    """The phones of `text` (in `language`) with their times in the recording; `synthesis` falls back
    to `whisper` where espeak-ng cannot speak the language."""
    if method not in METHODS:
        raise ValueError(f"method {method!r}: use one of {', '.join(METHODS)}")
    if method == "synthesis" and language in ESPEAK_VOICES:
        return by_synthesis(audio_16k, text, language)
    words, ph = word_phones(text, language)
    return spread_over_words(word_times(audio_16k, words, language), ph, audio_16k)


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
    from .many_voices import bilabial_count
    from .real_speech import aligned_clips, write_real_corpus

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, required=True, help="a folder of recordings with .txt/.lab transcripts")
    ap.add_argument("--language", choices=LANGUAGES, required=True)
    ap.add_argument("--out", type=Path, help="write the score set (real-speech layout) here")
    ap.add_argument("--check", action="store_true", help="compare with each clip's own alignment (English)")
    ap.add_argument("--method", choices=METHODS, default="synthesis", help="see above")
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
            row = compare(estimate(read_audio_16k(audio), text, args.language, args.method), reference)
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
            audio_16k = read_audio_16k(audio)
            # Named after the clip's folder in a corpus (its audio is audio.*), else after the file.
            wav = Path(tmp) / f"{audio.parent.name if audio.stem == 'audio' else audio.stem}.wav"
            write_wav(wav, audio_16k)
            try:
                phones = estimate(audio_16k, text, args.language, args.method)
            except ValueError as e:
                print(f"skipping {audio}: {e}")
                continue
            written.append((wav, phones, {"language": args.language, "timing": args.method, **extra, "text": text}))
            print(f"{audio}: {bilabial_count(phones)} p/b/m")
        write_real_corpus(args.out, written)
    print(f"{args.out}: {len(written)} clips")


if __name__ == "__main__":
    main()
