"""Writes rigs as glTF 2.0 binaries (.glb): meshes with named morph targets (`mesh.extras.targetNames`).

The trainer's side of the rig files gdp-core reads with `Rig::load` (the Rust side writes animations):
the shipped face (assets/face/mediapipe_face.glb, from corpus/mediapipe_shapes.py) and, at test time,
ICT-FaceKit as a character to retarget onto (never committed).

    meshes: [{"name", "positions" [N, 3] m, "triangles" [F, 3], "targets" {name: [N, 3] m},
              "color" (r, g, b) linear, optional "vertex_colors" [N, 3] linear (COLOR_0)}]
"""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np

FLOAT, UINT = 5126, 5125
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963


def arkit_spelling(name: str) -> str:
    """`mouthPress_L` (ICT-FaceKit, our rig npz) → `mouthPressLeft` (ARKit)."""
    for suffix, side in (("_L", "Left"), ("_R", "Right")):
        if name.endswith(suffix):
            return name[: -len(suffix)] + side
    return name


def vertex_normals(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Area-weighted unit normals [N, 3] of counter-clockwise triangles."""
    n = np.zeros_like(v, dtype=np.float64)
    face = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    for k in range(3):
        np.add.at(n, f[:, k], face)
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return (n / np.where(length > 0, length, 1)).astype(np.float32)


class _Builder:
    def __init__(self) -> None:
        self.bin = bytearray()
        self.doc: dict = {
            "asset": {"version": "2.0", "generator": "gdp_train.gltf_rig"},
            "bufferViews": [],
            "accessors": [],
        }

    def accessor(self, data: np.ndarray, kind: str, target: int | None, minmax: bool) -> int:
        data = np.ascontiguousarray(data)
        while len(self.bin) % 4:
            self.bin.append(0)
        view = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": data.nbytes}
        if target is not None:
            view["target"] = target
        self.bin += data.tobytes()
        self.doc["bufferViews"].append(view)
        acc = {
            "bufferView": len(self.doc["bufferViews"]) - 1,
            "componentType": UINT if data.dtype == np.uint32 else FLOAT,
            "count": int(data.size // (3 if kind == "VEC3" else 1)),
            "type": kind,
        }
        if minmax:
            acc["min"] = data.reshape(-1, 3).min(0).tolist()
            acc["max"] = data.reshape(-1, 3).max(0).tolist()
        self.doc["accessors"].append(acc)
        return len(self.doc["accessors"]) - 1


def write_glb(path: Path, meshes: list[dict]) -> None:
    """One node per mesh, all in scene 0; written atomically."""
    b = _Builder()
    b.doc.update(meshes=[], nodes=[], materials=[])
    for m in meshes:
        v = np.asarray(m["positions"], np.float32)
        f = np.asarray(m["triangles"], np.uint32)
        prim = {
            "attributes": {
                "POSITION": b.accessor(v, "VEC3", ARRAY_BUFFER, True),
                "NORMAL": b.accessor(vertex_normals(v, f.astype(np.int64)), "VEC3", ARRAY_BUFFER, True),
            },
            "indices": b.accessor(f.reshape(-1), "SCALAR", ELEMENT_ARRAY_BUFFER, False),
            "material": len(b.doc["materials"]),
        }
        if "vertex_colors" in m:
            prim["attributes"]["COLOR_0"] = b.accessor(
                np.asarray(m["vertex_colors"], np.float32), "VEC3", ARRAY_BUFFER, False
            )
        b.doc["materials"].append(
            {
                "name": m["name"],
                "pbrMetallicRoughness": {
                    "baseColorFactor": [*m.get("color", (0.8, 0.58, 0.48)), 1.0],
                    "metallicFactor": 0.0,
                    "roughnessFactor": 0.6,
                },
            }
        )
        mesh = {"name": m["name"], "primitives": [prim]}
        targets = m.get("targets", {})
        if targets:
            prim["targets"] = [
                {"POSITION": b.accessor(np.asarray(d, np.float32), "VEC3", ARRAY_BUFFER, True)}
                for d in targets.values()
            ]
            mesh["weights"] = [0.0] * len(targets)
            mesh["extras"] = {"targetNames": list(targets)}
        b.doc["meshes"].append(mesh)
        b.doc["nodes"].append({"name": m["name"], "mesh": len(b.doc["meshes"]) - 1})
    b.doc["scenes"] = [{"nodes": list(range(len(meshes)))}]
    b.doc["scene"] = 0
    while len(b.bin) % 4:
        b.bin.append(0)
    b.doc["buffers"] = [{"byteLength": len(b.bin)}]
    text = json.dumps(b.doc, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    out = struct.pack("<4sII", b"glTF", 2, 12 + 8 + len(text) + 8 + len(b.bin))
    out += struct.pack("<II", len(text), 0x4E4F534A) + text + struct.pack("<II", len(b.bin), 0x004E4942) + bytes(b.bin)
    tmp = path.with_suffix(".tmp.glb")
    tmp.write_bytes(out)
    tmp.replace(path)


def read_glb(path: Path) -> tuple[dict, bytes]:
    """(JSON document, BIN chunk) of a .glb."""
    data = path.read_bytes()
    magic, _, _ = struct.unpack_from("<4sII", data, 0)
    if magic != b"glTF":
        raise ValueError(f"{path}: not a .glb file")
    json_len, _ = struct.unpack_from("<II", data, 12)
    doc = json.loads(data[20 : 20 + json_len])
    rest = 20 + json_len
    bin_chunk = b""
    if rest + 8 <= len(data):
        bin_len, _ = struct.unpack_from("<II", data, rest)
        bin_chunk = data[rest + 8 : rest + 8 + bin_len]
    return doc, bin_chunk


def read_weight_animation(path: Path, name: str = "speech") -> dict[int, np.ndarray]:
    """node index -> [T, K] morph weights of the animation `name` in a .glb (float accessors)."""
    doc, blob = read_glb(path)

    def floats(accessor: int) -> np.ndarray:
        acc = doc["accessors"][accessor]
        view = doc["bufferViews"][acc["bufferView"]]
        start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
        return np.frombuffer(blob, np.float32, acc["count"] * (3 if acc["type"] == "VEC3" else 1), start)

    animation = next(a for a in doc["animations"] if a.get("name") == name)
    out = {}
    for channel in animation["channels"]:
        if channel["target"].get("path") != "weights":
            continue  # rotations (the head, the eyes) are not morph weights
        sampler = animation["samplers"][channel["sampler"]]
        times = floats(sampler["input"])
        out[channel["target"]["node"]] = floats(sampler["output"]).reshape(len(times), -1)
    return out
