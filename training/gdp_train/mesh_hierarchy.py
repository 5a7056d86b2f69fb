"""Mesh down/up-sampling hierarchy for the MGCN (CoMA's pyramid, built without quadric simplification).

CoMA simplifies the mesh by quadric edge collapse and keeps barycentric up-sampling weights. We build
the same kind of pyramid from the rest mesh's graph: each level keeps 1/factor of the vertices by
farthest-point sampling, every fine vertex belongs to the kept vertex nearest along the mesh
(multi-source Dijkstra on edge lengths), coarse vertices are joined when their cells touch, down-sampling
averages a cell, and up-sampling interpolates each fine vertex from its three nearest coarse vertices
(inverse-distance weights, a stand-in for CoMA's barycentric coordinates).

Shapes: rest vertices [N, 3]; edges [E, 2]; down [N_coarse, N] and up [N, N_coarse] as (index, value)
COO lists; the scaled Laplacian of each level [N_l, N_l].
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np
import torch


def edges_from_triangles(triangles: np.ndarray) -> np.ndarray:
    """[F, 3] -> [E, 2] unique undirected edges (i < j)."""
    e = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    e = np.sort(e, axis=1)
    return np.unique(e, axis=0)


def farthest_points(xyz: np.ndarray, count: int) -> np.ndarray:
    """Indices of `count` vertices spread by farthest-point sampling, starting at vertex 0."""
    chosen = [0]
    dist = np.linalg.norm(xyz - xyz[0], axis=1)
    for _ in range(count - 1):
        nxt = int(np.argmax(dist))
        chosen.append(nxt)
        dist = np.minimum(dist, np.linalg.norm(xyz - xyz[nxt], axis=1))
    return np.array(chosen)


def nearest_along_mesh(xyz: np.ndarray, edges: np.ndarray, sources: np.ndarray) -> np.ndarray:
    """[N] index into `sources` of the source each vertex is closest to along the mesh's edges;
    vertices no source can reach (a separate mesh piece) take the Euclidean-nearest source."""
    n = len(xyz)
    neighbours: list[list[tuple[int, float]]] = [[] for _ in range(n)]
    lengths = np.linalg.norm(xyz[edges[:, 0]] - xyz[edges[:, 1]], axis=1)
    for (a, b), w in zip(edges.tolist(), lengths.tolist()):
        neighbours[a].append((b, w))
        neighbours[b].append((a, w))
    owner = np.full(n, -1)
    best = np.full(n, np.inf)
    heap = [(0.0, int(v), k) for k, v in enumerate(sources)]
    for _, v, k in heap:
        best[v] = 0.0
    heapq.heapify(heap)
    while heap:
        d, v, k = heapq.heappop(heap)
        if owner[v] >= 0:
            continue
        owner[v] = k
        for u, w in neighbours[v]:
            if owner[u] < 0 and d + w < best[u]:
                best[u] = d + w
                heapq.heappush(heap, (d + w, u, k))
    lost = np.where(owner < 0)[0]
    if len(lost):
        owner[lost] = np.argmin(np.linalg.norm(xyz[lost, None] - xyz[None, sources], axis=2), axis=1)
    return owner


@dataclass
class Level:
    """One step of the pyramid from a fine level to the next coarser one."""

    kept: np.ndarray  # [N_coarse] fine-vertex indices of the coarse vertices
    owner: np.ndarray  # [N] coarse vertex of each fine vertex's cell
    up_index: np.ndarray  # [N, 3] coarse vertices each fine vertex interpolates from
    up_weight: np.ndarray  # [N, 3] their weights (rows sum to 1)
    coarse_edges: np.ndarray  # [E_coarse, 2]


def build_level(xyz: np.ndarray, edges: np.ndarray, factor: int) -> Level:
    kept = farthest_points(xyz, max(2, len(xyz) // factor))
    owner = nearest_along_mesh(xyz, edges, kept)
    pairs = np.sort(owner[edges], axis=1)
    coarse_edges = np.unique(pairs[pairs[:, 0] != pairs[:, 1]], axis=0)
    d = np.linalg.norm(xyz[:, None] - xyz[None, kept], axis=2)  # [N, N_coarse]
    up_index = np.argsort(d, axis=1)[:, :3]
    near = np.take_along_axis(d, up_index, axis=1)
    w = 1.0 / np.maximum(near, 1e-6)
    w[near[:, 0] < 1e-6] = [1.0, 0.0, 0.0]  # a kept vertex copies its coarse value
    return Level(kept, owner, up_index, (w / w.sum(axis=1, keepdims=True)).astype(np.float32), coarse_edges)


def build_hierarchy(
    xyz: np.ndarray, triangles: np.ndarray, levels: int, factor: int = 4
) -> tuple[list[np.ndarray], list[Level]]:
    """Edges of every level (finest first) and the `levels` down-sampling steps between them."""
    all_edges, steps = [edges_from_triangles(triangles)], []
    for _ in range(levels):
        step = build_level(xyz, all_edges[-1], factor)
        steps.append(step)
        xyz = xyz[step.kept]
        all_edges.append(step.coarse_edges)
    return all_edges, steps


def scaled_laplacian(edges: np.ndarray, n: int) -> torch.Tensor:
    """Sparse L~ = 2 L / lambda_max - I with L = I - D^-1/2 A D^-1/2 and lambda_max taken as 2
    (the usual ChebNet simplification), i.e. L~ = -D^-1/2 A D^-1/2, [n, n]."""
    i = np.concatenate([edges[:, 0], edges[:, 1]])
    j = np.concatenate([edges[:, 1], edges[:, 0]])
    degree = np.bincount(i, minlength=n).astype(np.float64)
    value = -1.0 / np.sqrt(np.maximum(degree[i], 1) * np.maximum(degree[j], 1))
    return torch.sparse_coo_tensor(
        np.stack([i, j]), value.astype(np.float32), (n, n), check_invariants=False
    ).coalesce()


def down_matrix(step: Level) -> torch.Tensor:
    """Sparse [N_coarse, N]: each coarse vertex = mean of its cell."""
    n = len(step.owner)
    counts = np.bincount(step.owner, minlength=len(step.kept)).astype(np.float32)
    value = 1.0 / counts[step.owner]
    return torch.sparse_coo_tensor(
        np.stack([step.owner, np.arange(n)]), value, (len(step.kept), n), check_invariants=False
    ).coalesce()


def up_matrix(step: Level) -> torch.Tensor:
    """Sparse [N, N_coarse]: each fine vertex from its three nearest coarse vertices."""
    n = len(step.owner)
    rows = np.repeat(np.arange(n), 3)
    return torch.sparse_coo_tensor(
        np.stack([rows, step.up_index.ravel()]), step.up_weight.ravel(), (n, len(step.kept)), check_invariants=False
    ).coalesce()
