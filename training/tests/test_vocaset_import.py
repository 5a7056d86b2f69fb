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
            audio[s][q] = {
                "audio": (np.sin(np.arange(int(22000 * n / 60)) * 0.05) * 8000).astype(np.int16),
                "sample_rate": 22000,
            }
    np.save(src / "data_verts.npy", np.stack(rows).astype(np.float32))
    for name, obj in [("raw_audio_fixed.pkl", audio), ("templates.pkl", templates), ("subj_seq_to_idx.pkl", index)]:
        with open(src / name, "wb") as f:
            pickle.dump(obj, f)
    # FLAME's masks come with FLAME's download; here a stand-in "lips" mask: the 60 vertices nearest
    # the front of the lower face.
    mm = base * 1000.0
    lower = mm[mm[:, 1] < np.median(mm[:, 1])]
    front = lower[np.argmax(lower[:, 2])]
    lips = np.argsort(np.linalg.norm(mm - front, axis=1))[:60]
    with open(tmp_path / "FLAME_masks.pkl", "wb") as f:
        pickle.dump({"lips": lips, "face": np.arange(5023)}, f)
    out = tmp_path / "corpus"
    meta = import_vocaset(src, out, tmp_path / "FLAME_masks.pkl", FLAME)
    assert meta["num_vertices"] == 5023 and meta["frames"] == 36
    assert {s["name"]: s["split"] for s in meta["subjects"]} == {
        "FaceTalk_170728_03272_TA": "train",
        "FaceTalk_170809_00138_TA": "test",
    }
    verts = np.load(out / "FaceTalk_170728_03272_TA" / "sequences" / "sentence02" / "verts.npy")
    template = np.load(out / "FaceTalk_170728_03272_TA" / "template.npy")
    assert verts.shape == (12, 5023, 3)
    assert np.allclose(verts[5] - template, 5.0, atol=1e-3), "metres -> mm, frame order kept"
    assert json.loads((out / "subjects.json").read_text())["fps"] == 60.0
    assert (out / "FaceTalk_170809_00138_TA" / "sequences" / "sentence01" / "audio.wav").stat().st_size > 1000


@pytest.mark.skipif(not FLAME.exists(), reason=f"{FLAME} is absent (../shared is not beside the checkout)")
def test_imported_vocaset_can_be_evaluated(tmp_path):
    from gdp_train.data import Corpus
    from gdp_train.evaluate import still_errors

    test_fake_vocaset_imports_into_the_corpus_layout(tmp_path)
    corpus = Corpus(tmp_path / "corpus")
    rig = corpus.rig()
    assert rig.name == "flame" and corpus.triangles().shape == (9976, 3)
    assert len(corpus.lip_vertices()) == 60 and len(rig.upper_lip) == len(rig.lower_lip) == 7
    upper, lower = corpus.centre_pair()
    assert rig.neutral[upper, 1] > rig.neutral[lower, 1], "the centre pair's upper vertex is above its lower one"
    mve, lve = still_errors(corpus.sequences("train"), corpus.lip_vertices())
    # Every fake frame k is the template moved 1 mm x k along each axis: sqrt(3) * k mm a vertex.
    assert 0 < mve and abs(lve - mve) < 1e-3


def test_corpus_without_a_flame_description_says_how_to_get_one(tmp_path):
    from gdp_train.corpus.layout import write_subjects
    from gdp_train.data import Corpus

    write_subjects(
        tmp_path, {"rig": "flame", "fps": 60.0, "num_vertices": 5023, "subjects": [{"name": "A", "split": "train"}]}
    )
    with pytest.raises(FileNotFoundError, match="--flame-masks"):
        Corpus(tmp_path).rig()
