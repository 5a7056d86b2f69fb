"""Checks the TTS phone timing against pocketsphinx forced alignment (PyPI pocketsphinx, its en-us
model and cmudict) on generated audio: median |boundary difference| over matched phones.

    python -m gdp_train.corpus.timing_check --corpus ../data/corpus-mediapipe --clips 48
"""

from __future__ import annotations

import argparse
import difflib
import re
from pathlib import Path

import numpy as np

from ..audio_io import pcm16, read_wav_mono
from .alignments import read_phones_tsv
from .layout import read_subjects

# flite's ARPAbet variants -> cmudict's (pocketsphinx) symbols.
TO_CMU = {"ax": "ah", "pau": "sil"}


def as_teacher_phone(name: str) -> str:
    """A pocketsphinx phone as the teacher names it: its silence ("sil") and filler words ("+spn+",
    "+nsn+", any "+...+") are the teacher's pause, "pau"; every other phone is already ARPAbet."""
    return "pau" if name == "sil" or name.startswith("+") else name


def pocketsphinx_align(audio: Path, text: str, spell_unknown: bool = False) -> list[tuple[str, float, float]]:
    """Phones of `text` forced-aligned to 16 kHz `audio`. A word outside pocketsphinx's dictionary makes
    the alignment fail, unless `spell_unknown` adds espeak-ng's pronunciation of it (corpus.pronounce)."""
    from pocketsphinx import Decoder

    x, rate = read_wav_mono(audio)
    if rate != 16000:
        raise ValueError(f"{audio}: pocketsphinx's model wants 16 kHz")
    raw = pcm16(x).tobytes()
    if re.search(r"[0-9]", text):
        # The character filter below would drop them and leave their speech aligned as a pause.
        raise ValueError(
            f"{audio}: transcript {text!r} has digits; pocketsphinx aligns words, so spell them out (a .lab beside the clip)"
        )
    words = re.sub(r"[^a-z' ]", " ", text.lower()).split()
    d = Decoder(samprate=16000, bestpath=False, loglevel="FATAL")
    if spell_unknown:
        from .pronounce import espeak_arpabet

        for w in sorted(set(words)):
            if d.lookup_word(w) is None:
                d.add_word(w, " ".join(p.upper() for p in espeak_arpabet(w)), True)
    d.set_align_text(" ".join(words))
    d.start_utt()
    d.process_raw(raw, full_utt=True)
    d.end_utt()
    d.set_alignment()
    d.start_utt()
    d.process_raw(raw, full_utt=True)
    d.end_utt()
    return [
        (ph.name.lower(), ph.start / 100, (ph.start + ph.duration) / 100) for word in d.get_alignment() for ph in word
    ]


def boundary_errors(tts: list, ref: list) -> list[float]:
    """|end time difference| of phones matched by label (silences excluded)."""
    a = [TO_CMU.get(p, p) for p, _, _ in tts]
    b = [p for p, _, _ in ref]
    out = []
    for block in difflib.SequenceMatcher(a=a, b=b, autojunk=False).get_matching_blocks():
        for k in range(block.size):
            i, j = block.a + k, block.b + k
            if a[i] != "sil":
                out.append(abs(tts[i][2] - ref[j][2]))
    return out


def check(corpus: Path, clips: int, engine: str | None = None) -> dict:
    """Median boundary difference over `clips` clips (only voices of `engine` when given)."""
    voice = {s["name"]: s["voice"] for s in read_subjects(corpus)["subjects"]}
    seqs = sorted(
        q for q in corpus.glob("S*/sequences/*") if engine is None or voice[q.parts[-3]].startswith(engine + ":")
    )
    step = max(1, len(seqs) // clips)
    errors, matched, total, failed = [], 0, 0, 0
    for seq in seqs[::step][:clips]:
        tts = read_phones_tsv(seq / "phones.tsv")
        try:
            ref = pocketsphinx_align(seq / "audio.wav", (seq / "text.txt").read_text())
        except RuntimeError:
            failed += 1  # pocketsphinx found no alignment for the transcript; counted, not hidden
            continue
        e = boundary_errors(tts, ref)
        errors += e
        matched += len(e)
        total += sum(1 for p, _, _ in tts if p != "pau")
    errors = np.array(errors)
    return {
        "clips": min(clips, len(seqs[::step])),
        "unaligned_clips": failed,
        "matched_phones": matched,
        "tts_phones": total,
        "median_ms": float(np.median(errors) * 1e3),
        "p90_ms": float(np.percentile(errors, 90) * 1e3),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--corpus", type=Path, required=True)
    ap.add_argument("--clips", type=int, default=48)
    ap.add_argument("--per-engine", action="store_true", help="report flite, festival and espeak separately")
    args = ap.parse_args()
    for engine in ["flite", "festival", "espeak"] if args.per_engine else [None]:
        try:
            r = check(args.corpus, args.clips, engine)
        except (IndexError, ValueError):
            continue  # no clips of this engine
        print(
            f"{engine or 'all voices'}: {r['clips']} clips ({r['unaligned_clips']} not alignable), {r['matched_phones']}/{r['tts_phones']} phones matched: "
            f"median boundary difference {r['median_ms']:.1f} ms, 90th percentile {r['p90_ms']:.1f} ms"
        )


if __name__ == "__main__":
    main()
