"""Whisper tiny.en's audio encoder in PyTorch, with the parameter names of the converted
`assets/models/whisper-tiny.en-encoder.safetensors` (what gdp-core's `WhisperEncoder` reads), so
weights load, fine-tune and save back in the same layout.

log-mel [B, T_mel, 80] -> conv1 (k3, GELU) -> conv2 (k3, stride 2, GELU) -> + sinusoidal positions
-> 4 pre-LN blocks (fused qkv, 6 heads) -> LayerNorm: [B, ceil(T_mel / 2), 384] at 50 fps.
"""

from __future__ import annotations

import json
from pathlib import Path

import torch
from torch import nn
from torch.nn import functional as F


class Block(nn.Module):
    def __init__(self, d: int, heads: int):
        super().__init__()
        self.heads = heads
        self.attn_norm = nn.LayerNorm(d)
        self.qkv = nn.Linear(d, 3 * d)
        self.attn_out = nn.Linear(d, d)
        self.ffn_norm = nn.LayerNorm(d)
        self.ffn_in = nn.Linear(d, 4 * d)
        self.ffn_out = nn.Linear(4 * d, d)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """x: [B, T, D] -> [B, T, D]"""
        b, t, d = x.shape
        q, k, v = self.qkv(self.attn_norm(x)).view(b, t, 3, self.heads, d // self.heads).permute(2, 0, 3, 1, 4)
        x = x + self.attn_out(F.scaled_dot_product_attention(q, k, v).transpose(1, 2).reshape(b, t, d))
        return x + self.ffn_out(F.gelu(self.ffn_in(self.ffn_norm(x))))


class WhisperEncoder(nn.Module):
    def __init__(self, config: dict, positions: torch.Tensor):
        super().__init__()
        d, mels = config["d_model"], config["n_mels"]
        self.config = config
        self.conv1 = nn.Conv1d(mels, d, 3, padding=1)
        self.conv2 = nn.Conv1d(d, d, 3, stride=2, padding=1)
        self.register_buffer("positions", positions)  # [n_ctx, D], fixed sinusoids
        self.blocks = nn.ModuleList(Block(d, config["n_heads"]) for _ in range(config["n_layers"]))
        self.final_norm = nn.LayerNorm(d)

    def forward(self, mel: torch.Tensor) -> torch.Tensor:
        """mel: [B, T_mel, n_mels] (normalised log-mel) -> [B, ceil(T_mel / 2), D]"""
        h = F.gelu(self.conv1(mel.transpose(1, 2)))
        x = F.gelu(self.conv2(h)).transpose(1, 2)
        x = x + self.positions[: x.shape[1]]
        for block in self.blocks:
            x = block(x)
        return self.final_norm(x)

    # The converted file's names: (ours, theirs), per layer and at the top.
    @staticmethod
    def _names(n_layers: int) -> list[tuple[str, str]]:
        names = [
            ("conv1.weight", "encoder.conv1.weight"),
            ("conv1.bias", "encoder.conv1.bias"),
            ("conv2.weight", "encoder.conv2.weight"),
            ("conv2.bias", "encoder.conv2.bias"),
            ("final_norm.weight", "encoder.layer_norm.gamma"),
            ("final_norm.bias", "encoder.layer_norm.beta"),
        ]
        for layer in range(n_layers):
            p = f"encoder.layer_{layer}"
            for ours, theirs in [("attn_norm", "self_attention.layer_norm"), ("ffn_norm", "ffn.layer_norm")]:
                names += [
                    (f"blocks.{layer}.{ours}.weight", f"{p}.{theirs}.gamma"),
                    (f"blocks.{layer}.{ours}.bias", f"{p}.{theirs}.beta"),
                ]
            for ours, theirs in [
                ("qkv", "self_attention.linear_0"),
                ("attn_out", "self_attention.linear_1"),
                ("ffn_in", "ffn.linear_0"),
                ("ffn_out", "ffn.linear_1"),
            ]:
                names += [
                    (f"blocks.{layer}.{ours}.weight", f"{p}.{theirs}.weight"),
                    (f"blocks.{layer}.{ours}.bias", f"{p}.{theirs}.bias"),
                ]
        return names

    @classmethod
    def load(cls, path: Path) -> "WhisperEncoder":
        from safetensors import safe_open

        with safe_open(str(path), "pt") as f:
            meta = f.metadata() or {}
            if "whisper_config" not in meta:
                raise ValueError(f"{path}: no `whisper_config` metadata: not a converted Whisper encoder")
            config = json.loads(meta["whisper_config"])
            tensors = {k: f.get_tensor(k).float() for k in f.keys()}
        model = cls(config, tensors["encoder.position_encodings.encodings"])
        state = {ours: tensors[theirs] for ours, theirs in cls._names(config["n_layers"])}
        state["positions"] = model.positions
        model.load_state_dict(state)
        model.source_metadata = meta
        return model

    def save(self, path: Path, metadata: dict[str, str]) -> None:
        """Writes the converted layout (f16, as the original), `whisper_config` and `metadata` beside it,
        as a new file renamed over `path`: a `gdp` process reading the old one (it maps the file and
        multiplies its f16 weights in place) keeps reading it whole."""
        from safetensors.torch import save_file

        state = self.state_dict()
        out = {
            theirs: state[ours].detach().to(torch.float16).contiguous()
            for ours, theirs in self._names(self.config["n_layers"])
        }
        out["encoder.position_encodings.encodings"] = self.positions.to(torch.float16).contiguous()
        tmp = Path(path).with_suffix(".tmp")
        save_file(out, str(tmp), metadata={"whisper_config": json.dumps(self.config), **metadata})
        tmp.replace(path)
