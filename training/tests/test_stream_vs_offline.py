"""The live path against the offline one on the shared real recordings: `gdp stream` (PCM on stdin,
the shipped model through the shipped streaming encoder, at most 200 ms of look-ahead) against `gdp
animate` (the same model, offline features of the whole clip). The openness correlation within 0.05
of offline; closure on p/b/m at most one of the 18 bilabials short of offline (measured with the
many-voices pair: 17 of 18, offline 18); each clip's mean vertex distance at most 0.45 of the offline
face's own motion (the mean distance of its frames from the clip's mean face): measured 0.21, 0.39,
0.41 (0.13, 0.26, 0.15 mm, on a face that moves 0.64, 0.66, 0.37 mm); Whisper's own weights streamed
reach 0.61 and the encoder tuned for the previous default 0.60, so the bound tells a stream encoder
fitted to this model from one that is not. A bound in millimetres would track how much the model
moves the face rather than how closely the stream follows it (the previous default, mumbling at half
the opening, streamed 0.10-0.14 mm at 0.29-0.52 of its motion); the distance is reported, not a
target (issue 29). And the lips move no more jerkily than 1.75 times offline (the lip gap's mean
frame-to-frame second difference; measured 1.26 times)."""

import numpy as np
import pytest

from gdp_train import lipsync
from gdp_train.corpus.real_speech import aligned_clips
from gdp_train.features import ROOT, gdp_binary
from gdp_train.stream_route import Recorder

REAL = ROOT.parent / "shared/data/real_speech"
needs_shared = pytest.mark.skipif(not REAL.exists(), reason=f"{REAL} is absent (../shared is not beside the checkout)")


@needs_shared
def test_stream_matches_offline_on_real_speech(kernel_path):
    rec = Recorder(gdp_binary(), env=kernel_path)
    scores = {"offline": lipsync.EMPTY, "stream": lipsync.EMPTY}
    jerk = {"offline": [], "stream": []}
    for audio, phones in aligned_clips(REAL):
        for name, gap in (("offline", rec.offline(audio)), ("stream", rec.stream(audio))):
            scores[name] += lipsync.score(gap, phones, 60.0)
            jerk[name].append(np.abs(np.diff(gap, 2)))
        a, b = rec.recordings["offline"][audio], rec.recordings["stream"][audio]
        assert a.shape == b.shape, (a.shape, b.shape)
    assert max(rec.lookahead_ms) <= 200, rec.lookahead_ms  # issue 29: at most 200 ms
    by_clip = {audio: float(d.mean()) for audio, d in rec.distances_mm().items()}
    motion_by_clip = rec.offline_motion_mm()
    distances, motion = list(by_clip.values()), [motion_by_clip[audio] for audio in by_clip]
    relative = [d / m for d, m in zip(distances, motion)]
    rows = {k: v.row() for k, v in scores.items()}
    jerk_ratio = float(np.concatenate(jerk["stream"]).mean() / np.concatenate(jerk["offline"]).mean())
    print(
        {
            "mean_vertex_distance_mm": distances,
            "offline_motion_mm": motion,
            "distance_of_motion": relative,
            "lip_gap_jerk_vs_offline": jerk_ratio,
            **rows,
        }
    )
    assert jerk_ratio <= 1.75, jerk_ratio
    assert max(relative) <= 0.45, (relative, distances, motion)
    one_bilabial = 1 / rows["offline"]["bilabials"]
    assert rows["stream"]["closure_rate"] >= rows["offline"]["closure_rate"] - one_bilabial - 1e-9, rows
    assert abs(rows["stream"]["openness_correlation"] - rows["offline"]["openness_correlation"]) <= 0.05, rows
