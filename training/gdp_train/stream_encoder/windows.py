"""The encoder passes a stream makes, as gdp-core's `stream` does them, and the GdpNet windows it
builds from them (the Python twin of `gdp_core::stream::Streamer`, for training and scoring the
streaming encoder).

Every `hop` feature frames (20 ms each) the stream encodes the last `context + hop + right` frames
of audio (fewer at its start), its log-mel normalised to the loudest value of the passes so far. An
animation frame is made from the first pass that reaches `right` frames past the last feature its
GdpNet window reads (the stream's end standing in for the future at the end), and every row of its
window comes from that one pass: each frame's features are the freshest encoding of them, seen with
as much future as the look-ahead allows. Rows the pass one hop before also has are blended with its,
`PASS_BLEND` times how early in the hop the frame falls (gdp-core's `stream::PASS_BLEND`: frames
switch passes every hop, and unblended the face jumps there); not after a pass without its whole
context, nor from the stream's last pass.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
import torch

from ..whisper_mel import log10_mel, normalise
from .whisper_encoder import WhisperEncoder

SAMPLES_PER_FEATURE = 320  # 16 kHz, 50 fps
PASS_BLEND = 0.5  # as gdp_core::stream::PASS_BLEND
MEL_HOP = SAMPLES_PER_FEATURE // 2  # Whisper's mel frames: 10 ms, two to a feature frame


def feature_frames(n_samples: int) -> int:
    """Feature frames of `n_samples` at 16 kHz as the offline front-end counts them (and a stream
    once it has ended): its mel frames, two to a feature, the last one alone rounded up."""
    return -(-(n_samples // MEL_HOP) // 2)


NAME = re.compile(r"^whisper-tiny\.en-stream-c(\d+)-h(\d+)-r(\d+)$")


@dataclass(frozen=True)
class StreamWindow:
    """Feature frames (20 ms) of past context, hop and right context per encoder pass."""

    context: int
    hop: int
    right: int

    @classmethod
    def from_name(cls, name: str) -> "StreamWindow":
        """`whisper-tiny.en-stream-c<ms>-h<ms>-r<ms>`, as gdp-core names stream windows."""
        m = NAME.match(name)
        if not m or any(int(v) % 20 for v in m.groups()):
            raise ValueError(f"{name!r}: expected whisper-tiny.en-stream-c<ms>-h<ms>-r<ms> in multiples of 20 ms")
        c, h, r = (int(v) // 20 for v in m.groups())
        if h == 0:
            raise ValueError(f"{name!r}: the hop must be at least 20 ms")
        return cls(c, h, r)

    @property
    def name(self) -> str:
        return f"whisper-tiny.en-stream-c{self.context * 20}-h{self.hop * 20}-r{self.right * 20}"

    @property
    def frames(self) -> int:
        """Feature frames one pass encodes (once the stream is that long)."""
        return self.context + self.hop + self.right

    def pass_end(self, last_feature: int, n_features: int) -> int:
        """The end (exclusive, in feature frames) of the first pass that reaches `right` frames past
        `last_feature`; the last pass ends with the stream."""
        return min(self.regular_pass_end(last_feature), n_features)

    def regular_pass_end(self, last_feature: int) -> int:
        """`pass_end` before the stream's end cuts it: a pass of the stream's regular hops if it is
        at most the stream's length, else the frame is made from the stream's last pass."""
        return self.hop * math.ceil((last_feature + 1 + self.right) / self.hop)


@dataclass(frozen=True)
class GdpNetWindowing:
    """How GdpNet's windows read the features: W frames, `past` of them before the animated one,
    at `fps` from features at `feature_fps` (linear interpolation, as `SpeechFeatures::resample`)."""

    w: int
    past: int
    fps: float
    feature_fps: float = 50.0

    @property
    def step(self) -> float:
        return float(np.float32(self.feature_fps)) / float(np.float32(self.fps))

    def counts(self, n_samples: int) -> tuple[int, int]:
        """(feature frames, animation frames) of a clip of `n_samples` at 16 kHz."""
        n_feat = feature_frames(n_samples)
        return n_feat, max(1, round(n_feat * self.fps / self.feature_fps))

    def rows(self, t: int, n_feat: int, n_anim: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Frame t's window: (lo, hi, frac) [W] into the features."""
        j = np.clip(np.arange(t - self.past, t - self.past + self.w), 0, n_anim - 1)
        pos = np.minimum(j * self.step, n_feat - 1)
        lo = np.floor(pos).astype(np.int64)
        return lo, np.minimum(lo + 1, n_feat - 1), (pos - lo).astype(np.float32)


