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

from .mediapipe_landmarks import LOWER_INNER, LOWER_OUTER, UPPER_INNER, UPPER_OUTER

ROOT = Path(__file__).resolve().parents[3]
MEDIAPIPE_RIG = ROOT / "assets/face/mediapipe_rig.npz"
CM_TO_MM = 10.0
TOUCHING_MM = 0.5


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
    face_region: np.ndarray  # vertex indices of the face proper (ICT: its "fitting" vertices; MediaPipe: all)
    lip_contour: np.ndarray  # vertex indices the lip vertex error is measured on

    @property
    def num_vertices(self) -> int:
        return self.neutral.shape[0]

    @property
    def centre_pair(self) -> tuple[int, int]:
        """(upper, lower) vertex of the inner-lip centre pair, the middle of the lip pairs (MediaPipe
        landmarks 13/14, ICT-FaceKit's iBUG 62/66): where lip-sync metrics read the mouth's opening."""
        return int(self.upper_lip[len(self.upper_lip) // 2]), int(self.lower_lip[len(self.lower_lip) // 2])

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

    def closure_coefficients(self) -> tuple[float, float]:
        """(alpha, beta) with mouthClose = alpha * jawOpen + beta closing the lips at every lip pair.

        ARKit rigs define mouthClose as a corrective on jawOpen, but how much of it cancels a unit of
        jaw differs between rigs (exactly 1 for ours, ~0.86 for ICT-FaceKit) and the rest pose may
        leave a small gap; both are read off the rig's lip pairs here. A rest gap up to
        TOUCHING_MM counts as closed lips (ours rests at 0.15 mm)."""
        jaw, close = self.deltas[self.index("jawOpen")], self.deltas[self.index("mouthClose")]
        g0 = self.neutral[self.upper_lip, 1] - self.neutral[self.lower_lip, 1]
        a = jaw[self.upper_lip, 1] - jaw[self.lower_lip, 1]
        b = -(close[self.upper_lip, 1] - close[self.lower_lip, 1])
        beta = float(np.max(g0 / b)) if np.max(g0) > TOUCHING_MM else 0.0
        return float(np.max(a / b)), beta

    def weights(self, values: dict[str, float]) -> np.ndarray:
        w = np.zeros(len(self.shape_names), dtype=np.float32)
        for k, v in values.items():
            w[self.index(k)] = v
        return w


def load_mediapipe(path: Path = MEDIAPIPE_RIG) -> Rig:
    """The authored MediaPipe rig; the lip contour is its 40 inner and outer lip-line vertices."""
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
        np.arange(len(d["neutral"])),
        np.array(sorted(set(UPPER_INNER + LOWER_INNER + UPPER_OUTER + LOWER_OUTER))),
    )


def load_ict(folder: Path) -> Rig:
    """ICT-FaceKit from `folder` (ict_facekit_neutral_53blendshapes.npz, vertex_indices.json); cm -> mm.

    Lip pairs are the inner-lip points of the 68 iBUG landmarks ICT lists (61-67, 62-66, 63-65), the
    lip contour is landmarks 48-67; the face region is ICT's "fitting" vertices and the mouth region
    those within 40 mm of the mouth centre. Quads are split into triangles."""
    import json

    path = folder / "ict_facekit_neutral_53blendshapes.npz"
    if not path.exists():
        raise FileNotFoundError(f"{path} not found: pass the folder that holds ICT-FaceKit's npz files")
    d = np.load(path)
    indices = json.loads((folder / "vertex_indices.json").read_text())
    landmarks = indices["idx_to_landmark_verts"]
    neutral = d["neutral"].astype(np.float32) * CM_TO_MM
    upper = np.array([landmarks[61], landmarks[62], landmarks[63]])
    lower = np.array([landmarks[67], landmarks[66], landmarks[65]])
    face = np.array(indices["idx_to_fitting_verts"])
    centre = neutral[np.concatenate([upper, lower])].mean(axis=0)
    mouth = face[np.linalg.norm(neutral[face] - centre, axis=1) < 40.0]
    tris = d["triangles"]
    if tris.shape[1] == 4:
        tris = np.concatenate([tris[:, [0, 1, 2]], tris[:, [0, 2, 3]]])
    return Rig(
        "ict",
        neutral,
        d["deltas"].astype(np.float32) * CM_TO_MM,
        [str(n) for n in d["names"]],
        tris,
        upper,
        lower,
        mouth,
        face,
        np.array(landmarks[48:68]),
    )


def flame_rig_description(neutral: np.ndarray, lips: np.ndarray, triangles: np.ndarray | None, pairs: int = 7) -> dict:
    """What evaluation needs of a FLAME corpus (an imported VOCASET), for `rig.npz` beside its
    subjects.json: the neutral [N, 3] (mm), FLAME's triangles (or none), the lip contour (the "lips"
    vertices of FLAME_masks.pkl, as FaceFormer's lip vertex error uses) and inner-lip pairs. The pairs
    are our reading, FLAME ships none: the lip vertices nearest the mouth's midline, each upper one
    (above the lips' mean height) with the lower one closest to it in x, the `pairs` closest to the
    midline, ordered left to right."""
    lips = np.asarray(lips, dtype=np.int64)
    if lips.size < 2 or lips.min() < 0 or lips.max() >= len(neutral):
        raise ValueError(f"lip vertex indices must lie in 0..{len(neutral) - 1}")
    p = neutral[lips]
    mid_x, mid_y = float(np.median(p[:, 0])), float(p[:, 1].mean())
    upper, lower = lips[p[:, 1] > mid_y], lips[p[:, 1] <= mid_y]
    if not len(upper) or not len(lower):
        raise ValueError("the lip vertices do not span an upper and a lower lip")
    upper = upper[np.argsort(np.abs(neutral[upper, 0] - mid_x))][:pairs]
    lower_for = [
        lower[np.argmin(np.abs(neutral[lower, 0] - neutral[u, 0]) + 1e-3 * np.abs(neutral[lower, 1] - neutral[u, 1]))]
        for u in upper
    ]
    order = np.argsort(neutral[upper, 0])
    tris = np.zeros((0, 3), np.int64) if triangles is None else np.asarray(triangles, np.int64)
    return {
        "neutral": neutral.astype(np.float32),
        "triangles": tris,
        "lip_contour": np.sort(lips),
        "upper_lip": upper[order],
        "lower_lip": np.array(lower_for)[order],
    }


def load_rig_description(path: Path, name: str) -> Rig:
    """A rig without blendshapes (K = 0) from a rig.npz written by flame_rig_description."""
    if not path.is_file():
        raise FileNotFoundError(
            f"{path} not found: re-import the corpus with its lip vertices (python -m gdp_train.corpus.vocaset --flame-masks ...)"
        )
    d = np.load(path)
    n = len(d["neutral"])
    return Rig(
        name,
        d["neutral"],
        np.zeros((0, n, 3), np.float32),
        [],
        d["triangles"],
        d["upper_lip"],
        d["lower_lip"],
        np.arange(n),
        np.arange(n),
        d["lip_contour"],
    )


def ict_identity(folder: Path, coefficients: np.ndarray) -> np.ndarray:
    """An ICT-FaceKit identity: neutral + sum_k c_k * identity_delta_k (mm), [N, 3]."""
    d = np.load(folder / "ict_facekit_identities100_f16.npz")
    deltas = d["identity_deltas"][: len(coefficients)].astype(np.float32)
    return ((d["neutral"] + np.tensordot(coefficients.astype(np.float32), deltas, axes=1)) * CM_TO_MM).astype(
        np.float32
    )
