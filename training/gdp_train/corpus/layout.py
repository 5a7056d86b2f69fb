"""The corpus layout's one owner: `subjects.json` at a corpus root, read and written here only.

    {"rig": "mediapipe" | "ict" | "flame", "rig_path": str | null, "fps": 60.0,
     "shape_names": [K names] (rig corpora), "num_vertices": N,
     "subjects": [{"name", "split": train | val | test | real, ...}], ...extra keys of the maker}

Per subject: template.npy [N, 3] (mm) and sequences/<id>/{audio.*, verts.npy [T, N, 3] and/or
weights.npy [T, K], phones.tsv, optional text.txt and source.txt}.
"""

from __future__ import annotations

import json
from pathlib import Path

SUBJECTS_JSON = "subjects.json"
REQUIRED = ("rig", "fps", "num_vertices", "subjects")
SPLITS = {"train", "val", "test", "real"}


def write_subjects(root: Path, meta: dict) -> dict:
    """Checks and writes `root/subjects.json` (atomically); returns `meta`."""
    missing = [k for k in REQUIRED if k not in meta]
    if missing:
        raise ValueError(f"{root / SUBJECTS_JSON}: missing {', '.join(missing)}")
    for s in meta["subjects"]:
        if s.get("split") not in SPLITS or not s.get("name"):
            raise ValueError(f"{root / SUBJECTS_JSON}: subject {s!r} needs a name and a split in {sorted(SPLITS)}")
    meta.setdefault("rig_path", None)
    tmp = root / (SUBJECTS_JSON + ".tmp")
    tmp.write_text(json.dumps(meta, indent=1))
    tmp.replace(root / SUBJECTS_JSON)
    return meta


def read_subjects(root: Path) -> dict:
    """`root/subjects.json`, with a clear error when the folder is not a corpus."""
    path = root / SUBJECTS_JSON
    if not path.is_file():
        raise FileNotFoundError(
            f"{path} not found: {root} is not a corpus (make one with python -m gdp_train.corpus.generate)"
        )
    return json.loads(path.read_text())


def sequence_source(subject: dict, folder: Path) -> str:
    """Who speaks a sequence: its own source.txt (real or neural voices added to a TTS subject),
    else the subject's TTS voice, else "real" (the real-speech corpus)."""
    own = folder / "source.txt"
    if own.exists():
        return own.read_text().strip()
    return subject.get("voice", "real")
