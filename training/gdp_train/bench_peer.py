"""PyTorch peer for `gdp bench`: writes random GDPnet models and features, times the PyTorch
forward on them, prints one JSON line per configuration. gdp bench then times Rust on the same
files in the same invocation and prints the ratios.

    python -m gdp_train.bench_peer --dir /tmp/b --vertices 5023,468 --frames 240,3600 --threads 1,2
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch

from .model import GdpNet, GdpNetConfig, save_gdpnet


def ints(text: str) -> list[int]:
    return [int(x) for x in text.split(",") if x]


def window_index(first: int, count: int, total: int, w: int, past: int) -> torch.Tensor:
    """[count, W] source frames of the edge-padded windows of frames first..first+count, each
    reaching `past` frames back (as gdp_core::model::windows)."""
    frames = torch.arange(first, first + count)[:, None]
    return (frames - past + torch.arange(w)[None, :]).clamp(0, total - 1)


def animate(model: GdpNet, feats: torch.Tensor, style: torch.Tensor, batch: int) -> torch.Tensor:
    total = feats.shape[0]
    out = torch.empty(total, 3 * model.cfg.num_vertices)
    for first in range(0, total, batch):
        count = min(batch, total - first)
        win = feats[window_index(first, count, total, model.cfg.window_frames, model.cfg.past_frames)]
        out[first : first + count] = model(win, style.expand(count, -1))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dir", type=Path, required=True)
    ap.add_argument("--vertices", type=ints, default=[5023, 468])
    ap.add_argument("--frames", type=ints, default=[240, 3600])
    ap.add_argument("--threads", type=ints, default=[1, 2])
    ap.add_argument("--batch", type=int, default=256)
    ap.add_argument("--feature-dim", type=int, default=384)
    ap.add_argument("--subjects", type=int, default=8)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    args.dir.mkdir(parents=True, exist_ok=True)
    torch.set_num_interop_threads(1)
    rng = np.random.default_rng(0)
    feats = {}
    for f in args.frames:
        a = rng.standard_normal((f, args.feature_dim), dtype=np.float32)
        np.save(args.dir / f"features_{f}.npy", a)
        feats[f] = torch.from_numpy(a)
    for n in args.vertices:
        torch.manual_seed(n)
        cfg = GdpNetConfig(
            feature_dim=args.feature_dim, subject_names=[f"S{i}" for i in range(args.subjects)], num_vertices=n
        )
        model = GdpNet(cfg).eval()
        save_gdpnet(model, str(args.dir / f"model_{n}.safetensors"))
        style = torch.zeros(args.subjects)
        style[0] = 1.0
        for t in args.threads:
            torch.set_num_threads(t)
            for f in args.frames:
                for batch in sorted({min(args.batch, f), 1} if f == min(args.frames) else {min(args.batch, f)}):
                    with torch.inference_mode():
                        animate(model, feats[f][: min(f, 32)], style, batch)  # warm-up
                        best = float("inf")
                        for _ in range(args.repeats if batch > 1 else 2):
                            t0 = time.perf_counter()
                            animate(model, feats[f], style, batch)
                            best = min(best, time.perf_counter() - t0)
                    print(
                        json.dumps({"vertices": n, "frames": f, "threads": t, "batch": batch, "secs": best}), flush=True
                    )


if __name__ == "__main__":
    main()
