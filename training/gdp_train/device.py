"""Where the trainer and the MGCN run: the `[train] device` setting."""

from __future__ import annotations

import torch


def pick_device(name: str) -> torch.device:
    """[train] device: "auto" (CUDA when present, else CPU), "cpu" or "cuda"."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name == "cuda" and not torch.cuda.is_available():
        raise ValueError('[train] device = "cuda" but PyTorch sees no CUDA device')
    return torch.device(name)
