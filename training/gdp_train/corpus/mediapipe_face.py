"""Imports the MediaPipe canonical face (468 vertices, Apache-2.0) from the npm package
`@mediapipe/face_mesh` into assets/face/mediapipe_canonical.obj (millimetres, vertex i = landmark i).

    python -m gdp_train.corpus.mediapipe_face            # runs `npm pack`, needs npm + the registry
    python -m gdp_train.corpus.mediapipe_face --tgz mediapipe-face_mesh-0.4.1657299874.tgz

The mesh is the `canonical_mesh` (a Mesh3d: VERTEX_PT = x y z u v per vertex, triangle indices) of the
GeometryPipelineMetadata protobuf (field 1) `geometry_pipeline_metadata_landmarks.binarypb`, stored inside the
Emscripten bundle `face_mesh_solution_packed_assets.data` at offsets listed in its loader script.
"""

from __future__ import annotations

import argparse
import re
import struct
import subprocess
import tarfile
import tempfile
from pathlib import Path

import numpy as np

PACKAGE = "@mediapipe/face_mesh@0.4.1657299874"
MEMBER = "geometry_pipeline_metadata_landmarks.binarypb"
ROOT = Path(__file__).resolve().parents[3]
CM_TO_MM = 10.0


def varint(buf: bytes, pos: int) -> tuple[int, int]:
    out = shift = 0
    while True:
        b = buf[pos]
        pos += 1
        out |= (b & 0x7F) << shift
        if b < 0x80:
            return out, pos
        shift += 7


def fields(buf: bytes):
    """Yields (field number, wire type, value) of a protobuf message; value is bytes for wire type 2."""
    pos = 0
    while pos < len(buf):
        key, pos = varint(buf, pos)
        num, wt = key >> 3, key & 7
        if wt == 0:
            val, pos = varint(buf, pos)
        elif wt == 1:
            val, pos = buf[pos : pos + 8], pos + 8
        elif wt == 2:
            n, pos = varint(buf, pos)
            val, pos = buf[pos : pos + n], pos + n
        elif wt == 5:
            val, pos = buf[pos : pos + 4], pos + 4
        else:
            raise ValueError(f"unsupported protobuf wire type {wt}")
        yield num, wt, val


def parse_canonical_mesh(blob: bytes) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """-> vertices [N, 3] (cm), uvs [N, 2], triangles [F, 3]."""
    mesh = next(v for n, wt, v in fields(blob) if n == 1 and wt == 2)  # canonical_mesh
    floats, indices = [], []
    for n, wt, v in fields(mesh):
        if n == 3:  # vertex_buffer: packed floats (or one float per field)
            floats.extend(struct.unpack(f"<{len(v) // 4}f", v) if wt == 2 else struct.unpack("<f", v))
        elif n == 4:  # index_buffer: packed varints
            if wt == 2:
                pos = 0
                while pos < len(v):
                    i, pos = varint(v, pos)
                    indices.append(i)
            else:
                indices.append(v)
    vb = np.asarray(floats, dtype=np.float32).reshape(-1, 5)
    return vb[:, :3], vb[:, 3:], np.asarray(indices, dtype=np.int64).reshape(-1, 3)


def extract_from_tgz(tgz: Path) -> bytes:
    with tarfile.open(tgz) as tar:
        loader = tar.extractfile("package/face_mesh_solution_packed_assets_loader.js").read().decode()
        data = tar.extractfile("package/face_mesh_solution_packed_assets.data").read()
    m = re.search(r'"filename":\s*"[^"]*' + re.escape(MEMBER) + r'",\s*"start":\s*(\d+),\s*"end":\s*(\d+)', loader)
    if not m:
        raise ValueError(f"{tgz}: the loader does not list {MEMBER}")
    return data[int(m.group(1)) : int(m.group(2))]


def npm_pack(workdir: Path) -> Path:
    subprocess.run(["npm", "pack", PACKAGE, "--silent"], cwd=workdir, check=True, capture_output=True)
    return next(workdir.glob("mediapipe-face_mesh-*.tgz"))


def write_obj(
    path: Path, verts: np.ndarray, uvs: np.ndarray, tris: np.ndarray, header: list[str] | None = None
) -> None:
    """Writes positions, UVs and triangles atomically, one UV per vertex (vertex i = landmark i)."""
    lines = header or [
        "# MediaPipe canonical face mesh (Apache-2.0, npm @mediapipe/face_mesh 0.4.1657299874), in mm.",
        "# Vertex i is MediaPipe landmark i. Written by training/gdp_train/corpus/mediapipe_face.py.",
    ]
    lines += [f"v {x:.5f} {y:.5f} {z:.5f}" for x, y, z in verts]
    lines += [f"vt {u:.6f} {v:.6f}" for u, v in uvs]
    lines += [f"f {a + 1}/{a + 1} {b + 1}/{b + 1} {c + 1}/{c + 1}" for a, b, c in tris]
    tmp = path.with_suffix(".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tgz", type=Path, help="an already downloaded npm tarball")
    ap.add_argument("--out", type=Path, default=ROOT / "assets/face/mediapipe_canonical.obj")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tgz = args.tgz or npm_pack(Path(tmp))
        verts, uvs, tris = parse_canonical_mesh(extract_from_tgz(tgz))
    if verts.shape != (468, 3):
        raise ValueError(f"expected 468 vertices, got {verts.shape}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_obj(args.out, verts * CM_TO_MM, uvs, tris)
    lo, hi = verts.min(0) * CM_TO_MM, verts.max(0) * CM_TO_MM
    print(f"{args.out}: {len(verts)} vertices, {len(tris)} triangles, extent {np.round(hi - lo, 1)} mm")


if __name__ == "__main__":
    main()
