"""Checks the TTS phone timing against pocketsphinx forced alignment (PyPI pocketsphinx, its en-us
model and cmudict) on generated audio: median |boundary difference| over matched phones.

    python -m gdp_train.corpus.timing_check --corpus ../data/corpus-mediapipe --clips 48
"""

from __future__ import annotations

import argparse
import difflib
import re
import wave
from pathlib import Path

import numpy as np

# flite's ARPAbet variants -> cmudict's (pocketsphinx) symbols.
TO_CMU = {"ax": "ah", "pau": "sil"}


def pocketsphinx_align(audio: Path, text: str) -> list[tuple[str, float, float]]:
    from pocketsphinx import Decoder

    with wave.open(str(audio)) as w:
        if w.getframerate() != 16000:
            raise ValueError(f"{audio}: pocketsphinx's model wants 16 kHz")
        raw = w.readframes(w.getnframes())
    words = re.sub(r"[^a-z' ]", " ", text.lower()).split()
    d = Decoder(samprate=16000, bestpath=False, loglevel="FATAL")
    d.set_align_text(" ".join(words))
    d.start_utt()
    d.process_raw(raw, full_utt=True)
    d.end_utt()
    d.set_alignment()
    d.start_utt()
    d.process_raw(raw, full_utt=True)
    d.end_utt()
    return [(ph.name.lower(), ph.start / 100, (ph.start + ph.duration) / 100) for word in d.get_alignment() for ph in word]


def read_phones(path: Path) -> list[tuple[str, float, float]]:
    rows = [l.split("\t") for l in path.read_text().splitlines()[1:] if l.strip()]
    return [(p, float(s), float(e)) for p, s, e in rows]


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


def check(corpus: Path, clips: int) -> dict:
    seqs = sorted(corpus.glob("S*/sequences/*"))
    step = max(1, len(seqs) // clips)
    errors, matched, total = [], 0, 0
    for seq in seqs[::step][:clips]:
        tts = read_phones(seq / "phones.tsv")
        ref = pocketsphinx_align(seq / "audio.wav", (seq / "text.txt").read_text())
        e = boundary_errors(tts, ref)
        errors += e
        matched += len(e)
        total += sum(1 for p, _, _ in tts if p != "pau")
    errors = np.array(errors)
    return {"clips": min(clips, len(seqs[::step])), "matched_phones": matched, "tts_phones": total,
            "median_ms": float(np.median(errors) * 1e3), "p90_ms": float(np.percentile(errors, 90) * 1e3)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--corpus", type=Path, required=True)
    ap.add_argument("--clips", type=int, default=48)
    args = ap.parse_args()
    r = check(args.corpus, args.clips)
    print(f"{r['clips']} clips, {r['matched_phones']}/{r['tts_phones']} phones matched: median boundary difference "
          f"{r['median_ms']:.1f} ms, 90th percentile {r['p90_ms']:.1f} ms")


if __name__ == "__main__":
    main()
