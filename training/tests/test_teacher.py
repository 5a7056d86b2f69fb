"""The articulation teacher's properties, checked on the mesh it drives."""

from pathlib import Path

import numpy as np
import pytest

from gdp_train.corpus import teacher
from gdp_train.corpus.rig import load_ict, load_mediapipe

ICT = Path(__file__).resolve().parents[3] / "shared/data/ict_facekit"


@pytest.fixture(scope="module", params=["mediapipe", "ict"])
def rig(request):
    if request.param == "ict":
        if not ICT.exists():
            pytest.skip(f"{ICT} is absent (../shared is not beside the checkout)")
        return load_ict(ICT)
    return load_mediapipe()


def timeline(phones, dur=0.09, lead=0.3):
    out, t = [("pau", 0.0, lead)], lead
    for p in phones:
        out.append((p, t, t + dur))
        t += dur
    out.append(("pau", t, t + 0.4))
    return out


STYLES = [
    teacher.Style(),
    teacher.Style(gain=1.25, jaw_vs_lip=0.8, asymmetry=0.2),
    teacher.Style(gain=0.75, jaw_vs_lip=0.2, offset_s=0.02),
]


@pytest.mark.parametrize("style", STYLES)
def test_lips_meet_at_every_bilabial_centre(rig, style):
    words = ["aa", "m", "aa", "p", "ae", "b", "iy", "m", "ow", "p", "aa", "b", "ay", "m", "ah"]
    phones = timeline(words)
    n = teacher.frame_count(phones[-1][2])
    verts = rig.weights_to_vertices(teacher.weights(phones, n, rig.shape_names, style, rig.closure_coefficients()))
    gap = rig.lip_gap_mm(verts)
    for p, s, e in phones:
        if p in ("m", "b", "p"):
            centre = int(round((0.5 * (s + e) + style.offset_s) * teacher.FPS))
            assert gap[centre] < 1.0, f"{p} at {s:.2f}s: lip gap {gap[centre]:.2f} mm"
    # ...and really open on the vowels around them.
    assert gap.max() > 3.0


def test_open_vowels_open_the_jaw_more_than_close_ones(rig):
    def jaw(vowel):
        phones = timeline(["hh", vowel, "d"], dur=0.15)
        w = teacher.weights(phones, teacher.frame_count(phones[-1][2]), rig.shape_names)
        return w[:, rig.index("jawOpen")].max()

    assert jaw("aa") > jaw("ae") > jaw("iy")
    assert jaw("aa") > 2.5 * jaw("iy")


def test_rounding_is_anticipated_and_silence_relaxes(rig):
    phones = timeline(["s", "t", "r", "uw"], dur=0.1, lead=0.6)
    n = teacher.frame_count(phones[-1][2])
    w = teacher.weights(phones, n, rig.shape_names, closure=rig.closure_coefficients())
    pucker = w[:, rig.index("mouthPucker")]
    s_centre = int(0.65 * teacher.FPS)  # "s", two phones before "uw"
    assert pucker[s_centre] > 0.15, "lips already round during the s of 'strew'"
    # At rest every shape is off except the closure corrective that seals a rig's rest gap.
    moving = [k for k, name in enumerate(rig.shape_names) if name != "mouthClose"]
    assert np.abs(w[-3:, moving]).max() < 0.05, "back at rest after the final pause"
    assert np.abs(w[:3, moving]).max() < 0.05, "at rest before speech"
    gap = centre_gap(rig, rig.weights_to_vertices(w))
    assert gap[:3].max() < 0.3 and gap[-3:].max() < 0.3, "the lips relax to closed at rest"


def centre_gap(rig, verts):
    upper, lower = rig.centre_pair
    return verts[:, upper, 1] - verts[:, lower, 1]


PHONES = [p for p in teacher.TARGETS if p not in teacher.SILENCE]


@pytest.mark.parametrize("seed", range(6))
def test_every_bilabial_seals_the_lips(rig, seed):
    """Property: in random speech (any phone next to any other, 50-180 ms each, pauses between
    phrases, any style), every p/b/m of at least 50 ms keeps the inner-lip centre gap below
    0.3 mm for at least 3 frames, however open its neighbours are."""
    rng = np.random.default_rng(seed)
    phones, t = [("pau", 0.0, 0.3)], 0.3
    for _ in range(60):
        ph = "pau" if rng.random() < 0.06 else str(rng.choice(PHONES + ["p", "b", "m"] * 6))
        dur = float(rng.uniform(0.15, 0.4) if ph == "pau" else rng.uniform(0.05, 0.18))
        phones.append((ph, t, t + dur))
        t += dur
    phones.append(("pau", t, t + 0.4))
    style = teacher.Style(
        gain=float(rng.uniform(0.75, 1.25)),
        jaw_vs_lip=float(rng.uniform(0.2, 0.8)),
        asymmetry=float(rng.uniform(-0.2, 0.2)),
        smile_bias=float(rng.uniform(0, 0.25)),
        offset_s=float(rng.uniform(-0.02, 0.02)),
        anticipation_s=float(rng.uniform(0.02, 0.1)),
    )
    n = teacher.frame_count(phones[-1][2])
    w = teacher.weights(phones, n, rig.shape_names, style, rig.closure_coefficients())
    gap = centre_gap(rig, rig.weights_to_vertices(w))
    bilabials = [(p, s, e) for p, s, e in phones if p in teacher.BILABIALS]
    assert len(bilabials) > 10
    for p, s, e in bilabials:
        span = gap[
            int(np.floor((s + style.offset_s) * teacher.FPS)) : int(np.ceil((e + style.offset_s) * teacher.FPS)) + 1
        ]
        assert (span < 0.3).sum() >= 3, f"{p} at {s:.2f}-{e:.2f} s: gaps {np.round(span, 2)} mm"
    assert gap.max() > 3.0, "and the vowels still open the mouth"


def test_labiodentals_tuck_the_lower_lip(rig):
    phones = timeline(["aa", "f", "aa"], dur=0.12)
    w = teacher.weights(phones, teacher.frame_count(phones[-1][2]), rig.shape_names)
    centre = int(round((0.3 + 0.18) * teacher.FPS))
    assert w[centre, rig.index("mouthRollLower")] > 0.5


def test_unknown_phones_are_rejected():
    with pytest.raises(ValueError, match="unknown ARPAbet phone 'qq'"):
        teacher.normalise_phone("qq")


def test_no_authored_shape_passes_the_lips_through_each_other():
    # mouthClose alone is ARKit's corrective (meant with jawOpen), so it is checked with it.
    mp = load_mediapipe()
    for name in mp.shape_names:
        pose = {name: 1.0} if name != "mouthClose" else {"jawOpen": 1.0, "mouthClose": 1.0}
        gap = mp.lip_gap_mm(mp.weights_to_vertices(mp.weights(pose)[None]))[0]
        assert gap > -0.05, f"{name} at full weight: lips cross by {-gap:.2f} mm"
