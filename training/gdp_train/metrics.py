"""Vertex errors (the paper's eq. 11 and the lip vertex error), in one place for training, model
selection, the MGCN and evaluation. Lip sync as people see it is gdp_train.lipsync.

Shapes: pred, target [F, 3N] or [F, N, 3] (torch tensors or numpy arrays, in mm) -> distances [F, N].
"""

from __future__ import annotations

import numpy as np
import torch


def vertex_distances(pred, target):
    """[F, N]: per-vertex L2 distance between predicted and true positions (or displacements)."""
    if isinstance(pred, torch.Tensor):
        return (pred.reshape(len(pred), -1, 3) - target.reshape(len(target), -1, 3)).norm(dim=2)
    return np.linalg.norm(
        np.asarray(pred).reshape(len(pred), -1, 3) - np.asarray(target).reshape(len(target), -1, 3), axis=2
    )


def mean_vertex_error_mm(pred, target) -> float:
    """Mean vertex error (eq. 11): the distance averaged over vertices and frames."""
    return float(vertex_distances(pred, target).mean())


def lip_vertex_error_mm(distances: np.ndarray, lips: np.ndarray) -> float:
    """Lip vertex error of distances [F, N]: the largest over the lip vertices, averaged over frames
    (true mm; FaceFormer-family papers report its square)."""
    return float(distances[:, lips].max(axis=1).mean())
