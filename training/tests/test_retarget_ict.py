"""Retargeting onto a real character: ICT-FaceKit (53 ARKit shapes under its own `_L`/`_R` names, another
topology), built into a glb at test time (never committed), animated by `gdp animate --character` on the
shared real recordings. Its lips must close on p/b/m as often as the source animation's (at most one bilabial apart)."""

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from gdp_train import lipsync
from gdp_train.corpus.real_speech import aligned_clips
from gdp_train.corpus.rig import load_ict, load_mediapipe
from gdp_train.features import ROOT, gdp_binary
from gdp_train.gltf_rig import read_glb, read_weight_animation, write_glb

SHARED = ROOT.parent / "shared/data"
ICT, REAL = SHARED / "ict_facekit", SHARED / "real_speech"
needs_shared = pytest.mark.skipif(
    not (ICT.exists() and REAL.exists()), reason=f"{ICT} or {REAL} is absent (../shared is not beside the checkout)"
)
MM = 1000.0


def ict_character(path: Path):
    rig = load_ict(ICT)
    write_glb(
        path,
        [
            {
                "name": "ict_head",
                "positions": rig.neutral / MM,
                "triangles": rig.triangles,
                "targets": {n: d / MM for n, d in zip(rig.shape_names, rig.deltas)},
            }
        ],
    )
    return rig


@needs_shared
def test_ict_head_closes_its_lips_as_the_source_does(tmp_path):
    character = tmp_path / "ict.glb"
    ict = ict_character(character)
    upper, lower = ict.centre_pair
    source_pair = load_mediapipe().centre_pair
    totals = {"source": lipsync.EMPTY, "ict": lipsync.EMPTY}
    clips = aligned_clips(REAL)
    assert len(clips) >= 3
    for audio, phones in clips:
        src, out = tmp_path / f"{audio.stem}.npy", tmp_path / f"{audio.stem}_ict.glb"
        subprocess.run([str(gdp_binary()), "animate", str(audio), "--out", str(src)], check=True, capture_output=True)
        done = subprocess.run(
            [str(gdp_binary()), "animate", str(audio), "--character", str(character), "--out", str(out)],
            check=True,
            capture_output=True,
            text=True,
        )
        assert "20 of 53 morph targets driven" in done.stderr and "lacks shapes" not in done.stderr, done.stderr
        source_gap = lipsync.centre_gap_mm(np.load(src), *source_pair)
        weights = read_weight_animation(out)[0]  # [T, 53] for the head node
        pair = ict.neutral[[upper, lower]][None] + np.einsum("tk,kvc->tvc", weights, ict.deltas[:, [upper, lower]])
        ict_gap = (pair[:, 0, 1] - pair[:, 1, 1]).astype(np.float64)
        totals["source"] += lipsync.score(source_gap, phones, 60.0)
        totals["ict"] += lipsync.score(ict_gap, phones, 60.0)
    rows = {k: v.row() for k, v in totals.items()}
    print(json.dumps(rows, indent=1))
    assert totals["source"].bilabials >= 15
    # At most one bilabial apart (of 18, a step of 0.056). Measured: ICT 17, source 16 with the even
    # encoder windows; 18 and 18 with the fixed 5 s ones.
    one_bilabial = 1 / totals["source"].bilabials
    assert abs(rows["ict"]["closure_rate"] - rows["source"]["closure_rate"]) <= one_bilabial + 1e-9, rows
    assert rows["ict"]["openness_correlation"] > 0.5, rows


@needs_shared
def test_ict_character_file_opens_in_the_validator_and_blender(tmp_path):
    character = tmp_path / "ict.glb"
    ict_character(character)
    out = tmp_path / "ict_talking.glb"
    clip = ROOT / "tests/data/speech/espeak_fox_16k.wav"
    subprocess.run(
        [str(gdp_binary()), "animate", str(clip), "--character", str(character), "--out", str(out)],
        check=True,
        capture_output=True,
    )
    doc, _ = read_glb(out)
    assert doc["meshes"][0]["extras"]["targetNames"][10] == "eyeBlink_L"
    required = __import__("os").environ.get("GDP_REQUIRE_CLIENTS") == "1"
    if shutil.which("node") is None or shutil.which("blender") is None:
        assert not required, "node and blender are required (GDP_REQUIRE_CLIENTS=1)"
        pytest.skip("node or blender not installed")
    node_path = subprocess.run(
        ["bash", str(ROOT / "scripts/install-gltf-validator.sh")], check=True, capture_output=True, text=True
    ).stdout.strip()
    report = subprocess.run(
        ["node", str(ROOT / "scripts/validate-gltf.mjs"), str(out)],
        capture_output=True,
        text=True,
        env={**__import__("os").environ, "NODE_PATH": node_path},
    )
    line = json.loads(report.stdout.splitlines()[0])
    assert line["errors"] == 0, line
    imported = subprocess.run(
        [
            "blender",
            "--background",
            "-noaudio",  # no PulseAudio client (it would make a runtime folder in TMPDIR)
            "--factory-startup",
            "--python",
            str(ROOT / "scripts/blender_import_check.py"),
            "--",
            str(out),
        ],
        capture_output=True,
        text=True,
    )
    seen = json.loads(
        next(line for line in imported.stdout.splitlines() if line.startswith("GDP_BLENDER "))[len("GDP_BLENDER ") :]
    )
    head = seen["meshes"][0]
    assert len(head["shape_keys"]) == 53 and head["curves"]["jawOpen"]["keys"] == 306, {
        k: v for k, v in head.items() if k != "curves"
    }
