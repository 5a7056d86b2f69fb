"""The ICT-FaceKit corpus: weights and templates only, vertices rebuilt by the loader on a region."""

from pathlib import Path

import numpy as np
import pytest

from gdp_train.corpus import generate
from gdp_train.corpus.rig import load_ict
from gdp_train.data import Corpus

ICT = Path(__file__).resolve().parents[3] / "shared/data/ict_facekit"
pytestmark = pytest.mark.skipif(not ICT.exists(), reason=f"{ICT} is absent (../shared is not beside the checkout)")


def rig_landmarks_48_to_67() -> np.ndarray:
    import json

    return np.array(json.loads((ICT / "vertex_indices.json").read_text())["idx_to_landmark_verts"][48:68])


def test_ict_corpus_stores_weights_and_rebuilds_regions(tmp_path):
    meta = generate.generate(tmp_path, seed=0, subjects=2, per_subject=1, ict=ICT)
    seq = tmp_path / "S00" / "sequences" / "000"
    assert not (seq / "verts.npy").exists() and (seq / "weights.npy").exists()
    template = np.load(tmp_path / "S00" / "template.npy")
    rig = load_ict(ICT)
    assert template.shape == (26719, 3) and not np.allclose(template, rig.neutral), "a distinct identity"
    weights = np.load(seq / "weights.npy")
    full = rig.weights_to_vertices(weights[:5], neutral=template) - template[None]
    for region in ("mouth", "face"):
        corpus = Corpus(tmp_path, region=region)
        idx = corpus.region_vertices()
        disp = corpus.displacements("S00", seq)
        assert disp.shape == (len(weights), 3 * len(idx))
        assert np.allclose(disp[:5].reshape(5, -1, 3), full[:, idx], atol=1e-3)
        # Lip error and the MGCN's mesh work in the region's own vertex numbering.
        lips = corpus.lip_vertices()
        assert len(lips) == 20 and np.array_equal(idx[lips], rig_landmarks_48_to_67())
        tris = corpus.triangles()
        assert tris.shape[1] == 3 and tris.min() >= 0 and tris.max() < len(idx)
        assert corpus.displacement_frames("train", 4).shape[1] == 3 * len(idx)
    assert meta["num_vertices"] == 26719
    # The teacher closes ICT's lips at the bilabials too (checked in test_teacher); here the jaw moves.
    assert np.abs(disp).max() > 2.0
