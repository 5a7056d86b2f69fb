"""A corpus whose target animation is a trained model's: for training a student (the streaming
model, which sees 197 ms of the future) to reproduce a teacher (the offline default, which sees
the whole clip), rather than to reproduce the rig's phone-driven targets as its own seed would.

    python -m gdp_train.distill --corpus ../data/corpus-lj \\
        --teacher ../assets/models/gdpnet-default.safetensors --out ../data/corpus-lj-distill

Every file of the source corpus is linked, not copied (audio, phones, cached features), except
`verts.npy`, which becomes template + `mix` · teacher + (1 − mix) · rig targets, [T', N, 3] mm,
T' = the frames both the teacher's features and the rig targets cover. The teacher is conditioned
as the trainer conditions each sequence (its own subject; val and test subjects on subject 0), so
its subjects must be the corpus' training subjects, in order.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

from .corpus.layout import write_subjects
from .data import Corpus
from .evaluate import predict
from .model import load_gdpnet


def build(corpus_dir: Path, teacher_path: Path, out: Path, mix: float = 1.0) -> int:
    """Writes the distillation corpus at `out`; returns the number of sequences."""
    if not 0.0 <= mix <= 1.0:
        raise ValueError(f"--mix must be in [0, 1], got {mix}")
    teacher = load_gdpnet(str(teacher_path))
    corpus = Corpus(corpus_dir, teacher.cfg.front_end, teacher.cfg.feature_fps)
    if list(teacher.cfg.subject_names) != corpus.train_subjects:
        raise ValueError(
            f"{teacher_path}: teacher subjects {teacher.cfg.subject_names} are not "
            f"{corpus_dir}'s training subjects {corpus.train_subjects}"
        )
    meta = corpus.meta
    subjects = {s["name"] for s in meta["subjects"]}
    out.mkdir(parents=True, exist_ok=True)
    for entry in corpus_dir.iterdir():
        if entry.name not in subjects and not entry.name.startswith("subjects.json"):
            _link(entry, out / entry.name)  # alignments and other shared folders
    templates = {}
    for name in subjects:
        (out / name / "sequences").mkdir(parents=True, exist_ok=True)
        _link(corpus_dir / name / "template.npy", out / name / "template.npy")
        templates[name] = np.load(corpus_dir / name / "template.npy")
    count = 0
    for split in sorted({s["split"] for s in meta["subjects"]}):
        for seq in corpus.sequences(split):
            src = seq.folder
            dst = out / seq.name / "sequences" / src.name
            dst.mkdir(exist_ok=True)
            for f in src.iterdir():
                if f.name != "verts.npy":
                    _link(f, dst / f.name)
            taught = predict(teacher, seq, seq.subject)  # [T', N, 3] mm
            rig = seq.displacements.reshape(taught.shape)
            verts = templates[seq.name][None] + mix * taught + (1.0 - mix) * rig
            tmp = dst / "verts.tmp.npy"
            np.save(tmp, verts.astype(np.float32))
            tmp.replace(dst / "verts.npy")
            count += 1
    write_subjects(out, {**meta, "teacher": str(teacher_path), "teacher_mix": mix})
    return count


def _link(src: Path, dst: Path) -> None:
    if dst.is_symlink() or dst.exists():
        dst.unlink()
    os.symlink(src.resolve(), dst)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--corpus", type=Path, required=True, help="the source corpus")
    ap.add_argument("--teacher", type=Path, required=True, help="the teacher model (.safetensors)")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument(
        "--mix", type=float, default=1.0, help="weight of the teacher's animation against the rig's targets"
    )
    args = ap.parse_args()
    n = build(args.corpus, args.teacher, args.out, args.mix)
    print(f"{args.out}: {n} sequences with the teacher's animation ({args.teacher}, mix {args.mix})")


if __name__ == "__main__":
    main()
