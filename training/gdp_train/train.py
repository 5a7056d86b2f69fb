"""Trains GDPnet on a corpus and exports the best checkpoint (by validation vertex error) in the
safetensors layout gdp-core loads.

    python -m gdp_train.train --corpus ../data/corpus-mediapipe --config configs/default.toml \
        --out ../assets/models/gdpnet-default.safetensors

L = L_r + lambda_c * L_c + lambda_v * L_v (paper eq. 9) over pairs of consecutive frames; Adam. L_c
(config [model] constraint = "huber" or "hsic") ties GDPnet's latent r to the code r_hat that a
trained MGCN mesh autoencoder ([model] mgcn = path, see gdp_train.mgcn) gives each ground-truth frame.
The output layer starts from the top PCA components of the training displacements scaled by their
standard deviations (bias zero). The best checkpoint is chosen by validation vertex error with each
validation subject under its best-fitting training style.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from . import distributed, losses
from .device import pick_device
from .metrics import vertex_distances
from .data import Corpus, FrameData
from .model import GdpNet, GdpNetConfig, one_style, save_gdpnet


def pca_init(model: GdpNet, targets: torch.Tensor, k: int, max_frames: int = 20000, seed: int = 0) -> None:
    """output.weight [3N, k] = top-k principal directions x their standard deviations; bias 0."""
    g = torch.Generator().manual_seed(seed)
    idx = torch.randperm(len(targets), generator=g)[:max_frames]
    x = targets[idx].double()
    x = x - x.mean(dim=0, keepdim=True)
    _, s, vt = torch.linalg.svd(x, full_matrices=False)
    std = s[:k] / np.sqrt(len(x))
    with torch.no_grad():
        model.output.weight.copy_((vt[:k].T * std).float())
        model.output.bias.zero_()


def vertex_errors_mm(model: GdpNet, data: FrameData, style: int | None = None, batch: int = 1024) -> torch.Tensor:
    """Per-frame mean vertex error (eq. 11) in mm, [F]; conditioned on each frame's own subject, or
    on training subject `style` for every frame."""
    model.eval()
    device = model.output.weight.device
    out = []
    with torch.inference_mode():
        for i in range(0, len(data), batch):
            idx = torch.arange(i, min(i + batch, len(data)))
            one_hot = data.one_hot(idx) if style is None else one_style(style, len(idx), data.num_subjects)
            pred = model(data.windows(idx).to(device), one_hot.to(device))
            out.append(vertex_distances(pred, data.targets[idx].to(device)).mean(dim=1).cpu())
    model.train()
    return torch.cat(out)


def val_error_as_s00_mm(model: GdpNet, data: FrameData) -> float:
    """Validation error with every frame conditioned on its own subject index (unseen subjects: S00)."""
    return float(vertex_errors_mm(model, data).mean())


def best_style_error_mm(model: GdpNet, data: FrameData) -> float:
    """Validation error for model selection: each unseen subject under the training style that fits
    it best (min over the S styles), averaged over frames. Conditioning every unseen subject on one
    fixed training style would select for that style's match, not for lip sync."""
    per_style = torch.stack([vertex_errors_mm(model, data, s) for s in range(data.num_subjects)])  # [S, F]
    total = 0.0
    for g in range(len(data.group_names)):
        mask = data.groups == g
        total += float(per_style[:, mask].mean(dim=1).min()) * int(mask.sum())
    return total / len(data)


def learning_rate_schedule(opt: torch.optim.Optimizer, name: str, total_steps: int, lr: float):
    """[train] lr_schedule: "constant" (the paper's Adam at one rate) or "cosine" (ours: from lr down to
    lr / 10 over all steps, so the last epochs refine instead of jittering around the minimum)."""
    if name == "constant":
        return torch.optim.lr_scheduler.LambdaLR(opt, lambda step: 1.0)
    if name == "cosine":
        return torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=max(total_steps, 1), eta_min=lr / 10)
    raise ValueError(f"[train] lr_schedule = {name!r}: use constant or cosine")


def mesh_codes(mgcn_path: Path, targets: torch.Tensor, batch: int = 512) -> torch.Tensor:
    """r_hat [F, 64]: the frozen MGCN encoder's code of every ground-truth frame [F, 3N]."""
    from .mgcn import load_mgcn

    mgcn = load_mgcn(mgcn_path)
    if mgcn.num_vertices * 3 != targets.shape[1]:
        raise ValueError(
            f"{mgcn_path} encodes {mgcn.num_vertices} vertices but the corpus frames have {targets.shape[1] // 3}"
        )
    with torch.inference_mode():
        return torch.cat([mgcn.encode(targets[i : i + batch]) for i in range(0, len(targets), batch)])


