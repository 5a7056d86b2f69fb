"""`Rig`: a neutral mesh plus named ARKit-style blendshape deltas; weights -> vertices.

One type for both rigs: the MediaPipe face authored by `mediapipe_shapes.py` (assets/face/mediapipe_rig.npz,
mm) and ICT-FaceKit read from ../shared/data/ict_facekit (cm in the files, converted to mm here; never
copied into the project).

Shapes: neutral [N, 3], deltas [K, N, 3], weights [T, K] -> vertices [T, N, 3].
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[3]
MEDIAPIPE_RIG = ROOT / "assets/face/mediapipe_rig.npz"
CM_TO_MM = 10.0


@dataclass
class Rig:
    name: str
    neutral: np.ndarray  # [N, 3] mm
    deltas: np.ndarray  # [K, N, 3] mm
    shape_names: list[str]
    triangles: np.ndarray  # [F, 3]
    upper_lip: np.ndarray  # vertex indices on the inner upper lip line
    lower_lip: np.ndarray  # vertex indices on the inner lower lip line (paired with upper_lip)
    mouth_region: np.ndarray  # vertex indices for mouth-region metrics and losses

    @property
    def num_vertices(self) -> int:
        return self.neutral.shape[0]

    def index(self, name: str) -> int:
        try:
            return self.shape_names.index(name)
        except ValueError:
            raise KeyError(f"rig {self.name} has no shape {name!r}; it has {', '.join(self.shape_names)}") from None

    def weights_to_vertices(self, weights: np.ndarray, neutral: np.ndarray | None = None) -> np.ndarray:
        """[T, K] -> [T, N, 3] (float32); `neutral` overrides the rig's (a subject's identity)."""
        base = self.neutral if neutral is None else neutral
        flat = self.deltas.reshape(len(self.shape_names), -1)
        return (base.reshape(1, -1) + weights.astype(np.float32) @ flat).reshape(len(weights), -1, 3).astype(np.float32)

    def lip_gap_mm(self, vertices: np.ndarray) -> np.ndarray:
        """[T, N, 3] -> [T]: the smallest vertical gap between paired inner-lip vertices near the centre."""
        gap = vertices[:, self.upper_lip, 1] - vertices[:, self.lower_lip, 1]
        return gap.min(axis=1)

    def weights(self, values: dict[str, float]) -> np.ndarray:
        w = np.zeros(len(self.shape_names), dtype=np.float32)
        for k, v in values.items():
            w[self.index(k)] = v
        return w


def load_mediapipe(path: Path = MEDIAPIPE_RIG) -> Rig:
    d = np.load(path)
    return Rig(
        "mediapipe",
        d["neutral"],
        d["deltas"],
        [str(n) for n in d["names"]],
        d["triangles"],
        d["upper_lip"],
        d["lower_lip"],
        d["mouth_region"],
    )


def load_ict(folder: Path) -> Rig:
    """ICT-FaceKit from `folder` (ict_facekit_neutral_53blendshapes.npz); cm -> mm."""
    path = folder / "ict_facekit_neutral_53blendshapes.npz"
    if not path.exists():
        raise FileNotFoundError(f"{path} not found: pass the folder that holds ICT-FaceKit's npz files")
    d = np.load(path)
    neutral = d["neutral"].astype(np.float32) * CM_TO_MM
    deltas = d["deltas"].astype(np.float32) * CM_TO_MM
    names = [str(n) for n in d["names"]]
    # Inner-lip pairs: front-facing vertices near the mouth's mid-plane that jawOpen separates most.
    jaw = deltas[names.index("jawOpen")]
    close = deltas[names.index("mouthClose")]
    centre_x = np.abs(neutral[:, 0] - np.median(neutral[:, 0]))
    moving = np.linalg.norm(jaw, axis=1)
    lower = np.where((centre_x < 0.4) & (moving > 0.5 * moving.max()) & (np.linalg.norm(close, axis=1) > 0.1))[0]
    mouth_centre = neutral[lower].mean(axis=0) if len(lower) else neutral.mean(axis=0)
    dist = np.linalg.norm(neutral - mouth_centre, axis=1)
    mouth_region = np.where(dist < 35.0)[0]
    upper_candidates = np.where((centre_x < 0.4) & (moving < 0.05 * moving.max()) & (dist < 15.0))[0]
    pairs_u, pairs_l = [], []
    for li in lower[:8]:
        if len(upper_candidates) == 0:
            break
        ui = upper_candidates[np.argmin(np.linalg.norm(neutral[upper_candidates] - neutral[li], axis=1))]
        pairs_u.append(ui)
        pairs_l.append(li)
    return Rig("ict", neutral, deltas, names, d["triangles"], np.array(pairs_u), np.array(pairs_l), mouth_region)
