"""Triangles of a mesh file for the trainer: PLY (ascii or binary little-endian) faces.

Shapes: -> triangles [F, 3] int64 (polygons fanned).
"""

from __future__ import annotations

import re
import struct
from pathlib import Path

import numpy as np

PLY_TYPES = {
    "char": "b",
    "uchar": "B",
    "int8": "b",
    "uint8": "B",
    "short": "h",
    "ushort": "H",
    "int16": "h",
    "uint16": "H",
    "int": "i",
    "uint": "I",
    "int32": "i",
    "uint32": "I",
    "float": "f",
    "float32": "f",
    "double": "d",
    "float64": "d",
}


def read_ply_triangles(path: Path) -> np.ndarray:
    data = path.read_bytes()
    if b"end_header\n" not in data:
        raise ValueError(f"{path}: not a PLY file (no end_header)")
    header, body = data.split(b"end_header\n", 1)
    text = header.decode("ascii", errors="replace")
    fmt = re.search(r"format (\S+)", text)
    elements, current = [], None
    for line in text.splitlines():
        t = line.split()
        if t[:1] == ["element"]:
            current = {"name": t[1], "count": int(t[2]), "props": []}
            elements.append(current)
        elif t[:1] == ["property"] and current is not None:
            current["props"].append(t[1:])
    tris = []
    if fmt and fmt.group(1) == "ascii":
        lines = body.decode("ascii", errors="replace").splitlines()
        pos = 0
        for e in elements:
            for _ in range(e["count"]):
                vals = lines[pos].split()
                pos += 1
                if e["name"] == "face":
                    idx = [int(v) for v in vals[1 : 1 + int(vals[0])]]
                    tris += [[idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1)]
        return np.array(tris, dtype=np.int64).reshape(-1, 3)
    if not fmt or fmt.group(1) != "binary_little_endian":
        raise ValueError(f"{path}: only ascii and binary_little_endian PLY are read")
    off = 0
    for e in elements:
        for _ in range(e["count"]):
            for prop in e["props"]:
                if prop[0] == "list":
                    (n,) = struct.unpack_from("<" + PLY_TYPES[prop[1]], body, off)
                    off += struct.calcsize(PLY_TYPES[prop[1]])
                    size = struct.calcsize(PLY_TYPES[prop[2]])
                    idx = struct.unpack_from(f"<{n}{PLY_TYPES[prop[2]]}", body, off)
                    off += n * size
                    if e["name"] == "face":
                        tris += [[idx[0], idx[k], idx[k + 1]] for k in range(1, n - 1)]
                else:
                    off += struct.calcsize(PLY_TYPES[prop[0]])
    return np.array(tris, dtype=np.int64).reshape(-1, 3)
