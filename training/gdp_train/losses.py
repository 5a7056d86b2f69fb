"""Losses of GDPnet (paper eq. 4-10). Shapes: predictions and targets [2B, 3N] with the B frames t
first and their successors t+1 after; latents r (GDPnet's encoder) and r_hat (the MGCN encoder's code
of the ground-truth mesh) [B, 64]."""

from __future__ import annotations

import torch
from torch.nn import functional as F


def reconstruction(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """L_r: squared L2 per frame, averaged (eq. 8)."""
    return ((pred - target) ** 2).sum(dim=1).mean()


def velocity(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """L_v: squared L2 between predicted and true frame-to-frame motion (eq. 10)."""
    b = pred.shape[0] // 2
    dp = pred[b:] - pred[:b]
    dt = target[b:] - target[:b]
    return ((dp - dt) ** 2).sum(dim=1).mean()


def _gap_error(pred: torch.Tensor, target: torch.Tensor, upper: torch.Tensor, lower: torch.Tensor) -> torch.Tensor:
    """[2B]: squared error of the vertical gap of each inner-lip pair (upper[k], lower[k] vertex
    positions in the displacement vector), summed over pairs. The rest face cancels out of gap
    differences, so displacements suffice."""
    y = pred.view(pred.shape[0], -1, 3)[..., 1], target.view(target.shape[0], -1, 3)[..., 1]
    gap_pred, gap_true = y[0][:, upper] - y[0][:, lower], y[1][:, upper] - y[1][:, lower]
    return ((gap_pred - gap_true) ** 2).sum(dim=1)


def lip_gap(pred: torch.Tensor, target: torch.Tensor, upper: torch.Tensor, lower: torch.Tensor) -> torch.Tensor:
    """Our lip term (not the paper's): the inner-lip gap error averaged over frames. The L2 over all
    vertices weighs a 1 mm miss at the lips like one on the cheek; a viewer does not."""
    return _gap_error(pred, target, upper, lower).mean()


def bilabial_gap(
    pred: torch.Tensor, target: torch.Tensor, upper: torch.Tensor, lower: torch.Tensor, bilabial: torch.Tensor
) -> torch.Tensor:
    """Our closure term (not the paper's): the inner-lip gap error on the frames inside a p/b/m
    only (`bilabial` [2B], 1 there, else 0), averaged over all the batch's frames, so that its weight
    against L_r does not change with how many bilabials a batch holds. Where the teacher seals the
    lips this asks the face to seal them too; the misses it aims at are the short p/b/m and those
    running into a consonant (docs/results.md, "Where the lips miss")."""
    return (_gap_error(pred, target, upper, lower) * bilabial).mean()


def huber(r: torch.Tensor, r_hat: torch.Tensor, xi: float = 1.0) -> torch.Tensor:
    """L_c, Huber variant (eq. 4): element-wise Huber loss with threshold xi between r and r_hat,
    summed over the 64 dimensions and averaged over the batch."""
    return F.huber_loss(r, r_hat, delta=xi, reduction="none").sum(dim=1).mean()


def _centred_gaussian_gram(x: torch.Tensor) -> torch.Tensor:
    """H K H for K_ij = exp(-|x_i - x_j|^2 / (2 sigma^2)), sigma = median pairwise distance
    (eq. 6; the bandwidth is held fixed within a step, no gradient flows through it)."""
    d2 = torch.cdist(x, x).pow(2)
    off_diagonal = d2[~torch.eye(len(x), dtype=torch.bool, device=x.device)]
    sigma2 = off_diagonal.detach().median().clamp_min(1e-12)  # median of d^2 = (median d)^2
    k = torch.exp(-d2 / (2.0 * sigma2))
    return k - k.mean(dim=0, keepdim=True) - k.mean(dim=1, keepdim=True) + k.mean()


def normalised_hsic(x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """nHSIC(X, Y) = HSIC(X, Y) / sqrt(HSIC(X, X) HSIC(Y, Y)) in [0, 1] (eq. 5-7), with the biased
    empirical HSIC tr(K H L H) / (n-1)^2; the (n-1)^2 cancels in the ratio."""
    kx, ky = _centred_gaussian_gram(x), _centred_gaussian_gram(y)
    xy = (kx * ky).sum()
    return xy / torch.sqrt((kx * kx).sum() * (ky * ky).sum()).clamp_min(1e-12)


def hsic(r: torch.Tensor, r_hat: torch.Tensor) -> torch.Tensor:
    """L_c, HSIC variant: -nHSIC(r, r_hat), so minimising the loss maximises the dependence between
    the speech latent and the mesh code (the paper maximises HSIC; we read L_c as its negative)."""
    return -normalised_hsic(r, r_hat)


CONSTRAINTS = {"huber": huber, "hsic": hsic}
