"""Real speech from a registry package: Debian's `pocketsphinx-testdata` (CMU, BSD-2-Clause) ships real
recordings for pocketsphinx's own tests — five LibriVox (public domain) readings of *Sense and
Sensibility* and five spoken card names, each with a transcript, and two short commands as raw PCM.
This writes them as a folder of 16 kHz WAVs with `.lab` transcripts, the input `corpus.real_voices`
takes:

    python -m gdp_train.corpus.sphinx_testdata --out ../data/sphinx-testdata
    python -m gdp_train.corpus.real_voices --corpus ../data/corpus-real --data ../data/sphinx-testdata \\
        --styles-per-clip 8 --val-clips 0

Transcripts are sphinx `.transcription` lines: `<s> words </s> (utterance-id)`.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import numpy as np

from ..audio_io import read_wav_mono, write_wav

PACKAGE_DATA = Path("/usr/share/pocketsphinx/test/data")
# Transcribed groups: folder -> transcription file. Raw 16 kHz s16le commands with the words pocketsphinx's
# own tests expect of them (numbers.raw, digits whose words its tests do not give, is left out).
TRANSCRIBED = {"librivox": "transcription", "cards": "cards.transcription"}
RAW_CLIPS = {"goforward.raw": "go forward ten meters", "something.raw": "go somewhere and do something"}
RAW_RATE = 16_000
LINE = re.compile(r"^\s*(?:<s>)?(?P<text>.*?)(?:</s>)?\s*\((?P<id>[^()\s]+)\)\s*$")


def parse_transcription(path: Path) -> dict[str, str]:
    """utterance id -> lower-case words, from a sphinx .transcription file."""
    out: dict[str, str] = {}
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        m = LINE.match(line)
        if m is None:
            raise ValueError(f"{path}:{n}: not '<s> words </s> (id)': {line!r}")
        words = " ".join(m["text"].replace("<s>", " ").replace("</s>", " ").split()).lower()
        if not words:
            raise ValueError(f"{path}:{n}: utterance {m['id']} has no words")
        out[m["id"]] = words
    return out


def export(data: Path, out: Path) -> list[str]:
    """Writes <group>_<id>.wav (+ .lab) into `out`; returns the clip names written."""
    if not data.is_dir():
        raise FileNotFoundError(f"{data}: not found (apt install pocketsphinx-testdata)")
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for group, listing in TRANSCRIBED.items():
        for utt, words in parse_transcription(data / group / listing).items():
            x, rate = read_wav_mono(data / group / f"{utt}.wav")
            name = f"{group}_{utt}"
            write_wav(out / f"{name}.wav", x, rate)
            (out / f"{name}.lab").write_text(words + "\n")
            written.append(name)
    for raw, words in RAW_CLIPS.items():
        pcm = np.frombuffer((data / raw).read_bytes(), dtype="<i2")
        if pcm.size == 0:
            raise ValueError(f"{data / raw}: empty")
        name = f"commands_{Path(raw).stem}"
        write_wav(out / f"{name}.wav", pcm, RAW_RATE)
        (out / f"{name}.lab").write_text(words + "\n")
        written.append(name)
    return written


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, default=PACKAGE_DATA, help="the package's test data folder")
    ap.add_argument("--out", type=Path, required=True, help="folder for the WAVs and .lab transcripts")
    args = ap.parse_args()
    names = export(args.data, args.out)
    print(f"{len(names)} clips -> {args.out}")


if __name__ == "__main__":
    main()
