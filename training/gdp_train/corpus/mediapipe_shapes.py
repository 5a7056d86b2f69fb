"""Authors ARKit-named blendshapes for the MediaPipe canonical face from landmark semantics and
writes the rig (assets/face/mediapipe_rig.npz) and its neutral template (assets/face/mediapipe_face.obj).

    python -m gdp_train.corpus.mediapipe_shapes      # after mediapipe_face.py

The canonical mesh has its lips 5.5 mm apart; ARKit rigs rest with closed lips, so the neutral closes
the inner-lip gap first. Then, in millimetres, y up, +z out of the face, +x the subject's left:
- jawOpen rotates everything below the mouth line about a hinge axis behind the ears, by up to
  JAW_DEG, with a smooth weight (lower lip and chin 1, upper lip and above 0, a ramp on the cheeks).
- mouthClose is ARKit's corrective: minus jawOpen's motion on the lips, so that with
  mouthClose = jawOpen the lips meet while the jaw stays open.
- The other shapes move lip / corner / lid / brow regions with smooth radial falloffs.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ..gltf_rig import arkit_spelling, write_glb
from .mediapipe_accessories import accessories, open_eyes
from .mediapipe_face import write_obj
from .mediapipe_landmarks import CORNERS, EYES, LOWER_INNER, LOWER_OUTER, UPPER_INNER, UPPER_OUTER
from .rig import MEDIAPIPE_RIG, ROOT

FACE_GLB = ROOT / "assets/face/mediapipe_face.glb"

CANONICAL = ROOT / "assets/face/mediapipe_canonical.obj"
TEMPLATE = ROOT / "assets/face/mediapipe_face.obj"

JAW_DEG = 16.0
HINGE = np.array([0.0, -2.0, -30.0])


def read_obj(path: Path):
    verts, uvs, tris = [], [], []
    for line in path.read_text().splitlines():
        t = line.split()
        if not t:
            continue
        if t[0] == "v":
            verts.append([float(x) for x in t[1:4]])
        elif t[0] == "vt":
            uvs.append([float(x) for x in t[1:3]])
        elif t[0] == "f":
            tris.append([int(c.split("/")[0]) - 1 for c in t[1:4]])
    return np.array(verts, np.float64), np.array(uvs, np.float64), np.array(tris, np.int64)


def smoothstep(e0: float, e1: float, x: np.ndarray) -> np.ndarray:
    t = np.clip((x - e0) / (e1 - e0), 0.0, 1.0)
    return t * t * (3 - 2 * t)


def falloff(v: np.ndarray, centre: np.ndarray, radius: float, scale=(1.0, 1.0, 1.0)) -> np.ndarray:
    """1 at `centre`, 0 beyond `radius` (ellipsoidal distance), smooth in between."""
    d = np.linalg.norm((v - centre) / np.asarray(scale), axis=1)
    return 1.0 - smoothstep(0.0, radius, d)


def front(v: np.ndarray) -> np.ndarray:
    """Weight of the front of the face (the mouth area faces +z)."""
    return smoothstep(10.0, 30.0, v[:, 2])


class Author:
    def __init__(self, canonical: np.ndarray):
        v = canonical.copy()
        gap = v[UPPER_INNER, 1] - v[LOWER_INNER, 1]
        self.mouth_centre = 0.5 * (v[13] + v[14])
        self.half_width = 0.5 * abs(v[291, 0] - v[61, 0])
        # Close the rest gap: upper lip down and lower lip up by half the local gap, fading out
        # over ~12 mm so the lips' outer surfaces follow.
        lip_zone = falloff(v, self.mouth_centre, 1.0, (self.half_width * 1.3, 14.0, 25.0)) * front(v)
        below = self.lower_side(v)
        half_gap = 0.5 * float(np.median(gap[3:8]))
        v[:, 1] += lip_zone * half_gap * (2 * below - 1)
        v[UPPER_INNER[1:-1], 1] = v[LOWER_INNER[1:-1], 1] = 0.5 * (v[UPPER_INNER[1:-1], 1] + v[LOWER_INNER[1:-1], 1])
        v[LOWER_INNER[1:-1], 1] -= 0.15  # just touching, not coincident
        self.neutral = v
        self.lip = falloff(v, self.mouth_centre, 1.0, (self.half_width * 1.25, 13.0, 25.0)) * front(v)
        self.below = self.lower_side(v)

    def lower_side(self, v: np.ndarray) -> np.ndarray:
        """Jaw weight: 1 below the mouth line, 0 above; the line rises on the cheeks toward the hinge."""
        x = np.abs(v[:, 0])
        line_y = self.mouth_centre[1] + np.maximum(0.0, x - self.half_width * 1.05) * 0.95
        w = smoothstep(-2.6, 2.6, line_y - v[:, 1])
        w[UPPER_INNER + UPPER_OUTER] = 0.0
        w[LOWER_INNER + LOWER_OUTER] = 1.0
        w[CORNERS] = 0.5
        w *= smoothstep(-60.0, -20.0, v[:, 2])  # nothing far behind the hinge moves
        return w

    def side(self, sign: float) -> np.ndarray:
        """Smooth left (+1, subject's left = +x) or right (-1) half."""
        return smoothstep(-6.0, 6.0, sign * self.neutral[:, 0])

    def jaw_open(self) -> np.ndarray:
        v = self.neutral
        angle = np.deg2rad(JAW_DEG) * self.below
        rel = v - HINGE
        c, s = np.cos(angle), np.sin(angle)
        moved = np.stack([rel[:, 0], rel[:, 1] * c - rel[:, 2] * s, rel[:, 1] * s + rel[:, 2] * c], axis=1)
        return moved - rel

    def shapes(self) -> dict[str, np.ndarray]:
        v, lip, below = self.neutral, self.lip, self.below
        above = (1.0 - below) * lip
        lower = below * lip
        c = self.mouth_centre
        line_y = c[1]  # the lips' contact line at rest
        jaw = self.jaw_open()
        d: dict[str, np.ndarray] = {"jawOpen": jaw}
        # Lower lip (and what follows it) cancels the jaw's motion; the chin keeps most of it.
        across = 1.0 - smoothstep(1.0, 1.6, np.abs(v[:, 0] - c[0]) / self.half_width)
        down = 1.0 - smoothstep(5.0, 18.0, np.abs(v[:, 1] - c[1]))
        close_zone = across * down * front(v)
        d["mouthClose"] = -jaw * (close_zone * below)[:, None]
        # Lip shapes scale with distance from the mouth centre in x (corners move most).
        rx = (v[:, 0] - c[0]) / self.half_width
        funnel = np.zeros_like(v)
        funnel[:, 0] = -4.5 * rx * lip
        funnel[:, 1] = 3.2 * above - 3.2 * lower
        funnel[:, 2] = 6.0 * lip
        d["mouthFunnel"] = funnel
        pucker = np.zeros_like(v)
        pucker[:, 0] = -8.0 * rx * lip * smoothstep(0.0, 0.6, np.abs(rx))
        pucker[:, 2] = 8.5 * lip * (1.0 - 0.35 * np.abs(rx).clip(0, 1))
        d["mouthPucker"] = pucker
        for side, sign in (("L", 1.0), ("R", -1.0)):
            half = self.side(sign)
            corner = v[291] if sign > 0 else v[61]
            cz = falloff(v, corner, 1.0, (16.0, 12.0, 20.0)) * front(v)
            # Pressing thins the lips toward their contact line; the contact itself stays put, so
            # the lips compress without passing through each other.
            press = np.zeros_like(v)
            press[:, 1] = -0.35 * (v[:, 1] - line_y) * lip * half
            press[:, 2] = -1.2 * lip * half
            d[f"mouthPress_{side}"] = press
            d[f"mouthStretch_{side}"] = np.stack([sign * 6.0 * cz, -2.5 * cz, -1.5 * cz], axis=1)
            d[f"mouthSmile_{side}"] = np.stack([sign * 5.0 * cz, 5.5 * cz, -2.5 * cz], axis=1)
            d[f"mouthUpperUp_{side}"] = np.stack([0 * v[:, 0], 3.8 * above * half, 0.8 * above * half], axis=1)
            d[f"mouthLowerDown_{side}"] = np.stack([0 * v[:, 0], -3.8 * lower * half, 0.6 * lower * half], axis=1)
            upper_lid, lower_lid = EYES[side]
            eye_centre = v[upper_lid + lower_lid].mean(axis=0)
            eye_w = 0.5 * np.ptp(v[upper_lid + lower_lid, 0])
            lid_zone = falloff(v, eye_centre, 1.0, (eye_w * 1.25, 9.0, 12.0))
            lid_y = np.interp(v[:, 0], *zip(*sorted(zip(v[lower_lid, 0], v[lower_lid, 1]))))
            above_eye = smoothstep(-0.5, 1.0, v[:, 1] - lid_y)
            blink = np.zeros_like(v)
            blink[:, 1] = -(v[:, 1] - lid_y - 0.3).clip(0, None) * lid_zone * above_eye
            blink[upper_lid, 1] = lid_y[upper_lid] + 0.3 - v[upper_lid, 1]
            d[f"eyeBlink_{side}"] = blink
        brow = np.zeros_like(v)
        brow_centre = np.array([0.0, 47.0, 52.0])
        brow[:, 1] = 5.0 * falloff(v, brow_centre, 1.0, (30.0, 16.0, 30.0))
        d["browInnerUp"] = brow
        # Rolling turns a lip in over its contact edge: back, and its outer part toward the line.
        roll_l = np.zeros_like(v)
        roll_l[:, 2] = -4.0 * lower
        roll_l[:, 1] = -0.4 * (v[:, 1] - line_y) * lower
        d["mouthRollLower"] = roll_l
        roll_u = np.zeros_like(v)
        roll_u[:, 2] = -4.0 * above
        roll_u[:, 1] = -0.4 * (v[:, 1] - line_y) * above
        d["mouthRollUpper"] = roll_u
        return d


def write_template(path: Path, v: np.ndarray, uvs: np.ndarray, tris: np.ndarray) -> None:
    write_obj(
        path,
        v,
        uvs,
        tris,
        [
            "# GDPnet-rs default face: MediaPipe canonical mesh (Apache-2.0) with closed lips, in mm.",
            "# Vertex i = MediaPipe landmark i. Written by training/gdp_train/corpus/mediapipe_shapes.py.",
        ],
    )


def write_face_glb(path: Path, neutral: np.ndarray, tris: np.ndarray, names: list[str], deltas: np.ndarray) -> None:
    """The rig as glTF (metres, ARKit names): what `gdp animate --out x.glb` animates, `Rig::load` reads
    (the mesh with the most targets: the face) and the viewer shows — with its eyes opened onto
    eyeballs, and teeth and a tongue (corpus/mediapipe_accessories.py)."""
    mm = 1000.0
    face = {
        "name": "face",
        "positions": neutral / mm,
        "triangles": open_eyes(tris),
        "targets": {arkit_spelling(n): d / mm for n, d in zip(names, deltas)},
    }
    parts = accessories(neutral, deltas[names.index("jawOpen")])
    for part in parts:
        part["positions"] = part["positions"] / mm
        part["targets"] = {n: d / mm for n, d in part.get("targets", {}).items()}
    write_glb(path, [face, *parts])


def open_mouth(tris: np.ndarray) -> np.ndarray:
    """Drops the canonical mesh's triangles that span the mouth (all corners on the inner lip
    line), so the mouth is a hole that can open; renderers close it with a dark interior."""
    inner = set(UPPER_INNER) | set(LOWER_INNER)
    keep = [t for t in tris if not all(int(i) in inner for i in t)]
    return np.array(keep, dtype=np.int64)


def build(canonical_path: Path = CANONICAL):
    verts, uvs, tris = read_obj(canonical_path)
    tris = open_mouth(tris)
    author = Author(verts)
    shapes = author.shapes()
    names = list(shapes)
    mouth = np.where(author.lip > 0.05)[0]
    return author.neutral, uvs, tris, names, np.stack([shapes[n] for n in names]), mouth


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--canonical", type=Path, default=CANONICAL)
    args = ap.parse_args()
    neutral, uvs, tris, names, deltas, mouth = build(args.canonical)
    write_template(TEMPLATE, neutral, uvs, tris)
    tmp = MEDIAPIPE_RIG.with_suffix(".tmp.npz")
    np.savez_compressed(
        tmp,
        neutral=neutral.astype(np.float32),
        deltas=deltas.astype(np.float32),
        names=np.array(names),
        triangles=tris.astype(np.int32),
        upper_lip=np.array(UPPER_INNER[2:-2]),
        lower_lip=np.array(LOWER_INNER[2:-2]),
        mouth_region=mouth,
    )
    tmp.replace(MEDIAPIPE_RIG)
    write_face_glb(FACE_GLB, neutral, tris, names, deltas)
    print(f"{MEDIAPIPE_RIG}: {len(names)} shapes: {', '.join(names)}")


if __name__ == "__main__":
    main()
