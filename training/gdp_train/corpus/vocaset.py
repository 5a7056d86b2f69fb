"""Imports real VOCASET files into the corpus layout, for users who hold VOCASET's licence:
data_verts.npy ([F, 5023, 3] float32 in metres, ~8 GB: memory-mapped, read one sequence at a time),
raw_audio_fixed.pkl ({subject: {sequence: {"audio": samples, "sample_rate": hz}}}), templates.pkl
({subject: [5023, 3]}) and subj_seq_to_idx.pkl ({subject: {sequence: {frame: row of data_verts}}}).

    python -m gdp_train.corpus.vocaset --vocaset /path/to/vocaset --out ../data/corpus-vocaset

Vertices are written in millimetres at VOCASET's 60 fps. Splits follow VOCA: 8 train, 2 val, 2 test.
"""

from __future__ import annotations

import argparse
import pickle
from pathlib import Path

import numpy as np

from ..audio_io import write_wav
from .layout import write_subjects

M_TO_MM = 1000.0
VOCA_SPLITS = {
    "train": [
        "FaceTalk_170728_03272_TA",
        "FaceTalk_170904_00128_TA",
        "FaceTalk_170725_00137_TA",
        "FaceTalk_170915_00223_TA",
        "FaceTalk_170811_03274_TA",
        "FaceTalk_170913_03279_TA",
        "FaceTalk_170904_03276_TA",
        "FaceTalk_170912_03278_TA",
    ],
    "val": ["FaceTalk_170811_03275_TA", "FaceTalk_170908_03277_TA"],
    "test": ["FaceTalk_170809_00138_TA", "FaceTalk_170731_00024_TA"],
}


def split_of(subject: str) -> str:
    return next((k for k, v in VOCA_SPLITS.items() if subject in v), "train")


def read_flame_lips(masks: Path) -> np.ndarray:
    """The "lips" vertex indices of FLAME_masks.pkl (from FLAME's download, under FLAME's licence)."""
    with open(masks, "rb") as f:
        d = pickle.load(f, encoding="latin1")
    if "lips" not in d:
        raise ValueError(f"{masks}: no 'lips' mask (it has {', '.join(map(str, d))})")
    return np.asarray(d["lips"], dtype=np.int64)


def import_vocaset(src: Path, out: Path, flame_masks: Path | None = None, faces: Path | None = None) -> dict:
    """Imports VOCASET; with FLAME's masks (`flame_masks`) it also writes rig.npz (lip vertices and
    pairs, the neutral, and the triangles of the FLAME mesh `faces` when given), so the corpus can be
    evaluated."""
    verts = np.load(src / "data_verts.npy", mmap_mode="r")
    with open(src / "raw_audio_fixed.pkl", "rb") as f:
        audio = pickle.load(f, encoding="latin1")
    with open(src / "templates.pkl", "rb") as f:
        templates = pickle.load(f, encoding="latin1")
    with open(src / "subj_seq_to_idx.pkl", "rb") as f:
        index = pickle.load(f, encoding="latin1")
    subjects, frames = [], 0
    for subject, seqs in sorted(index.items()):
        if subject not in templates:
            raise ValueError(f"{src}/templates.pkl has no template for {subject}")
        folder = out / subject
        (folder / "sequences").mkdir(parents=True, exist_ok=True)
        np.save(folder / "template.npy", np.asarray(templates[subject], np.float32) * M_TO_MM)
        for seq, frame_rows in sorted(seqs.items()):
            if subject not in audio or seq not in audio[subject]:
                raise ValueError(f"{src}/raw_audio_fixed.pkl has no audio for {subject}/{seq}")
            rows = [frame_rows[k] for k in sorted(frame_rows)]
            d = folder / "sequences" / seq
            d.mkdir(parents=True, exist_ok=True)
            np.save(d / "verts.npy", np.asarray(verts[rows], np.float32) * M_TO_MM)
            write_wav(d / "audio.wav", audio[subject][seq]["audio"], audio[subject][seq]["sample_rate"])
            frames += len(rows)
        subjects.append({"name": subject, "split": split_of(subject)})
    meta = {
        "rig": "flame",
        "rig_path": None,
        "fps": 60.0,
        "num_vertices": int(verts.shape[1]),
        "subjects": subjects,
        "frames": frames,
    }
    if flame_masks is not None:
        from ..mesh_io import read_ply_triangles
        from .rig import flame_rig_description

        first = (
            next(s["name"] for s in subjects if s["split"] == "train")
            if any(s["split"] == "train" for s in subjects)
            else subjects[0]["name"]
        )
        triangles = read_ply_triangles(faces) if faces is not None else None
        np.savez(
            out / "rig.npz",
            **flame_rig_description(np.load(out / first / "template.npy"), read_flame_lips(flame_masks), triangles),
        )
    return write_subjects(out, meta)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--vocaset", type=Path, required=True)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument(
        "--flame-masks", type=Path, help="FLAME_masks.pkl (its 'lips' vertices): makes the corpus evaluable"
    )
    ap.add_argument("--faces", type=Path, help="a FLAME mesh (.ply) whose triangles the corpus uses (for the MGCN)")
    args = ap.parse_args()
    meta = import_vocaset(args.vocaset, args.out, args.flame_masks, args.faces)
    print(f"{args.out}: {len(meta['subjects'])} subjects, {meta['frames']} frames")


if __name__ == "__main__":
    main()
