"""Losses of GDPnet (paper eq. 4-10). Shapes: predictions and targets [2B, 3N] with the B frames t
first and their successors t+1 after; latents r, r_hat [B', 64]."""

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


def huber(r: torch.Tensor, r_hat: torch.Tensor, xi: float = 1.0) -> torch.Tensor:
    """Huber constraint between the speech latent and the geometry latent (eq. 4)."""
    return torch.nn.functional.huber_loss(r, r_hat, delta=xi, reduction="mean")


def _gaussian_gram(x: torch.Tensor) -> torch.Tensor:
    d2 = torch.cdist(x, x) ** 2
    # Median heuristic for the bandwidth (eq. 7).
    sigma2 = d2[d2 > 0].median().clamp_min(1e-8) if (d2 > 0).any() else torch.tensor(1.0)
    return torch.exp(-d2 / (2 * sigma2))


def hsic_loss(r: torch.Tensor, r_hat: torch.Tensor) -> torch.Tensor:
    """L_c = -normalised HSIC(r, r_hat) with Gaussian kernels (eq. 5-7): minimising it maximises the
    dependence between the speech latent and the geometry latent."""
    n = r.shape[0]
    h = torch.eye(n, device=r.device) - 1.0 / n
    k, l = _gaussian_gram(r), _gaussian_gram(r_hat)
    kc, lc = h @ k @ h, h @ l @ h
    hsic = (kc * lc).sum()
    norm = torch.sqrt((kc * kc).sum() * (lc * lc).sum()).clamp_min(1e-12)
    return -hsic / norm
