"""Eyes and a mouth interior for the MediaPipe face, so that it reads as a face: eyeballs behind
opened eye rings (the lids' eyeBlink closes over them), upper and lower teeth behind the lips, and a
tongue. The lower teeth and the tongue carry a `jawOpen` target that follows the jaw: each of their
vertices moves as the face's jaw-driven vertices nearest to it do (inverse-distance weighted).

All in the face's millimetres; `mediapipe_shapes.write_face_glb` puts them into the shipped glb.

    accessories(neutral [N, 3], jaw_open [N, 3]) -> [{"name", "positions" [M, 3], "triangles" [F, 3],
                                                      "color" | "vertex_colors", "targets"?}]
"""

from __future__ import annotations

import numpy as np

# The 16-vertex contour of each eye opening (MediaPipe landmarks, corner first, round the ring).
EYE_RINGS = {
    "R": [33, 246, 161, 160, 159, 158, 157, 173, 133, 155, 154, 153, 145, 144, 163, 7],
    "L": [263, 466, 388, 387, 386, 385, 384, 398, 362, 382, 381, 380, 374, 373, 390, 249],
}
EYEBALL_RADIUS_MM = 12.0
# The cornea sits this far behind the most forward point of the eye ring.
EYEBALL_SETBACK_MM = 1.0
IRIS_HALF_ANGLE, PUPIL_HALF_ANGLE = np.radians(27.0), np.radians(11.0)
SCLERA, IRIS, PUPIL = (0.85, 0.83, 0.80), (0.20, 0.12, 0.06), (0.01, 0.01, 0.01)
TEETH, TONGUE = (0.88, 0.85, 0.76), (0.55, 0.20, 0.20)
# Teeth follow the inner lip line's curve, this far behind it; crowns this tall.
TEETH_SETBACK_MM, TEETH_HEIGHT_MM, TEETH_HALF_WIDTH_MM = 4.0, 9.0, 17.0
# The upper incisors reach this far below the lip line (hidden by closed lips, seen when they part).
UPPER_TEETH_SHOW_MM = 2.5


def open_eyes(tris: np.ndarray) -> np.ndarray:
    """Drops the triangles inside each eye ring, so the eyes are openings the eyeballs show through."""
    rings = [set(r) for r in EYE_RINGS.values()]
    keep = [t for t in tris if not any(all(int(i) in r for i in t) for r in rings)]
    return np.array(keep, dtype=np.int64)


def uv_sphere(centre: np.ndarray, radius: float, rings: int = 16, segments: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """Positions [M, 3] and counter-clockwise (outward) triangles of a sphere, poles on ±z."""
    theta = np.linspace(0, np.pi, rings + 1)  # from +z
    phi = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    pts = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1).reshape(-1, 3)
    tris = []
    for r in range(rings):
        for s in range(segments):
            a, b = r * segments + s, r * segments + (s + 1) % segments
            c, d = a + segments, b + segments
            tris += [[a, c, b], [b, c, d]]
    return centre + radius * pts, np.array(tris)


def eyeball(neutral: np.ndarray, ring: list[int]) -> dict:
    rim = neutral[ring]
    centre = rim.mean(0)
    centre[2] = rim[:, 2].max() - EYEBALL_SETBACK_MM - EYEBALL_RADIUS_MM
    pos, tris = uv_sphere(centre, EYEBALL_RADIUS_MM)
    angle = np.arccos(np.clip((pos - centre)[:, 2] / EYEBALL_RADIUS_MM, -1, 1))
    colors = np.where(
        (angle < PUPIL_HALF_ANGLE)[:, None], PUPIL, np.where((angle < IRIS_HALF_ANGLE)[:, None], IRIS, SCLERA)
    )
    return {"positions": pos, "triangles": tris, "vertex_colors": colors}


