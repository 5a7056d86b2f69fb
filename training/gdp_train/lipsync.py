"""Lip sync as a viewer sees it: do the lips meet on p/b/m, and does the mouth open with the vowels?

Measured on the inner-lip centre pair of the rig (MediaPipe landmarks 13/14; ICT-FaceKit's iBUG 62/66)
as the vertical gap upper minus lower, y up, in mm, against the clip's phone timeline:

- closure rate: the share of p/b/m phones whose smallest gap within the phone's span ±1 frame is below
  25 % of the median of the open-vowel maxima (AA AE AH AO AW AY EH) of the same animation; a clip
  with no open vowel has no such threshold, so its p/b/m are not judged (left out of the count, not
  counted as open);
- median gap at p/b/m (mm): the median of those smallest gaps (every p/b/m's);
- openness correlation: Pearson's r between the gap and a curve that is 1 on open vowels, 0 on p/b/m
  and silence and 0.4 elsewhere, smoothed by a 7-frame moving average;
- rest gap (mm): in every pause of 0.3 s or more, the median gap over the pause less 0.1 s at each end
  (the lips may still be closing or already opening there): a character waiting to speak rests its
  lips together.

Mean vertex error cannot see any of this: a face that never closes its lips scores well if it is
half-open all the time.

Shapes: gap [T] (mm); phones [(arpabet, start_s, end_s)].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .corpus.teacher import BILABIALS, SILENCE, normalise_phone

OPEN_VOWELS = {"aa", "ae", "ah", "ao", "aw", "ay", "eh"}
CLOSED_FRACTION = 0.25
SMOOTH_FRAMES = 7
REST_PAUSE_S = 0.3
REST_EDGE_S = 0.1


def centre_gap_mm(vertices: np.ndarray, upper: int, lower: int) -> np.ndarray:
    """[T, N, 3] -> [T]: vertical gap of one inner-lip pair (upper y minus lower y), mm."""
    return (vertices[:, upper, 1] - vertices[:, lower, 1]).astype(np.float64)


def phone_span(start_s: float, end_s: float, fps: float, n_frames: int) -> slice:
    """Frames a phone covers, widened by one frame each side, clipped to the animation."""
    first = max(0, int(np.floor(start_s * fps)) - 1)
    last = min(n_frames, int(np.ceil(end_s * fps)) + 1)
    return slice(first, max(first + 1, last))


def openness_target(phones: list[tuple[str, float, float]], n_frames: int, fps: float) -> np.ndarray:
    """[T]: 1 on open vowels, 0 on p/b/m and silence, 0.4 elsewhere, smoothed over 7 frames."""
    target = np.zeros(n_frames)
    t = (np.arange(n_frames) + 0.5) / fps
    for phone, start, end in phones:
        p = normalise_phone(phone)
        value = 1.0 if p in OPEN_VOWELS else 0.0 if (p in BILABIALS or p in SILENCE) else 0.4
        target[(t >= start) & (t < end)] = value
    kernel = np.ones(SMOOTH_FRAMES) / SMOOTH_FRAMES
    padded = np.pad(target, SMOOTH_FRAMES // 2, mode="edge")
    return np.convolve(padded, kernel, mode="valid")


def _summary(statistic, values: list[float]) -> float:
    """`statistic` of `values`, NaN when there are none (a clip without p/b/m or open vowels)."""
    return float(statistic(values)) if values else float("nan")


@dataclass
class LipSync:
    """One clip's (or a pool of clips') lip-sync scores."""

    bilabials: int  # p/b/m phones judged (those of clips with an open vowel to measure closure against)
    closed: int  # of those, how many closed the lips
    bilabial_gaps_mm: list[float]  # the smallest gap at each p/b/m
    correlations: list[float]  # openness correlation per clip
    open_vowel_gaps_mm: list[float]  # the largest gap at each open vowel (how far the mouth opens)
    rest_gaps_mm: list[float]  # the median gap inside each pause of REST_PAUSE_S or more

    @property
    def closure_rate(self) -> float:
        return self.closed / self.bilabials if self.bilabials else float("nan")

    # The pooled statistics (NaN when a clip has no p/b/m or no open vowel): the median gap at p/b/m,
    # the median opening on open vowels (a mouth that closes must still open), and the mean and worst
    # openness correlation over clips, and the median rest gap over pauses.
    median_gap_mm = property(lambda self: _summary(np.median, self.bilabial_gaps_mm))
    open_vowel_gap_mm = property(lambda self: _summary(np.median, self.open_vowel_gaps_mm))
    openness_correlation = property(lambda self: _summary(np.mean, self.correlations))
    worst_correlation = property(lambda self: _summary(np.min, self.correlations))
    rest_gap_mm = property(lambda self: _summary(np.median, self.rest_gaps_mm))

    def __add__(self, other: "LipSync") -> "LipSync":
        return LipSync(
            self.bilabials + other.bilabials,
            self.closed + other.closed,
            self.bilabial_gaps_mm + other.bilabial_gaps_mm,
            self.correlations + other.correlations,
            self.open_vowel_gaps_mm + other.open_vowel_gaps_mm,
            self.rest_gaps_mm + other.rest_gaps_mm,
        )

    def row(self) -> dict:
        return {
            "bilabials": self.bilabials,
            "closure_rate": self.closure_rate,
            "median_gap_mm": self.median_gap_mm,
            "open_vowel_gap_mm": self.open_vowel_gap_mm,
            "openness_correlation": self.openness_correlation,
            "worst_correlation": self.worst_correlation,
            "pauses": len(self.rest_gaps_mm),
            "rest_gap_mm": self.rest_gap_mm,
        }


EMPTY = LipSync(0, 0, [], [], [], [])


def rest_gaps(gap_mm: np.ndarray, phones: list[tuple[str, float, float]], fps: float) -> list[float]:
    """The median gap inside each pause of REST_PAUSE_S or more (adjacent silence phones joined),
    REST_EDGE_S trimmed at each end."""
    pauses: list[list[float]] = []
    for phone, start, end in phones:
        if normalise_phone(phone) not in SILENCE:
            continue
        if pauses and abs(pauses[-1][1] - start) < 1e-6:
            pauses[-1][1] = end
        else:
            pauses.append([start, end])
    out = []
    for start, end in pauses:
        if end - start < REST_PAUSE_S:
            continue
        first, last = (
            int(np.ceil((start + REST_EDGE_S) * fps)),
            min(len(gap_mm), int(np.floor((end - REST_EDGE_S) * fps))),
        )
        if last > first:
            out.append(float(np.median(gap_mm[first:last])))
    return out


@dataclass
class Bilabial:
    """One p/b/m of a clip as the closure score judges it."""

    phone: str
    before: str  # the phone before it ("" at the clip's start)
    after: str  # the phone after it ("" at the clip's end)
    start_s: float
    end_s: float
    gap_mm: float  # the smallest gap within the phone's span (±1 frame, and any extra frames asked for)
    threshold_mm: float  # CLOSED_FRACTION of the clip's median open-vowel maximum; NaN with no open vowel

    @property
    def closed(self) -> bool:
        return bool(self.gap_mm < self.threshold_mm)


def open_vowel_maxima(gap_mm: np.ndarray, phones: list[tuple[str, float, float]], fps: float) -> list[float]:
    """The largest gap at each open vowel of the clip (how far the mouth opens)."""
    n = len(gap_mm)
    return [
        float(gap_mm[phone_span(s, e, fps, n)].max())
        for p, s, e in phones
        if s * fps < n and normalise_phone(p) in OPEN_VOWELS
    ]


def bilabials(
    gap_mm: np.ndarray, phones: list[tuple[str, float, float]], fps: float, extra_frames: int = 0
) -> list[Bilabial]:
    """Every p/b/m that starts inside the animation [T], its smallest gap within its span widened by
    `extra_frames` more each side (0: the closure score's own span), judged against the clip's
    threshold."""
    n = len(gap_mm)
    maxima = open_vowel_maxima(gap_mm, phones, fps)
    threshold = CLOSED_FRACTION * float(np.median(maxima)) if maxima else float("nan")
    names = [normalise_phone(p) for p, _, _ in phones]
    out = []
    for i, (_, s, e) in enumerate(phones):
        if names[i] not in BILABIALS or s * fps >= n:
            continue
        span = phone_span(s, e, fps, n)
        wide = slice(max(0, span.start - extra_frames), min(n, span.stop + extra_frames))
        before = names[i - 1] if i > 0 else ""
        after = names[i + 1] if i + 1 < len(names) else ""
        out.append(Bilabial(names[i], before, after, s, e, float(gap_mm[wide].min()), threshold))
    return out


def score(gap_mm: np.ndarray, phones: list[tuple[str, float, float]], fps: float) -> LipSync:
    """Lip-sync scores of one clip's centre gap [T] against its phones."""
    n = len(gap_mm)
    open_maxima = open_vowel_maxima(gap_mm, phones, fps)
    judged_bilabials = bilabials(gap_mm, phones, fps)
    minima = [b.gap_mm for b in judged_bilabials]
    judged = len(minima) if open_maxima else 0
    closed = sum(b.closed for b in judged_bilabials)
    target = openness_target(phones, n, fps)
    corr = []
    if n > 2 and np.std(gap_mm) > 1e-9 and np.std(target) > 1e-9:
        corr = [float(np.corrcoef(gap_mm, target)[0, 1])]
    return LipSync(judged, closed, minima, corr, open_maxima, rest_gaps(gap_mm, phones, fps))


def worst_speaker(correlations: dict[str, float]) -> tuple[str, float] | None:
    """The speaker (or clip) whose openness correlation is lowest, among those that have one (a
    speaker with no open vowel or a mouth that never moves has none); None when none has."""
    finite = {k: r for k, r in correlations.items() if np.isfinite(r)}
    if not finite:
        return None
    name = min(finite, key=finite.get)
    return name, finite[name]
