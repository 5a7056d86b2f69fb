"""Teacher targets for real recordings: every clip in ../shared/data/real_speech with an alignment
(MFA TextGrid or pocketsphinx .tsv, else one we make with pocketsphinx from its .lab transcript) is driven through the teacher with its real phone timings, in the
corpus layout (one subject "real", split "real"), so models trained on TTS can be scored on real voices.
The output stays outside the repository (it derives from the shared recordings).

    python -m gdp_train.corpus.real_speech --data ../../shared/data/real_speech --out ../data/real-speech
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import numpy as np

from . import teacher
from .alignments import read_pocketsphinx_tsv, read_textgrid
from .generate import write_teacher_targets
from .rig import load_mediapipe
from .timing_check import pocketsphinx_align
from .layout import write_subjects


def aligned_clips(folder: Path) -> list[tuple[Path, list[tuple[str, float, float]]]]:
    """(audio, phones) for each recording that has a TextGrid or a pocketsphinx alignment."""
    out = []
    for audio in sorted(list(folder.glob("*.wav")) + list(folder.glob("*.flac"))):
        grid, tsv = audio.with_suffix(".TextGrid"), audio.parent / f"{audio.stem}.pocketsphinx_align.tsv"
        lab = audio.with_suffix(".lab")
        if grid.exists():
            out.append((audio, read_textgrid(grid)))
        elif tsv.exists():
            out.append((audio, read_pocketsphinx_tsv(tsv)))
        elif lab.exists():
            # Align the transcript ourselves; pocketsphinx's English dictionary cannot spell every
            # language (the Swedish clip), and such clips are skipped with the reason.
            try:
                out.append((audio, pocketsphinx_align(audio, lab.read_text())))
            except (RuntimeError, ValueError) as e:
                print(f"skipping {audio.name}: pocketsphinx could not align its transcript ({e})")
        else:
            print(f"skipping {audio.name}: no alignment and no transcript")
    return out


def write_real_corpus(out: Path, clips: list[tuple[Path, list[tuple[str, float, float]], dict]]) -> dict:
    """The real-speech layout (one subject "real", split "real", neutral style) for (audio, phones,
    extra) clips; `extra` (the speaker, ...) is kept in each clip's subjects.json entry, but for its
    "text" (the transcript), which goes to the sequence's text.txt."""
    rig = load_mediapipe()
    subject = out / "real"
    (subject / "sequences").mkdir(parents=True, exist_ok=True)
    np.save(subject / "template.npy", rig.neutral)
    entries = []
    for k, (audio, phones, extra) in enumerate(clips):
        seq = subject / "sequences" / f"{k:03d}"
        seq.mkdir(parents=True, exist_ok=True)
        for old in seq.glob("audio.*"):
            old.unlink()
        shutil.copyfile(audio, seq / f"audio{audio.suffix}")
        n = write_teacher_targets(seq, rig, rig.neutral, phones, teacher.Style(), store_verts=True)
        extra = dict(extra)
        if "text" in extra:
            (seq / "text.txt").write_text(extra.pop("text") + "\n")
        entries.append({"sequence": seq.name, "source": audio.name, "frames": n, **extra})
    meta = {
        "rig": rig.name,
        "fps": teacher.FPS,
        "shape_names": rig.shape_names,
        "num_vertices": rig.num_vertices,
        "subjects": [{"name": "real", "split": "real", "clips": entries}],
    }
    return write_subjects(out, meta)


def build(data: Path, out: Path) -> dict:
    return write_real_corpus(out, [(audio, phones, {}) for audio, phones in aligned_clips(data)])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, required=True)
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    meta = build(args.data, args.out)
    for c in meta["subjects"][0]["clips"]:
        print(f"{c['source']}: {c['frames']} frames")


if __name__ == "__main__":
    main()
