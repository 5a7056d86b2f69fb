"""MGCN: the multi-column graph-convolution mesh autoencoder whose code r_hat guides GDPnet's latent r.

    python -m gdp_train.mgcn --corpus ../data/corpus-mediapipe --out ../data/mgcn-mediapipe.pt

Our reading of Li et al. (CGF 2019) as GDPnet uses it: the encoder has several columns of Chebyshev
spectral graph convolutions (ChebNet, polynomial order K differs per column, so each column sees a
different receptive field), each column down-sampling the mesh through the same CoMA-style pyramid
(gdp_train.mesh_hierarchy); the columns' flattened coarse features are concatenated and mapped to the
64-d code. The decoder is a single CoMA column (up-sampling + Chebyshev convolutions) back to the
displacements. Trained on the training split's displacements only, with an L1 loss as CoMA; frames
are a documented subset (every `frame_stride`-th frame: consecutive frames at 60 fps are nearly equal).

Shapes: displacements [B, 3N] (mm) -> code [B, 64] -> displacements [B, 3N]. Inside, features are kept
as [N_level, B, C] so the sparse graph operators apply without transposes.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from .data import Corpus
from .device import pick_device
from .metrics import mean_vertex_error_mm
from .mesh_hierarchy import build_hierarchy, down_matrix, scaled_laplacian, up_matrix


@dataclass
class MgcnConfig:
    num_vertices: int
    column_orders: list[int] = field(default_factory=lambda: [2, 4, 6])  # Chebyshev K per encoder column
    channels: list[int] = field(default_factory=lambda: [16, 32, 32])  # per pyramid level, finest first
    decoder_order: int = 6
    code_dim: int = 64
    factor: int = 4  # vertices kept per down-sampling step: 1 / factor


def sparse_apply(matrix: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
    """[M, N] sparse @ x [N, B, C] -> [M, B, C]."""
    n, b, c = x.shape
    return torch.sparse.mm(matrix, x.reshape(n, b * c)).reshape(-1, b, c)


class ChebConv(nn.Module):
    """y = sum_k T_k(L~) x W_k + bias, T_0 = I, T_1 = L~, T_k = 2 L~ T_{k-1} - T_{k-2}."""

    def __init__(self, cin: int, cout: int, order: int):
        super().__init__()
        self.weight = nn.Parameter(torch.empty(order, cin, cout))
        nn.init.xavier_uniform_(self.weight.view(order * cin, cout))
        self.bias = nn.Parameter(torch.zeros(cout))

    def forward(self, x: torch.Tensor, laplacian: torch.Tensor) -> torch.Tensor:
        """x [N, B, Cin] -> [N, B, Cout]."""
        out = torch.matmul(x, self.weight[0]) + self.bias
        previous, current = None, x
        for k in range(1, len(self.weight)):
            nxt = sparse_apply(laplacian, current)
            nxt = nxt if previous is None else 2.0 * nxt - previous
            previous, current = current, nxt
            out = out + torch.matmul(current, self.weight[k])
        return out


class EncoderColumn(nn.Module):
    def __init__(self, cfg: MgcnConfig, order: int):
        super().__init__()
        widths = [3, *cfg.channels]
        self.convs = nn.ModuleList(ChebConv(a, b, order) for a, b in zip(widths[:-1], widths[1:]))

    def forward(self, x: torch.Tensor, laplacians, downs) -> torch.Tensor:
        """[N, B, 3] -> [B, N_coarsest * C_last]."""
        for conv, lap, down in zip(self.convs, laplacians, downs):
            x = sparse_apply(down, F.elu(conv(x, lap)))
        return x.permute(1, 0, 2).flatten(1)


class Mgcn(nn.Module):
    def __init__(
        self,
        cfg: MgcnConfig,
        laplacians: list[torch.Tensor],
        downs: list[torch.Tensor],
        ups: list[torch.Tensor],
        mean: torch.Tensor,
        scale: float,
    ):
        super().__init__()
        self.cfg = cfg
        self.laplacians, self.downs, self.ups = laplacians, downs, ups  # finest first
        self.register_buffer("mean", mean)  # [3N] mean training displacement
        self.register_buffer("scale", torch.tensor(float(scale)))  # their overall std, mm
        coarsest = downs[-1].shape[0]
        self.coarsest = coarsest
        self.columns = nn.ModuleList(EncoderColumn(cfg, k) for k in cfg.column_orders)
        self.to_code = nn.Linear(len(cfg.column_orders) * coarsest * cfg.channels[-1], cfg.code_dim)
        self.from_code = nn.Linear(cfg.code_dim, coarsest * cfg.channels[-1])
        widths = [*reversed(cfg.channels), cfg.channels[0]]
        self.decoder = nn.ModuleList(ChebConv(a, b, cfg.decoder_order) for a, b in zip(widths[:-1], widths[1:]))
        self.to_xyz = ChebConv(cfg.channels[0], 3, cfg.decoder_order)

    @property
    def num_vertices(self) -> int:
        return self.cfg.num_vertices

    def _apply(self, fn, recurse=True):
        """.to(device) / .cpu() also move the pyramid's sparse operators (plain lists, not buffers)."""
        super()._apply(fn, recurse)
        self.laplacians, self.downs, self.ups = (
            [fn(t) for t in ops] for ops in (self.laplacians, self.downs, self.ups)
        )
        return self

    def encode(self, displacements: torch.Tensor) -> torch.Tensor:
        """[B, 3N] mm -> r_hat [B, 64]."""
        x = ((displacements - self.mean) / self.scale).view(len(displacements), -1, 3).permute(1, 0, 2)
        return self.to_code(torch.cat([c(x, self.laplacians, self.downs) for c in self.columns], dim=1))

    def decode(self, code: torch.Tensor) -> torch.Tensor:
        """[B, 64] -> [B, 3N] mm."""
        x = self.from_code(code).view(len(code), self.coarsest, -1).permute(1, 0, 2)
        for conv, up, lap in zip(self.decoder, reversed(self.ups), reversed(self.laplacians[:-1])):
            x = F.elu(conv(sparse_apply(up, x), lap))
        x = self.to_xyz(x, self.laplacians[0])
        return x.permute(1, 0, 2).reshape(len(code), -1) * self.scale + self.mean

    def forward(self, displacements: torch.Tensor) -> torch.Tensor:
        return self.decode(self.encode(displacements))


