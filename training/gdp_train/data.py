"""The corpus as training data: windows of speech features, subject one-hots and target
displacements, frame by frame, with frame pairs for the velocity loss.

Shapes: features [T, D] @ 60 fps per sequence; window index [W]; displacements [T, 3N] (mm).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from .corpus.alignments import read_phones_tsv
from .corpus.layout import read_subjects, sequence_source
from .corpus.teacher import BILABIALS, normalise_phone
from .features import ensure_features, resample


@dataclass
class Sequence:
    name: str  # the corpus subject who speaks it
    subject: int  # the training subject whose one-hot conditions it
    features: np.ndarray  # [T, D] at the animation fps
    displacements: np.ndarray  # [T, 3N]
    folder: Path | None = None  # the sequence folder (phones.tsv, source.txt)
    source: str = ""  # who speaks it: a TTS voice ("flite:kal"), "real", or "neural:<voice>"


class Corpus:
    """A corpus folder. For corpora stored as weights only (ICT-FaceKit) the displacements are
    rebuilt from the rig as weights @ deltas, restricted to `region` ("mouth" or "face", the
    vertex sets of vertex_indices.json), since all 26,719 vertices would not fit in memory."""

    def __init__(
        self,
        root: Path,
        front_end: str = "whisper-tiny.en",
        feature_fps: float = 50.0,
        region: str = "face",
        noise: str = "none",
        encoder_window: tuple[float, float] | None = None,
    ):
        self.root = root
        self.noise = noise  # speech features of degraded audio (gdp --noise), for the robustness column
        self.encoder_window = encoder_window  # (window, overlap) s of the Whisper encoder; None: its default
        self.meta = read_subjects(root)
        self.region = region
        self._rig = None
        self.fps = float(self.meta["fps"])
        self.front_end = front_end
        self.feature_fps = feature_fps
        self.train_subjects = [s["name"] for s in self.meta["subjects"] if s["split"] == "train"]

    def folders(self, split: str) -> list[tuple[dict, Path]]:
        """(subject entry, sequence folder) of every clip in a split."""
        subjects = [s for s in self.meta["subjects"] if s["split"] == split]
        return [(s, f) for s in subjects for f in sorted((self.root / s["name"] / "sequences").iterdir())]

    def displacement_frames(self, split: str, stride: int = 1) -> np.ndarray:
        """Every `stride`-th displacement frame of a split, [F, 3N] float32, without speech features
        (one sequence in memory at a time: the ICT face region of a whole split is ~7 GB)."""
        return np.concatenate([self.displacements(s["name"], f)[::stride] for s, f in self.folders(split)]).astype(
            np.float32
        )

    def sequences(self, split: str) -> list[Sequence]:
        folders = self.folders(split)
        feats = ensure_features(
            [next(f.glob("audio.*")) for _, f in folders], self.front_end, self.noise, self.encoder_window
        )
        out = []
        for (s, folder), fpath in zip(folders, feats):
            f = resample(np.load(fpath), self.feature_fps, self.fps)
            disp = self.displacements(s["name"], folder)
            n = min(len(f), len(disp))  # the audio may end a frame after the last phone
            disp = disp[:n]
            # Subjects outside the training set are conditioned on training subject 0 (as VOCA evaluates).
            idx = self.train_subjects.index(s["name"]) if s["name"] in self.train_subjects else 0
            out.append(Sequence(s["name"], idx, f[:n], disp.astype(np.float32), folder, sequence_source(s, folder)))
        return out

    def rig(self):
        """The rig the corpus was made with: the MediaPipe rig, ICT-FaceKit from `rig_path`, or (an
        imported VOCASET) FLAME's description in the corpus' rig.npz."""
        if self._rig is None:
            from .corpus.rig import load_ict, load_mediapipe, load_rig_description

            name = self.meta.get("rig")
            if name == "ict":
                self._rig = load_ict(Path(self.meta["rig_path"]))
            elif name == "mediapipe":
                self._rig = load_mediapipe()
            elif name == "flame":
                self._rig = load_rig_description(self.root / "rig.npz", name)
            else:
                raise ValueError(
                    f"{self.root / 'subjects.json'}: rig {name!r} has no rig description here "
                    "(known: mediapipe, ict, and flame with its rig.npz)"
                )
        return self._rig

    def region_vertices(self) -> np.ndarray | None:
        """Rig vertices the displacements cover (None: all of them; only weights-only corpora such as
        ICT-FaceKit's are cut to a region)."""
        if self.meta.get("rig_path") is None or self.region is None:
            return None
        return self.rig().mouth_region if self.region == "mouth" else self.rig().face_region

    def rest_vertices(self) -> np.ndarray:
        """[N, 3] the rig's neutral over the displacements' vertices."""
        region = self.region_vertices()
        neutral = self.rig().neutral
        return neutral if region is None else neutral[region]

    def subject_rest(self, subject: str) -> np.ndarray:
        """[N, 3] a subject's face at rest over the displacements' vertices (its template, mm)."""
        template = np.load(self.root / subject / "template.npy")
        region = self.region_vertices()
        return template if region is None else template[region]

    def centre_pair(self) -> tuple[int, int]:
        """Positions, within the displacement vectors' vertices, of the rig's inner-lip centre pair
        (the middle of its lip pairs, as Rig.centre_pair)."""
        upper, lower = self.lip_pairs()
        return int(upper[len(upper) // 2]), int(lower[len(lower) // 2])

    def lip_pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """Positions, within the displacement vectors' vertices, of the rig's inner-lip pairs (upper, lower)."""
        rig = self.rig()
        return self._in_region(rig.upper_lip), self._in_region(rig.lower_lip)

    def lip_vertices(self) -> np.ndarray:
        """Positions, within the displacement vectors' vertices, of the rig's lip contour (the vertices
        the lip error is measured on)."""
        return self._in_region(self.rig().lip_contour, drop_outside=True)

    def _in_region(self, vertices: np.ndarray, drop_outside: bool = False) -> np.ndarray:
        """Rig vertex indices -> their positions within the displacement vectors' vertices (the same
        indices when the corpus covers every vertex). A vertex outside the region is dropped with
        `drop_outside`, else a KeyError."""
        region = self.region_vertices()
        if region is None:
            return vertices
        position = {v: i for i, v in enumerate(region)}
        return np.array([position[v] for v in vertices if not drop_outside or v in position])

    def triangles(self) -> np.ndarray:
        """[F, 3] triangles over the displacement vectors' vertices (those wholly inside the region)."""
        tris, region = self.rig().triangles, self.region_vertices()
        if region is None:
            return tris
        position = np.full(self.rig().num_vertices, -1)
        position[region] = np.arange(len(region))
        local = position[tris]
        return local[(local >= 0).all(axis=1)]

    def displacements(self, subject: str, folder: Path) -> np.ndarray:
        """[T, 3N] (or [T, 3R] on a region) displacements of one sequence, in mm."""
        if (folder / "verts.npy").exists():
            template = np.load(self.root / subject / "template.npy")
            verts = np.load(folder / "verts.npy")
            return (verts - template[None]).reshape(len(verts), -1)
        weights = np.load(folder / "weights.npy")
        deltas = self.rig().deltas
        region = self.region_vertices()
        if region is not None:
            deltas = deltas[:, region]
        return (weights @ deltas.reshape(len(deltas), -1)).astype(np.float32)


def window_index(n: int, window: int, past: int | None = None) -> np.ndarray:
    """[n, W] source frames of the edge-padded windows, frame t's being t - past .. t - past + W - 1
    (past = W/2, the centred window, when None; as gdp_core::model::windows)."""
    past = window // 2 if past is None else past
    t = np.arange(n)[:, None] - past + np.arange(window)[None, :]
    return np.clip(t, 0, n - 1)


def bilabial_frames(phones: list[tuple[str, float, float]], n_frames: int, fps: float) -> np.ndarray:
    """[T] bool: the frames whose centre ((t + 0.5) / fps) falls inside a p/b/m phone."""
    t = (np.arange(n_frames) + 0.5) / fps
    inside = np.zeros(n_frames, bool)
    for phone, start, end in phones:
        if normalise_phone(phone) in BILABIALS:
            inside |= (t >= start) & (t < end)
    return inside


class FrameData:
    """All frames of a split as tensors; batches are pairs of consecutive frames. Each frame's
    window of features is gathered when a batch asks for it (`windows`): stored whole, the windows
    would hold every feature frame W times (16 GB for the many-voices corpus with Whisper base).
    With `bilabial_fps` (the animation's fps), `bilabial` [F] marks the frames inside a p/b/m of
    their sequence's phones.tsv (none for a sequence without one)."""

    def __init__(
        self,
        seqs: list[Sequence],
        window: int,
        num_subjects: int,
        past: int | None = None,
        bilabial_fps: float | None = None,
    ):
        feats, rows, disps, subj, pair_ok, groups, bilabial = [], [], [], [], [], [], []
        names = sorted({s.name for s in seqs})
        self.offsets = []
        base = 0
        for s in seqs:
            n = len(s.features)
            feats.append(s.features)
            rows.append(base + window_index(n, window, past))
            disps.append(s.displacements)
            subj.append(np.full(n, s.subject))
            groups.append(np.full(n, names.index(s.name)))
            ok = np.ones(n, bool)
            ok[-1] = False  # the last frame has no successor
            pair_ok.append(ok)
            if bilabial_fps is not None:
                phones = s.folder / "phones.tsv" if s.folder is not None else None
                bilabial.append(
                    bilabial_frames(read_phones_tsv(phones), n, bilabial_fps)
                    if phones is not None and phones.exists()
                    else np.zeros(n, bool)
                )
            self.offsets.append((base, n))
            base += n
        self.features = torch.from_numpy(np.concatenate(feats))  # [F, D]
        self.window_rows = torch.from_numpy(np.concatenate(rows))  # [F, W] rows of `features`
        self.targets = torch.from_numpy(np.concatenate(disps))  # [F, 3N]
        self.subjects = torch.from_numpy(np.concatenate(subj))
        self.pair_starts = torch.from_numpy(np.where(np.concatenate(pair_ok))[0])
        self.groups = torch.from_numpy(np.concatenate(groups))  # which corpus subject speaks each frame
        self.group_names = names
        self.num_subjects = num_subjects
        self.bilabial = torch.from_numpy(np.concatenate(bilabial)) if bilabial_fps is not None else None  # [F]

    def __len__(self) -> int:
        return len(self.targets)

    def windows(self, idx: torch.Tensor) -> torch.Tensor:
        """[B, W, D] the feature windows of frames `idx` [B]."""
        return self.features[self.window_rows[idx]]

    def one_hot(self, idx: torch.Tensor) -> torch.Tensor:
        return torch.nn.functional.one_hot(self.subjects[idx], self.num_subjects).float()

    def pair_batches(self, batch_pairs: int, generator: torch.Generator):
        """Yields index tensors [2B]: B frames t followed by their successors t+1."""
        order = self.pair_starts[torch.randperm(len(self.pair_starts), generator=generator)]
        for i in range(0, len(order), batch_pairs):
            t = order[i : i + batch_pairs]
            yield torch.cat([t, t + 1])