def arch(
    neutral: np.ndarray, lip_line: list[int], y0: float, y1: float, setback: float, columns: int = 24
) -> tuple[np.ndarray, np.ndarray]:
    """A band between heights y0 and y1 following the inner lip line's curve in x-z, `setback` behind it."""
    lip = neutral[lip_line]
    coeff = np.polyfit(lip[:, 0], lip[:, 2], 2)  # z(x) of the lip line, a parabola
    x = np.linspace(-TEETH_HALF_WIDTH_MM, TEETH_HALF_WIDTH_MM, columns)
    z = np.polyval(coeff, x) - setback
    pos = np.concatenate([np.stack([x, np.full_like(x, y), z], -1) for y in (y0, y1)])
    tris = []
    for i in range(columns - 1):
        a, b, c, d = i, i + 1, i + columns, i + 1 + columns
        tris += [[a, b, c], [b, d, c]]
    return pos, np.array(tris)


def tongue(
    neutral: np.ndarray, lip_line: list[int], y: float, rows: int = 8, columns: int = 12
) -> tuple[np.ndarray, np.ndarray]:
    """A domed surface inside the lower teeth, from just behind them to 30 mm back."""
    lip = neutral[lip_line]
    front = lip[:, 2].max() - TEETH_SETBACK_MM - 3.0
    u, v = np.meshgrid(np.linspace(-1, 1, columns), np.linspace(0, 1, rows), indexing="xy")
    half_width = 14.0 * (1 - 0.35 * (1 - v))
    x = u * half_width
    z = front - 30.0 * v - 6.0 * u**2 * (1 - v)
    yy = y + 3.0 * (1 - u**2) * np.sin(np.pi * np.clip(v + 0.2, 0, 1))
    pos = np.stack([x, yy, z], -1).reshape(-1, 3)
    tris = []
    for r in range(rows - 1):
        for c in range(columns - 1):
            a, b = r * columns + c, r * columns + c + 1
            tris += [[a, b + columns, b], [a, a + columns, b + columns]]
    return pos, np.array(tris)


def follow(points: np.ndarray, neutral: np.ndarray, deltas: np.ndarray, k: int = 8) -> np.ndarray:
    """[M, 3] displacements of `points` moving as the face's jaw-driven vertices nearest to them."""
    size = np.linalg.norm(deltas, axis=1)
    moving = np.where(size > 0.5 * size.max())[0]
    d = np.linalg.norm(points[:, None] - neutral[moving][None], axis=2)
    nearest = np.argsort(d, axis=1)[:, :k]
    w = 1.0 / np.maximum(np.take_along_axis(d, nearest, 1), 1e-3)
    w /= w.sum(1, keepdims=True)
    return np.einsum("mk,mkc->mc", w, deltas[moving][nearest])


def accessories(neutral: np.ndarray, jaw_open: np.ndarray) -> list[dict]:
    from .mediapipe_landmarks import LOWER_INNER, UPPER_INNER

    line_y = neutral[UPPER_INNER + LOWER_INNER, 1].mean()
    out = [{"name": f"eye_{side}", **eyeball(neutral, ring)} for side, ring in EYE_RINGS.items()]
    pos, tris = arch(neutral, UPPER_INNER, line_y - UPPER_TEETH_SHOW_MM, line_y + TEETH_HEIGHT_MM, TEETH_SETBACK_MM)
    out.append({"name": "teeth_upper", "positions": pos, "triangles": tris, "color": TEETH})
    pos, tris = arch(neutral, LOWER_INNER, line_y - TEETH_HEIGHT_MM, line_y - 0.5, TEETH_SETBACK_MM + 0.5)
    out.append(
        {
            "name": "teeth_lower",
            "positions": pos,
            "triangles": tris,
            "color": TEETH,
            "targets": {"jawOpen": follow(pos, neutral, jaw_open)},
        }
    )
    pos, tris = tongue(neutral, LOWER_INNER, line_y - 7.0)
    out.append(
        {
            "name": "tongue",
            "positions": pos,
            "triangles": tris,
            "color": TONGUE,
            "targets": {"jawOpen": follow(pos, neutral, jaw_open)},
        }
    )
    return out
