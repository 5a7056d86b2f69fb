"""Writes the golden parity files gdp-core's tests read: for each ablation variant, a small
random-init model, input windows, a style and the expected output.

    python -m gdp_train.golden --out ../tests/data/gdpnet     # from training/

Files per variant V: V.safetensors (model), V_io.safetensors (windows [B, W, D], style [S],
expected [B, 3N]). Deterministic: the same seed gives byte-identical files.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch
from safetensors.torch import save_file

from .model import GdpNet, GdpNetConfig, save_gdpnet

# name: (dense, attention) -- the inference-relevant switches; the constraint only changes training.
VARIANTS = {
    "voca": (False, False),
    "dense": (True, False),
    "attention": (False, True),
    "gdpnet": (True, True),
}


def make_variant(name: str, dense: bool, attention: bool, seed: int) -> tuple[GdpNet, dict]:
    g = torch.Generator().manual_seed(seed)
    cfg = GdpNetConfig(
        feature_dim=24,
        subject_names=["F1", "M1", "F2"],
        num_vertices=40,
        dense=dense,
        attention=attention,
        front_end="precomputed",
    )
    torch.manual_seed(seed)
    model = GdpNet(cfg)
    with torch.no_grad():
        bn = model.input_norm
        bn.running_mean.copy_(torch.randn(cfg.feature_dim, generator=g) * 0.5)
        bn.running_var.copy_(torch.rand(cfg.feature_dim, generator=g) + 0.5)
        bn.weight.copy_(torch.rand(cfg.feature_dim, generator=g) + 0.5)
        bn.bias.copy_(torch.randn(cfg.feature_dim, generator=g) * 0.1)
    model.eval()
    windows = torch.randn(5, cfg.window_frames, cfg.feature_dim, generator=g)
    style = torch.tensor([0.2, 0.0, 0.8])
    with torch.no_grad():
        expected = model(windows, style.expand(5, 3))
    return model, {"windows": windows, "style": style, "expected": expected}


def write_all(out_dir: Path, seed: int = 7) -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for i, (name, (dense, attention)) in enumerate(VARIANTS.items()):
        model, io = make_variant(name, dense, attention, seed + i)
        save_gdpnet(model, str(out_dir / f"{name}.safetensors"))
        save_file({k: v.contiguous() for k, v in io.items()}, str(out_dir / f"{name}_io.safetensors"))
        written += [out_dir / f"{name}.safetensors", out_dir / f"{name}_io.safetensors"]
    return written


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[2] / "tests/data/gdpnet")
    ap.add_argument("--seed", type=int, default=7)
    args = ap.parse_args()
    for p in write_all(args.out, args.seed):
        print(p)


if __name__ == "__main__":
    main()
