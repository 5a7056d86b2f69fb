"""The shipped face glb: regenerates byte for byte, and its eyes, teeth and tongue sit where a face
has them — eyeballs behind the eye openings (the blink closes the lids in front of them), teeth
behind the lips, the lower teeth and the tongue moving with the jaw."""

import numpy as np

from gdp_train.corpus import mediapipe_shapes
from gdp_train.corpus.mediapipe_accessories import EYE_RINGS, accessories, open_eyes
from gdp_train.corpus.mediapipe_landmarks import LOWER_INNER, UPPER_INNER
from gdp_train.features import ROOT
from gdp_train.gltf_rig import read_glb


def test_committed_glb_is_what_the_code_writes(tmp_path):
    neutral, _, tris, names, deltas, _ = mediapipe_shapes.build()
    out = tmp_path / "face.glb"
    mediapipe_shapes.write_face_glb(out, neutral, tris, names, deltas)
    assert out.read_bytes() == (ROOT / "assets/face/mediapipe_face.glb").read_bytes(), (
        "run python -m gdp_train.corpus.mediapipe_shapes"
    )
    doc, _ = read_glb(out)
    assert [m["name"] for m in doc["meshes"]] == ["face", "eye_R", "eye_L", "teeth_upper", "teeth_lower", "tongue"]
    assert "mouthPressLeft" in doc["meshes"][0]["extras"]["targetNames"]


def test_eyes_teeth_and_tongue_sit_inside_the_face():
    neutral, _, tris, names, deltas, _ = mediapipe_shapes.build()
    jaw = deltas[names.index("jawOpen")]
    parts = {p["name"]: p for p in accessories(neutral, jaw)}
    assert len(open_eyes(tris)) == len(tris) - 28, "14 triangles opened in each eye"
    blink = {"R": deltas[names.index("eyeBlink_R")], "L": deltas[names.index("eyeBlink_L")]}
    for side, ring in EYE_RINGS.items():
        eye = parts[f"eye_{side}"]["positions"]
        lids = neutral[ring] + blink[side][ring]
        assert eye[:, 2].max() < neutral[ring, 2].max(), "the cornea is behind the eye opening"
        assert eye[:, 2].max() < lids[:, 2].max(), "and behind the closed lids"
        centre = neutral[ring].mean(0)
        assert np.linalg.norm(eye.mean(0)[:2] - centre[:2]) < 1.0, "centred on the opening"
    lip_front = min(neutral[UPPER_INNER, 2].max(), neutral[LOWER_INNER, 2].max())
    for name in ("teeth_upper", "teeth_lower", "tongue"):
        assert parts[name]["positions"][:, 2].max() < lip_front, f"{name} is behind the lips"
    for name in ("teeth_lower", "tongue"):
        moved = parts[name]["targets"]["jawOpen"]
        assert moved[:, 1].mean() < 0.5 * jaw[14, 1], f"{name} goes down with the jaw"
    assert "targets" not in parts["teeth_upper"], "the upper teeth belong to the skull"
