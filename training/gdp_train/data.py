"""The corpus as training data: windows of speech features, subject one-hots and target
displacements, frame by frame, with frame pairs for the velocity loss.

Shapes: features [T, D] @ 60 fps per sequence; window index [W]; displacements [T, 3N] (mm).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from .features import ensure_features, resample


@dataclass
class Sequence:
    subject: int
    features: np.ndarray  # [T, D] at the animation fps
    displacements: np.ndarray  # [T, 3N]


class Corpus:
    def __init__(self, root: Path, front_end: str = "whisper-tiny.en", feature_fps: float = 50.0):
        self.root = root
        self.meta = json.loads((root / "subjects.json").read_text())
        self.fps = float(self.meta["fps"])
        self.front_end = front_end
        self.feature_fps = feature_fps
        self.train_subjects = [s["name"] for s in self.meta["subjects"] if s["split"] == "train"]

    def sequences(self, split: str) -> list[Sequence]:
        subjects = [s for s in self.meta["subjects"] if s["split"] == split]
        folders = [(s, f) for s in subjects for f in sorted((self.root / s["name"] / "sequences").iterdir())]
        feats = ensure_features([next(f.glob("audio.*")) for _, f in folders], self.front_end)
        out = []
        for (s, folder), fpath in zip(folders, feats):
            template = np.load(self.root / s["name"] / "template.npy")
            verts = np.load(folder / "verts.npy")
            f = resample(np.load(fpath), self.feature_fps, self.fps)
            n = min(len(f), len(verts))  # the audio may end a frame after the last phone
            disp = (verts[:n] - template[None]).reshape(n, -1)
            # Subjects outside the training set are conditioned on training subject 0 (as VOCA evaluates).
            idx = self.train_subjects.index(s["name"]) if s["name"] in self.train_subjects else 0
            out.append(Sequence(idx, f[:n], disp.astype(np.float32)))
        return out


def window_index(n: int, window: int) -> np.ndarray:
    """[n, W] source frames of the centred, edge-padded windows (as gdp_core::features::windows)."""
    t = np.arange(n)[:, None] - window // 2 + np.arange(window)[None, :]
    return np.clip(t, 0, n - 1)


class FrameData:
    """All frames of a split as tensors; batches are pairs of consecutive frames."""

    def __init__(self, seqs: list[Sequence], window: int, num_subjects: int):
        feats, disps, subj, pair_ok = [], [], [], []
        self.offsets = []
        base = 0
        for s in seqs:
            n = len(s.features)
            feats.append(s.features[window_index(n, window)])
            disps.append(s.displacements)
            subj.append(np.full(n, s.subject))
            ok = np.ones(n, bool)
            ok[-1] = False  # the last frame has no successor
            pair_ok.append(ok)
            self.offsets.append((base, n))
            base += n
        self.windows = torch.from_numpy(np.concatenate(feats))  # [F, W, D]
        self.targets = torch.from_numpy(np.concatenate(disps))  # [F, 3N]
        self.subjects = torch.from_numpy(np.concatenate(subj))
        self.pair_starts = torch.from_numpy(np.where(np.concatenate(pair_ok))[0])
        self.num_subjects = num_subjects

    def __len__(self) -> int:
        return len(self.targets)

    def one_hot(self, idx: torch.Tensor) -> torch.Tensor:
        return torch.nn.functional.one_hot(self.subjects[idx], self.num_subjects).float()

    def pair_batches(self, batch_pairs: int, generator: torch.Generator):
        """Yields index tensors [2B]: B frames t followed by their successors t+1."""
        order = self.pair_starts[torch.randperm(len(self.pair_starts), generator=generator)]
        for i in range(0, len(order), batch_pairs):
            t = order[i : i + batch_pairs]
            yield torch.cat([t, t + 1])