def pass_mel(audio: torch.Tensor, window: StreamWindow, end: int, peak: torch.Tensor) -> tuple[int, torch.Tensor]:
    """(first feature frame, log-mel [T_mel, 80] normalised to `peak`) of the pass ending at feature `end`."""
    start = max(end - window.frames, 0)
    s0, s1 = start * SAMPLES_PER_FEATURE, min(end * SAMPLES_PER_FEATURE, len(audio))
    return start, normalise(log10_mel(audio[s0:s1]), peak)


def pass_peaks(audio: torch.Tensor, window: StreamWindow) -> dict[int, torch.Tensor]:
    """{end of each pass the stream of `audio` [N] makes: the peak its log-mel is normalised to}.
    The stream's running peak is the loudest log10 mel value of every pass so far, its own included:
    each pass's mel is of its own audio, so its edge frames (reflection-padded) count too, and the
    whole clip's mel would differ from it at the stream's start, until the loudest frame so far is
    a pass's inner one. Passes end every hop while their audio has arrived, and the last with the
    stream (feature frames as the offline front-end counts them)."""
    ends = list(range(window.hop, len(audio) // SAMPLES_PER_FEATURE + 1, window.hop))
    last = feature_frames(len(audio))
    if not ends or ends[-1] != last:
        ends.append(last)
    peaks, peak = {}, torch.tensor(-torch.inf)
    for end in ends:
        start = max(end - window.frames, 0)
        segment = audio[start * SAMPLES_PER_FEATURE : min(end * SAMPLES_PER_FEATURE, len(audio))]
        peak = torch.maximum(peak, log10_mel(segment).max())
        peaks[end] = peak
    return peaks


@torch.no_grad()
def stream_windows(
    encoder: WhisperEncoder, audio: torch.Tensor, window: StreamWindow, net: GdpNetWindowing
) -> torch.Tensor:
    """[T, W, D]: every animation frame's GdpNet window as the stream builds it."""
    n_feat, n_anim = net.counts(len(audio))
    peaks = pass_peaks(audio, window)
    passes: dict[int, tuple[int, torch.Tensor]] = {}  # end -> (start, rows [n, D]); frames come in order

    def encoded(end: int) -> tuple[int, torch.Tensor]:
        if end not in passes:
            start, mel = pass_mel(audio, window, end, peaks[end])
            passes[end] = (start, encoder(mel[None])[0])
            for old in [e for e in passes if e < end - window.hop]:
                del passes[old]
        return passes[end]

    def rows(start: int, feats: torch.Tensor, lo: np.ndarray, hi: np.ndarray, f: torch.Tensor) -> torch.Tensor:
        def row(i: np.ndarray) -> torch.Tensor:
            return feats[torch.from_numpy(np.clip(i - start, 0, len(feats) - 1))]

        return row(lo) * (1 - f) + row(hi) * f

    out = []
    for t in range(n_anim):
        lo, hi, frac = net.rows(t, n_feat, n_anim)
        f = torch.from_numpy(frac)[:, None]
        last = int(hi.max())
        end = window.pass_end(last, n_feat)
        x = rows(*encoded(end), lo, hi, f)
        before = end - window.hop
        if window.regular_pass_end(last) <= n_feat and before >= window.frames:
            early = min(max((end - window.right - 1 - float(lo[-1] + frac[-1])) / window.hop, 0.0), 1.0)
            weight = np.float32(PASS_BLEND * early)
            have = torch.from_numpy(hi < before)[:, None]
            x = torch.where(have, (1 - weight) * x + weight * rows(*encoded(before), lo, hi, f), x)
        out.append(x)
    return torch.stack(out)


def offline_windows(features: torch.Tensor, n_samples: int, net: GdpNetWindowing) -> torch.Tensor:
    """[T, W, D]: the windows `gdp animate` builds from whole-clip features [T_f, D]."""
    n_feat, n_anim = net.counts(n_samples)
    n_feat = min(n_feat, len(features))
    out = []
    for t in range(n_anim):
        lo, hi, frac = net.rows(t, n_feat, n_anim)
        f = torch.from_numpy(frac)[:, None]
        out.append(features[lo] * (1 - f) + features[hi] * f)
    return torch.stack(out)