def build_mgcn(cfg: MgcnConfig, rest: np.ndarray, triangles: np.ndarray, mean: torch.Tensor, scale: float) -> Mgcn:
    edges, steps = build_hierarchy(rest, triangles, len(cfg.channels), cfg.factor)
    sizes = [len(rest)] + [len(s.kept) for s in steps]
    laplacians = [scaled_laplacian(e, n) for e, n in zip(edges, sizes)]
    return Mgcn(cfg, laplacians, [down_matrix(s) for s in steps], [up_matrix(s) for s in steps], mean, scale)


def save_mgcn(model: Mgcn, path: Path) -> None:
    """Config, weights and the pyramid's sparse operators in one torch file (training-only artefact)."""
    tmp = path.with_suffix(".tmp")
    torch.save(
        {
            "config": dataclasses.asdict(model.cfg),
            "state": model.state_dict(),
            "laplacians": model.laplacians,
            "downs": model.downs,
            "ups": model.ups,
        },
        tmp,
    )
    tmp.replace(path)


def load_mgcn(path: Path) -> Mgcn:
    if not Path(path).exists():
        raise FileNotFoundError(f"{path}: no MGCN model there (train one with python -m gdp_train.mgcn)")
    d = torch.load(path, weights_only=False, map_location="cpu")  # our own file: skips the slow sparse-invariant scan
    model = Mgcn(MgcnConfig(**d["config"]), d["laplacians"], d["downs"], d["ups"], d["state"]["mean"], 1.0)
    model.load_state_dict(d["state"])
    return model.eval()


