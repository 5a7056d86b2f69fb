"""Writes one frame per blendshape of a rig (at full weight, after the neutral and a closed-lip
jawOpen + mouthClose) as [T, N, 3] .npy, for `gdp-viewer --animation ... --render-frames` and a
montage: the contact sheet in docs/rig_contact_sheet.png.

    python -m gdp_train.corpus.contact_sheet --out /tmp/sheet.npy
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from .rig import load_mediapipe


def frames(rig) -> tuple[np.ndarray, list[str]]:
    poses = [("neutral", {}), ("jawOpen+mouthClose", {"jawOpen": 1.0, "mouthClose": 1.0})]
    poses += [(n, {n: 1.0}) for n in rig.shape_names]
    weights = np.stack([rig.weights(w) for _, w in poses])
    return rig.weights_to_vertices(weights), [n for n, _ in poses]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    verts, names = frames(load_mediapipe())
    np.save(args.out, verts)
    args.out.with_suffix(".txt").write_text("\n".join(names) + "\n")
    print(f"{args.out}: {len(names)} poses")


if __name__ == "__main__":
    main()
