"""The articulation teacher: an ARPAbet phone timeline -> ARKit blendshape weight curves at 60 fps.

Coarticulation follows Cohen & Massaro's dominance model: each phone i has, per articulatory
parameter, a target T_i and a dominance D_i(t) = a_i * exp(-theta_i * |t - c_i|), and the curve is
sum_i D_i T_i / sum_i D_i. Parameters are articulatory (jaw opening, lip closure, rounding, spread,
lower-lip tuck), mapped to blendshapes at the end, so constraints hold on the mesh: closure is
applied as mouthClose = closure * jawOpen (ARKit's corrective), which makes the lips meet at the
centre of every p/b/m however open the jaw is. Rounding (uw, ow, w, ...) has a wide, earlier
dominance: it is anticipated. Silence has a rest target with moderate dominance, so the face relaxes.

The seal: dominance blending alone lets a neighbouring vowel's funnel or a stretch hold the lips a
millimetre apart at a p/b/m, which a viewer reads as a missed closure. So on top of it a seal curve
is 1 over each bilabial's whole closure interval (held through an m) with SEAL_RAMP_S raised-cosine
ramps on either side, and over the inside of every pause of at least REST_SEAL_MIN_S (at rest the
lips relax to closed); where it is on, closure is full and the shapes that part the lips (funnel,
pucker, stretch, upper-lip raise, lower-lip drop) are scaled by 1 - seal. How long the lips stay
sealed is our reading: the paper's teacher is VOCASET's capture, where a p/b/m closes for its whole
phone.

Shapes: phones [(phone, start_s, end_s)] -> weights [T, K] over the rig's shape names.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FPS = 60.0
PARAMS = ["jaw", "closure", "round", "funnel", "spread", "tuck", "upper_up", "press"]

# Articulatory targets per ARPAbet phone (stress digits are stripped). Unlisted params are 0.
TARGETS: dict[str, dict[str, float]] = {
    "aa": {"jaw": 0.62},
    "ae": {"jaw": 0.52, "spread": 0.35},
    "ah": {"jaw": 0.42},
    "ax": {"jaw": 0.28},
    "ao": {"jaw": 0.48, "round": 0.35, "funnel": 0.3},
    "aw": {"jaw": 0.5, "round": 0.25},
    "ay": {"jaw": 0.5, "spread": 0.2},
    "eh": {"jaw": 0.38, "spread": 0.3},
    "er": {"jaw": 0.22, "round": 0.3, "funnel": 0.35},
    "ey": {"jaw": 0.32, "spread": 0.45},
    "ih": {"jaw": 0.22, "spread": 0.4},
    "iy": {"jaw": 0.12, "spread": 0.7},
    "ow": {"jaw": 0.34, "round": 0.55, "funnel": 0.45},
    "oy": {"jaw": 0.38, "round": 0.45},
    "uh": {"jaw": 0.2, "round": 0.45},
    "uw": {"jaw": 0.12, "round": 0.85, "funnel": 0.25},
    "p": {"jaw": 0.08, "closure": 1.0, "press": 0.5},
    "b": {"jaw": 0.08, "closure": 1.0, "press": 0.35},
    "m": {"jaw": 0.08, "closure": 1.0, "press": 0.25},
    "f": {"jaw": 0.1, "tuck": 0.85, "upper_up": 0.3},
    "v": {"jaw": 0.1, "tuck": 0.8, "upper_up": 0.25},
    "w": {"jaw": 0.12, "round": 0.9},
    # The bilabial approximant [β] (Spanish "la boca"): the lips approach without meeting, not sealed.
    "bh": {"jaw": 0.1, "closure": 0.55},
    "r": {"jaw": 0.16, "round": 0.4, "funnel": 0.3},
    "sh": {"jaw": 0.14, "round": 0.35, "funnel": 0.6},
    "zh": {"jaw": 0.14, "round": 0.35, "funnel": 0.6},
    "ch": {"jaw": 0.14, "round": 0.3, "funnel": 0.55},
    "jh": {"jaw": 0.14, "round": 0.3, "funnel": 0.55},
    "th": {"jaw": 0.16, "spread": 0.1},
    "dh": {"jaw": 0.16, "spread": 0.1},
    "s": {"jaw": 0.08, "spread": 0.35},
    "z": {"jaw": 0.08, "spread": 0.3},
    "t": {"jaw": 0.14},
    "d": {"jaw": 0.14},
    "n": {"jaw": 0.14},
    "l": {"jaw": 0.2},
    "k": {"jaw": 0.2},
    "g": {"jaw": 0.2},
    "ng": {"jaw": 0.18},
    "hh": {"jaw": 0.3},
    "y": {"jaw": 0.14, "spread": 0.45},
    "pau": {},
    "sil": {},
    "sp": {},
}
SILENCE = {"pau", "sil", "sp", ""}
VOWELS = {"aa", "ae", "ah", "ax", "ao", "aw", "ay", "eh", "er", "ey", "ih", "iy", "ow", "oy", "uh", "uw"}
ROUNDED = {"uw", "ow", "w", "uh", "oy", "ao", "r", "sh", "zh", "ch", "jh", "er"}
BILABIALS = {"p", "b", "m"}
SEAL_RAMP_S = 0.03  # 20-40 ms from open to sealed lips
REST_SEAL_MIN_S = 0.12  # pauses at least this long relax the lips to closed
REST_SEAL_MARGIN_S = 0.04  # ...after this long inside the pause (none at the clip's ends)
ALIASES = {"axr": "er", "ix": "ih", "ux": "uw", "dx": "d", "nx": "n", "el": "l", "em": "m", "en": "n", "hv": "hh"}


def normalise_phone(phone: str) -> str:
    p = phone.strip().lower().rstrip("012")
    p = ALIASES.get(p, p)
    if p not in TARGETS:
        raise ValueError(f"unknown ARPAbet phone {phone!r}")
    return p


@dataclass(frozen=True)
class Style:
    """A speaking style (one subject's): gains and timing of the articulation."""

    gain: float = 1.0  # overall articulation strength
    jaw_vs_lip: float = 0.5  # 0 = lips do the work, 1 = the jaw does
    asymmetry: float = 0.0  # > 0: the subject's left side moves more
    smile_bias: float = 0.0  # constant mouthSmile
    offset_s: float = 0.0  # articulation leads (<0) or lags (>0) the audio
    anticipation_s: float = 0.06  # how early rounding starts


def dominance(
    t: np.ndarray, centre: float, half_len: float, strength: float, before: float, after: float
) -> np.ndarray:
    dt = t - centre
    spread = np.where(dt < 0, before, after) + half_len
    return strength * np.exp(-np.abs(dt) / spread)


def articulation(phones: list[tuple[str, float, float]], n_frames: int, style: Style) -> dict[str, np.ndarray]:
    """Per-parameter curves [T] in [0, 1]."""
    t = np.arange(n_frames) / FPS - style.offset_s
    num = {p: np.zeros(n_frames) for p in PARAMS}
    den = {p: np.full(n_frames, 1e-6) for p in PARAMS}
    for phone, start, end in phones:
        ph = normalise_phone(phone)
        centre, half = 0.5 * (start + end), 0.5 * (end - start)
        target = TARGETS[ph]
        for p in PARAMS:
            strength, before, after, reach = 1.0, 0.035, 0.035, half
            if ph in SILENCE:
                strength, before, after = 1.5, 0.05, 0.05
            elif p == "closure" and target.get("closure", 0) > 0:
                # Very dominant but short: the lips must meet at the centre and part for the vowel.
                strength, before, after, reach = 40.0, 0.012, 0.012, 0.01
            elif p == "jaw" and ph in VOWELS:
                strength = 2.0
            elif p in ("round", "funnel") and ph in ROUNDED:
                strength, before, after = 2.0, 0.04 + style.anticipation_s, 0.03
                centre_p = centre - style.anticipation_s * 0.5
                d = dominance(t, centre_p, half, strength, before, after)
                num[p] += d * target.get(p, 0.0)
                den[p] += d
                continue
            elif p == "tuck" and target.get("tuck", 0) > 0:
                strength, before, after, reach = 12.0, 0.015, 0.015, 0.02
            d = dominance(t, centre, reach, strength, before, after)
            num[p] += d * target.get(p, 0.0)
            den[p] += d
    return {p: np.clip(num[p] / den[p], 0.0, 1.0) for p in PARAMS}


def _ramp(x: np.ndarray) -> np.ndarray:
    """Raised cosine from 0 (x <= 0) to 1 (x >= 1)."""
    return 0.5 - 0.5 * np.cos(np.pi * np.clip(x, 0.0, 1.0))


def seal(phones: list[tuple[str, float, float]], n_frames: int, offset_s: float = 0.0) -> np.ndarray:
    """[T] in [0, 1]: 1 while the lips must be sealed (p/b/m, the inside of long pauses), with ramps."""
    t = np.arange(n_frames) / FPS - offset_s
    out = np.zeros(n_frames)
    first, last = (phones[0][1], phones[-1][2]) if phones else (0.0, 0.0)
    for phone, start, end in phones:
        ph = normalise_phone(phone)
        if ph in BILABIALS:
            a, b = start, end
        elif ph in SILENCE and end - start >= REST_SEAL_MIN_S:
            a = start if start <= first else start + REST_SEAL_MARGIN_S
            b = end if end >= last else end - REST_SEAL_MARGIN_S
        else:
            continue
        rise = _ramp((t - (a - SEAL_RAMP_S)) / SEAL_RAMP_S) if a > first else (t >= a - 1e-9).astype(float)
        fall = _ramp(((b + SEAL_RAMP_S) - t) / SEAL_RAMP_S) if b < last else (t <= b + 1e-9).astype(float)
        out = np.maximum(out, np.minimum(rise, fall))
    return out


def weights(
    phones: list[tuple[str, float, float]],
    n_frames: int,
    shape_names: list[str],
    style: Style = Style(),
    closure: tuple[float, float] = (1.0, 0.0),
) -> np.ndarray:
    """[T, K] ARKit weights for a rig whose shapes are `shape_names`; `closure` = the rig's
    (alpha, beta) with mouthClose = alpha * jawOpen + beta meeting the lips (Rig.closure_coefficients)."""
    a = articulation(phones, n_frames, style)
    sealed = seal(phones, n_frames, style.offset_s)
    a["closure"] = np.maximum(a["closure"], sealed)
    for p in ("round", "funnel", "spread", "upper_up"):
        a[p] = a[p] * (1.0 - sealed)
    lip = style.gain * (1.5 - style.jaw_vs_lip)
    jaw_gain = style.gain * (0.5 + style.jaw_vs_lip)
    left, right = 1.0 + style.asymmetry, 1.0 - style.asymmetry
    jaw = np.clip(a["jaw"] * jaw_gain, 0.0, 1.0)
    out = {
        "jawOpen": jaw,
        "mouthClose": a["closure"] * (closure[0] * jaw + closure[1]),
        "mouthPucker": np.clip(a["round"] * lip, 0, 1),
        "mouthFunnel": np.clip(a["funnel"] * lip, 0, 1),
        "mouthRollLower": np.clip(a["tuck"] * lip * 0.9, 0, 1),
        "mouthPress_L": a["press"] * left,
        "mouthPress_R": a["press"] * right,
        "mouthStretch_L": np.clip(a["spread"] * lip * 0.6 * left, 0, 1),
        "mouthStretch_R": np.clip(a["spread"] * lip * 0.6 * right, 0, 1),
        "mouthSmile_L": np.clip(style.smile_bias * left + a["spread"] * 0.3, 0, 1),
        "mouthSmile_R": np.clip(style.smile_bias * right + a["spread"] * 0.3, 0, 1),
        "mouthUpperUp_L": np.clip(a["upper_up"] * lip * left, 0, 1),
        "mouthUpperUp_R": np.clip(a["upper_up"] * lip * right, 0, 1),
        "mouthLowerDown_L": np.clip(jaw * 0.3 * left * (1 - a["closure"]), 0, 1),
        "mouthLowerDown_R": np.clip(jaw * 0.3 * right * (1 - a["closure"]), 0, 1),
    }
    w = np.zeros((n_frames, len(shape_names)), dtype=np.float32)
    for k, name in enumerate(shape_names):
        if name in out:
            w[:, k] = out[name]
    return w


def frame_count(duration_s: float) -> int:
    return int(round(duration_s * FPS))
