"""Losses of GDPnet (paper eq. 8-10). Shapes: predictions and targets [2B, 3N] with the B frames t
first and their successors t+1 after."""

from __future__ import annotations

import torch


def reconstruction(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """L_r: squared L2 per frame, averaged (eq. 8)."""
    return ((pred - target) ** 2).sum(dim=1).mean()


def velocity(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """L_v: squared L2 between predicted and true frame-to-frame motion (eq. 10)."""
    b = pred.shape[0] // 2
    dp = pred[b:] - pred[:b]
    dt = target[b:] - target[:b]
    return ((dp - dt) ** 2).sum(dim=1).mean()
