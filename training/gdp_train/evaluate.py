"""Per-subject errors of a trained model on a corpus split (the paper's Table 2 metrics):
mean vertex error in mm (eq. 11) and lip vertex error (max over lip vertices of the L2 distance,
averaged over frames; true mm, where FaceFormer-family papers report its square).

    python -m gdp_train.evaluate --corpus ../data/corpus-mediapipe --model ../assets/models/gdpnet-default.safetensors
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from .corpus.mediapipe_shapes import LOWER_INNER, LOWER_OUTER, UPPER_INNER, UPPER_OUTER
from .data import Corpus, window_index
from .model import load_gdpnet

LIP_VERTICES = sorted(set(UPPER_INNER + LOWER_INNER + UPPER_OUTER + LOWER_OUTER))


def evaluate(model_path: Path, corpus_dir: Path, splits=("val", "test")) -> list[dict]:
    model = load_gdpnet(str(model_path))
    cfg = model.cfg
    corpus = Corpus(corpus_dir, cfg.front_end, cfg.feature_fps)
    rows = []
    for split in splits:
        subjects = [s["name"] for s in corpus.meta["subjects"] if s["split"] == split]
        seqs = corpus.sequences(split)
        per_subject = len(seqs) // max(len(subjects), 1)
        for k, name in enumerate(subjects):
            mve, lve, still_mve, still_lve, frames = [], [], [], [], 0
            for s in seqs[k * per_subject : (k + 1) * per_subject]:
                n = len(s.features)
                windows = torch.from_numpy(s.features[window_index(n, cfg.window_frames)])
                style = torch.zeros(n, cfg.num_subjects)
                style[:, 0] = 1.0  # unseen subjects are conditioned on training subject 0, as VOCA evaluates
                with torch.inference_mode():
                    pred = model(windows, style).numpy().reshape(n, -1, 3)
                err = np.linalg.norm(pred - s.displacements.reshape(n, -1, 3), axis=2)
                mve.append(err.mean() * n)
                lve.append(err[:, LIP_VERTICES].max(axis=1).sum())
                # The still face (zero displacement) as a floor every model must beat.
                still = np.linalg.norm(s.displacements.reshape(n, -1, 3), axis=2)
                still_mve.append(still.mean() * n)
                still_lve.append(still[:, LIP_VERTICES].max(axis=1).sum())
                frames += n
            rows.append({"split": split, "subject": name, "frames": frames,
                         "mean_vertex_mm": float(np.sum(mve) / frames), "lip_vertex_mm": float(np.sum(lve) / frames),
                         "still_mean_vertex_mm": float(np.sum(still_mve) / frames), "still_lip_vertex_mm": float(np.sum(still_lve) / frames)})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--corpus", type=Path, required=True)
    ap.add_argument("--model", type=Path, required=True)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    rows = evaluate(args.model, args.corpus)
    print("| split | subject | frames | mean vertex error (mm) | lip vertex error (mm) | still face: mean / lip (mm) |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['split']} | {r['subject']} | {r['frames']} | {r['mean_vertex_mm']:.3f} | {r['lip_vertex_mm']:.3f} | {r['still_mean_vertex_mm']:.3f} / {r['still_lip_vertex_mm']:.3f} |")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
