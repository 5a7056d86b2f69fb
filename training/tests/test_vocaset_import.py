"""The VOCASET importer on a tiny fake VOCASET written here with FLAME's topology."""

import json
import pickle
import re
import struct
from pathlib import Path

import numpy as np
import pytest

from gdp_train.corpus.vocaset import import_vocaset

FLAME = Path(__file__).resolve().parents[3] / "shared/data/flame/FLAME_sample.ply"


def flame_vertices() -> np.ndarray:
    data = FLAME.read_bytes()
    header, body = data.split(b"end_header\n", 1)
    n = int(re.search(rb"element vertex (\d+)", header).group(1))
    return np.array(struct.unpack(f"<{3 * n}f", body[: 12 * n]), np.float32).reshape(n, 3)


@pytest.mark.skipif(not FLAME.exists(), reason=f"{FLAME} is absent (../shared is not beside the checkout)")
def test_fake_vocaset_imports_into_the_corpus_layout(tmp_path):
    base = flame_vertices()  # metres, as VOCASET
    src = tmp_path / "vocaset"
    src.mkdir()
    subjects = {"FaceTalk_170728_03272_TA": ["sentence01", "sentence02"], "FaceTalk_170809_00138_TA": ["sentence01"]}
    rows, index, audio, templates = [], {}, {}, {}
    for s, seqs in subjects.items():
        templates[s] = base
        index[s], audio[s] = {}, {}
        for q in seqs:
            n = 12
            index[s][q] = {}
            for k in range(n):
                index[s][q][k] = len(rows)
                rows.append(base + 0.001 * k)  # 1 mm a frame
            audio[s][q] = {"audio": (np.sin(np.arange(int(22000 * n / 60)) * 0.05) * 8000).astype(np.int16), "sample_rate": 22000}
    np.save(src / "data_verts.npy", np.stack(rows).astype(np.float32))
    for name, obj in [("raw_audio_fixed.pkl", audio), ("templates.pkl", templates), ("subj_seq_to_idx.pkl", index)]:
        with open(src / name, "wb") as f:
            pickle.dump(obj, f)
    out = tmp_path / "corpus"
    meta = import_vocaset(src, out)
    assert meta["num_vertices"] == 5023 and meta["frames"] == 36
    assert {s["name"]: s["split"] for s in meta["subjects"]} == {"FaceTalk_170728_03272_TA": "train", "FaceTalk_170809_00138_TA": "test"}
    verts = np.load(out / "FaceTalk_170728_03272_TA" / "sequences" / "sentence02" / "verts.npy")
    template = np.load(out / "FaceTalk_170728_03272_TA" / "template.npy")
    assert verts.shape == (12, 5023, 3)
    assert np.allclose(verts[5] - template, 5.0, atol=1e-3), "metres -> mm, frame order kept"
    assert json.loads((out / "subjects.json").read_text())["fps"] == 60.0
    assert (out / "FaceTalk_170809_00138_TA" / "sequences" / "sentence01" / "audio.wav").stat().st_size > 1000