def pca_error_mm(train: torch.Tensor, val: torch.Tensor, k: int) -> float:
    """Reference: validation error of the best linear code of the same size (top-k PCA of train)."""
    mean = train.mean(dim=0)
    _, _, vt = torch.linalg.svd((train - mean).double(), full_matrices=False)
    basis = vt[:k].float()
    return mean_vertex_error_mm(((val - mean) @ basis.T) @ basis + mean, val)


def train_mgcn(
    corpus_dir: Path,
    out: Path,
    region: str = "mouth",
    epochs: int = 30,
    frame_stride: int = 4,
    batch: int = 64,
    lr: float = 1e-3,
    seed: int = 0,
    threads: int = 1,
    device: str = "auto",
) -> dict:
    dev = pick_device(device)
    torch.manual_seed(seed)
    torch.set_num_threads(threads)
    corpus = Corpus(corpus_dir, region=region)
    train = torch.from_numpy(corpus.displacement_frames("train", frame_stride))
    val = torch.from_numpy(corpus.displacement_frames("val", frame_stride))
    mean = train.mean(dim=0)
    scale = float((train - mean).std())
    cfg = MgcnConfig(num_vertices=train.shape[1] // 3)
    model = build_mgcn(cfg, corpus.rest_vertices(), corpus.triangles(), mean, scale).to(dev)
    levels = [cfg.num_vertices] + [d.shape[0] for d in model.downs]
    print(
        f"MGCN on {cfg.num_vertices} vertices, pyramid {levels}, {len(train)} training / {len(val)} validation frames",
        flush=True,
    )
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, epochs)
    g = torch.Generator().manual_seed(seed)
    started, history, best, best_state = time.time(), [], float("inf"), None
    for epoch in range(epochs):
        model.train()
        for idx in torch.randperm(len(train), generator=g).split(batch):
            x = train[idx].to(dev)
            loss = (model(x) - x).abs().mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
        sched.step()
        model.eval()
        with torch.inference_mode():
            val_mm = mean_vertex_error_mm(torch.cat([model(v.to(dev)).cpu() for v in val.split(512)]), val)
        if val_mm < best:
            best, best_state = val_mm, {k: v.detach().cpu().clone() for k, v in model.state_dict().items()}
        history.append({"epoch": epoch + 1, "val_mm": val_mm, "secs": round(time.time() - started, 1)})
        print(
            f"epoch {epoch + 1}/{epochs}: val reconstruction {val_mm:.4f} mm (best {best:.4f}), {time.time() - started:.0f} s",
            flush=True,
        )
    model.cpu().load_state_dict(best_state)
    out.parent.mkdir(parents=True, exist_ok=True)
    save_mgcn(model, out)
    report = {
        "vertices": cfg.num_vertices,
        "pyramid": levels,
        "train_frames": len(train),
        "val_frames": len(val),
        "frame_stride": frame_stride,
        "val_mm": best,
        "pca64_val_mm": pca_error_mm(train, val, cfg.code_dim),
        "still_val_mm": mean_vertex_error_mm(torch.zeros_like(val), val),
        "history": history,
    }
    out.with_suffix(".json").write_text(json.dumps(report, indent=1))
    return report


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--corpus", type=Path, required=True)
    ap.add_argument("--out", type=Path, required=True, help="model file (.pt); a .json report goes beside it")
    ap.add_argument("--region", default="mouth", choices=["mouth", "face"], help="vertices of an ICT corpus")
    ap.add_argument("--epochs", type=int, default=30)
    ap.add_argument("--frame-stride", type=int, default=4, help="train on every n-th frame")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--threads", type=int, default=1, help="torch threads (more than the free cores slows it down many times)"
    )
    args = ap.parse_args()
    r = train_mgcn(
        args.corpus, args.out, args.region, args.epochs, args.frame_stride, seed=args.seed, threads=args.threads
    )
    print(
        f"MGCN validation reconstruction {r['val_mm']:.4f} mm (64-d PCA: {r['pca64_val_mm']:.4f} mm, "
        f"still face: {r['still_val_mm']:.4f} mm) -> {args.out}"
    )


if __name__ == "__main__":
    main()
