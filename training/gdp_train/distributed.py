"""Data-parallel training on PyTorch's distributed engine: `torchrun --nproc_per_node N -m
gdp_train.train …` runs N processes (gloo on CPUs, NCCL on GPUs, one GPU per process), each on its
share of every batch, with gradients averaged by DistributedDataParallel. Without torchrun's
environment (WORLD_SIZE unset or 1) everything is a single process and nothing changes.

Every process draws the same batches (the same seeded generator) and takes every N-th pair of
consecutive frames; its loss is scaled by its share, so the averaged gradient is the full batch's
and N processes follow the single-process run up to float rounding (tests/test_distributed.py).
The input batch norm normalises with the statistics of the whole batch, all-reduced across the
processes (`sync_batch_norms`), as a single process computes them.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import torch


def _synced_batch_norm(bn: torch.nn.BatchNorm1d, x: torch.Tensor) -> torch.Tensor:
    """BatchNorm1d over [B, C, L] with the statistics of the whole batch across processes (the sums are
    all-reduced with autograd), as one process sees them. torch's SyncBatchNorm runs only on GPUs."""
    if not bn.training:
        return torch.nn.functional.batch_norm(
            x, bn.running_mean, bn.running_var, bn.weight, bn.bias, False, 0.0, bn.eps
        )
    from torch.distributed.nn.functional import all_reduce

    c = x.shape[1]
    count = torch.tensor([x.shape[0] * x.shape[2]], dtype=x.dtype, device=x.device)
    sums = all_reduce(torch.cat([x.sum(dim=(0, 2)), (x * x).sum(dim=(0, 2)), count]))
    total = sums[-1]
    mean = sums[:c] / total
    var = sums[c : 2 * c] / total - mean * mean
    with torch.no_grad():
        m = bn.momentum
        bn.running_mean.mul_(1 - m).add_(m * mean)
        bn.running_var.mul_(1 - m).add_(m * var * total / (total - 1))
        bn.num_batches_tracked += 1
    return (x - mean[None, :, None]) / torch.sqrt(var[None, :, None] + bn.eps) * bn.weight[None, :, None] + bn.bias[
        None, :, None
    ]


def sync_batch_norms(model: torch.nn.Module) -> None:
    """Every BatchNorm1d of `model` normalises with the whole batch's statistics (names and weights unchanged)."""
    for module in model.modules():
        if isinstance(module, torch.nn.BatchNorm1d):
            module.forward = lambda x, bn=module: _synced_batch_norm(bn, x)


class _WithLatent(torch.nn.Module):
    """GdpNet's `forward_with_latent` as a module's forward, for DistributedDataParallel."""

    def __init__(self, model: torch.nn.Module):
        super().__init__()
        self.model = model

    def forward(self, windows: torch.Tensor, style: torch.Tensor):
        return self.model.forward_with_latent(windows, style)


@dataclass
class Distributed:
    rank: int = 0
    world: int = 1
    local_rank: int = 0

    @property
    def is_main(self) -> bool:
        return self.rank == 0

    def device(self, device: torch.device) -> torch.device:
        """The process's own GPU under NCCL; the given device otherwise."""
        return torch.device("cuda", self.local_rank) if device.type == "cuda" and self.world > 1 else device

    def wrap(self, model: torch.nn.Module) -> torch.nn.Module:
        """A module whose forward is `model.forward_with_latent`, gradient-averaging across processes."""
        net = _WithLatent(model)
        if self.world == 1:
            return net
        sync_batch_norms(model)
        ids = [self.local_rank] if next(model.parameters()).is_cuda else None
        # Buffers (the batch norm's running statistics) are kept in step by the synced statistics.
        return torch.nn.parallel.DistributedDataParallel(net, device_ids=ids, broadcast_buffers=False)

    def shard(self, idx: torch.Tensor) -> tuple[torch.Tensor, float]:
        """This process's pairs of a batch [2B] (B frames, then their successors) and its loss scale."""
        if self.world == 1:
            return idx, 1.0
        b = len(idx) // 2
        starts = idx[:b][self.rank :: self.world]
        scale = self.world * len(starts) / b
        if len(starts) == 0:  # fewer pairs than processes: take part in the all-reduce with weight 0
            starts, scale = idx[:1], 0.0
        return torch.cat([starts, starts + 1]), scale

    def close(self) -> None:
        if self.world > 1:
            torch.distributed.destroy_process_group()


def setup(device: torch.device) -> Distributed:
    """Joins torchrun's process group when there is one (env WORLD_SIZE > 1)."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world == 1:
        return Distributed()
    d = Distributed(int(os.environ["RANK"]), world, int(os.environ.get("LOCAL_RANK", "0")))
    backend = "nccl" if device.type == "cuda" else "gloo"
    if backend == "nccl":
        torch.cuda.set_device(d.local_rank)
    torch.distributed.init_process_group(backend=backend)
    return d