def train(corpus_dir: Path, cfg: dict, out: Path, log: Path | None = None) -> dict:
    t, m = cfg["train"], cfg["model"]
    torch.manual_seed(t["seed"])
    torch.set_num_threads(t.get("threads", 2))
    # [data] encoder_window = [window_s, overlap_s] overrides the Whisper encoder's default windows (up to 6 s)
    # (long joined training clips are encoded whole with [30, 1]); evaluate with the same --encoder-window.
    encoder_window = tuple(cfg["data"]["encoder_window"]) if "encoder_window" in cfg["data"] else None
    corpus = Corpus(
        corpus_dir,
        cfg["data"]["front_end"],
        cfg["data"]["feature_fps"],
        region=cfg["data"].get("region", "mouth"),
        encoder_window=encoder_window,
    )
    window = cfg["model"]["window_frames"]
    train_seqs, val_seqs = corpus.sequences("train"), corpus.sequences("val")
    subjects = corpus.train_subjects
    gcfg = GdpNetConfig(
        feature_dim=train_seqs[0].features.shape[1],
        subject_names=subjects,
        num_vertices=train_seqs[0].displacements.shape[1] // 3,
        window_frames=window,
        window_future_frames=m.get("window_future_frames"),
        fps=corpus.fps,
        feature_fps=cfg["data"]["feature_fps"],
        front_end=cfg["data"]["front_end"],
        dense=m["dense"],
        attention=m["attention"],
        constraint=m.get("constraint", "none"),
    )
    lambda_bilabial = t.get("lambda_bilabial", 0.0)
    train_data = FrameData(
        train_seqs, window, len(subjects), gcfg.past_frames, bilabial_fps=corpus.fps if lambda_bilabial else None
    )
    val_data = FrameData(val_seqs, window, len(subjects), gcfg.past_frames)
    constraint = losses.CONSTRAINTS.get(gcfg.constraint)
    if gcfg.constraint != "none" and constraint is None:
        raise ValueError(f"[model] constraint = {gcfg.constraint!r}: use none, huber or hsic")
    codes = mesh_codes(Path(m["mgcn"]), train_data.targets) if constraint else None
    dist = distributed.setup(pick_device(t.get("device", "auto")))
    device = dist.device(pick_device(t.get("device", "auto")))
    model = GdpNet(gcfg)
    pca_init(model, train_data.targets, t["pca_components"], seed=t["seed"])
    model.to(device)
    net = dist.wrap(model)
    codes = codes.to(device) if codes is not None else None
    lambda_lip = t.get("lambda_lip", 0.0)
    lip_upper, lip_lower = (torch.from_numpy(np.asarray(a)).to(device) for a in corpus.lip_pairs())
    opt = torch.optim.Adam(model.parameters(), lr=t["lr"])
    g = torch.Generator().manual_seed(t["seed"])
    history, best, best_state, started = [], float("inf"), None, time.time()
    # A progress bar over all steps on a terminal; piped (logs, CI), only the line per epoch below.
    steps = -(-len(train_data.pair_starts) // t["batch_pairs"])
    schedule = learning_rate_schedule(opt, t.get("lr_schedule", "constant"), t["epochs"] * steps, t["lr"])
    bar = tqdm(
        total=t["epochs"] * steps, unit="step", dynamic_ncols=True, disable=not (dist.is_main and sys.stderr.isatty())
    )
    for epoch in range(t["epochs"]):
        losses_epoch = []
        for batch in train_data.pair_batches(t["batch_pairs"], g):
            bar.update(1)
            idx, share = dist.shard(batch)
            pred, r = net(train_data.windows(idx).to(device), train_data.one_hot(idx).to(device))
            target = train_data.targets[idx].to(device)
            loss = losses.reconstruction(pred, target) + t["lambda_v"] * losses.velocity(pred, target)
            if lambda_lip:
                loss = loss + lambda_lip * losses.lip_gap(pred, target, lip_upper, lip_lower)
            if lambda_bilabial:
                bilabial = train_data.bilabial[idx].to(device, torch.float32)
                loss = loss + lambda_bilabial * losses.bilabial_gap(pred, target, lip_upper, lip_lower, bilabial)
            if constraint:
                loss = loss + t["lambda_c"] * constraint(r, codes[idx.to(device)])
            opt.zero_grad()
            (loss * share).backward()
            opt.step()
            schedule.step()
            losses_epoch.append(float(loss.detach()))
        val = best_style_error_mm(model, val_data)
        elapsed = time.time() - started
        if val < best:
            best, best_time = val, elapsed
            best_state = {k: v.detach().cpu().clone() for k, v in model.state_dict().items()}
        history.append(
            {
                "epoch": epoch + 1,
                "loss": float(np.mean(losses_epoch)),
                "val_mm": val,
                "val_mm_as_s00": val_error_as_s00_mm(model, val_data),
                "secs": round(elapsed, 1),
            }
        )
        eta = elapsed / (epoch + 1) * (t["epochs"] - epoch - 1)
        if dist.is_main:
            bar.write(
                f"epoch {epoch + 1}/{t['epochs']}: loss {np.mean(losses_epoch):.3f}, val {val:.4f} mm (best {best:.4f}), {elapsed:.0f} s, ~{eta:.0f} s left",
                file=sys.stdout,
            )
            sys.stdout.flush()
    bar.close()
    model.cpu().load_state_dict(best_state)
    model.eval()
    report = {
        "best_val_mm": best,
        "secs_to_best": round(best_time, 1),
        "train_frames": len(train_data),
        "val_frames": len(val_data),
        "processes": dist.world,
        "history": history,
    }
    if dist.is_main:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_suffix(".tmp")
        save_gdpnet(model, str(tmp))
        tmp.replace(out)
        if log:
            log.write_text(json.dumps(report, indent=1))
    dist.close()
    return report


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--corpus", type=Path, required=True)
    ap.add_argument("--config", type=Path, default=Path(__file__).resolve().parents[1] / "configs/default.toml")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--epochs", type=int, help="override [train] epochs")
    ap.add_argument("--report", type=Path, help="write the per-epoch history as JSON")
    args = ap.parse_args()
    cfg = tomllib.loads(args.config.read_text())
    if args.epochs is not None:
        cfg["train"]["epochs"] = args.epochs
    report = train(args.corpus, cfg, args.out, args.report)
    if int(os.environ.get("RANK", "0")) == 0:
        print(f"best val {report['best_val_mm']:.4f} mm after {report['secs_to_best']} s -> {args.out}")


if __name__ == "__main__":
    main()
