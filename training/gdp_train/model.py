"""GDPnet in PyTorch; the module tree's paths are the safetensors tensor names gdp-core loads.

Shapes: windows x [B, W, D]; style one-hot s [B, S]; latent r [B, 64]; output [B, 3N].
See DESIGN.md section 3 for how we read the paper where it is vague.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field

import torch
from torch import nn
from torch.nn import functional as F

METADATA_KEY = "gdpnet_config"


@dataclass
class GdpNetConfig:
    """Mirror of gdp_core::GdpNetConfig (same JSON)."""

    feature_dim: int
    subject_names: list[str]
    num_vertices: int
    window_frames: int = 16
    fps: float = 60.0
    feature_fps: float = 50.0
    front_end: str = "whisper-tiny.en"
    conv_filters: list[int] = field(default_factory=lambda: [32, 32, 64, 64])
    encoder_hidden: int = 128
    latent_dim: int = 64
    decoder_hidden: list[int] = field(default_factory=lambda: [128, 50])
    dense: bool = True
    attention: bool = True
    constraint: str = "none"
    batch_norm_eps: float = 1e-5
    # Animation frames after the animated one its window reads; None: the paper's centred window,
    # W/2 - 1 (gdp_core::GdpNetConfig::window_future_frames).
    window_future_frames: int | None = None
    # The subject `gdp` animates as when no style is asked for (gdp_core::GdpNetConfig::default_style;
    # chosen by gdp_train.default_style); None: subject 0, as in files written before the field.
    default_style: str | None = None

    @property
    def default_style_index(self) -> int:
        """The training subject index of `default_style` (0 when it is None)."""
        if self.default_style is None:
            return 0
        if self.default_style not in self.subject_names:
            raise ValueError(f"default_style {self.default_style!r} is not one of the subjects {self.subject_names}")
        return self.subject_names.index(self.default_style)

    @property
    def num_subjects(self) -> int:
        return len(self.subject_names)

    def conv_in_channels(self, layer: int) -> int:
        base = self.feature_dim + self.num_subjects
        if self.dense:
            return base + sum(self.conv_filters[:layer])
        return base if layer == 0 else self.conv_filters[layer - 1]

    @property
    def past_frames(self) -> int:
        """Frames before the animated one in its window: W - 1 - future."""
        future = self.window_frames // 2 - 1 if self.window_future_frames is None else self.window_future_frames
        return self.window_frames - 1 - future

    def to_json(self) -> str:
        fields = dataclasses.asdict(self)
        for optional in ("window_future_frames", "default_style"):
            if fields[optional] is None:  # as files written before the field
                del fields[optional]
        return json.dumps(fields)

    @classmethod
    def from_json(cls, text: str) -> "GdpNetConfig":
        return cls(**json.loads(text))


class Encoder(nn.Module):
    """Four stride-2 3×1 convs (dense connections of eq. 1 when cfg.dense), FC 128 tanh, FC 64."""

    def __init__(self, cfg: GdpNetConfig):
        super().__init__()
        self.dense = cfg.dense
        self.conv_layers = nn.ModuleList(
            nn.Conv1d(cfg.conv_in_channels(layer), f, kernel_size=3, stride=2, padding=1)
            for layer, f in enumerate(cfg.conv_filters)
        )
        flat = cfg.conv_filters[-1] * (cfg.window_frames // 16)
        self.fc_hidden = nn.Linear(flat + cfg.num_subjects, cfg.encoder_hidden)
        self.fc_latent = nn.Linear(cfg.encoder_hidden, cfg.latent_dim)

    def forward(self, x0: torch.Tensor, style: torch.Tensor) -> torch.Tensor:
        """x0 [B, D+S, W] (channels first), style [B, S] -> r [B, latent]."""
        levels = [x0]
        for conv in self.conv_layers:
            inp = torch.cat(levels, dim=1) if self.dense else levels[-1]
            out = F.relu(conv(inp))
            # "Down Sample" of Fig. 2: earlier maps are average-pooled 2x1 to the new length.
            levels = [F.avg_pool1d(m, 2) for m in levels] if self.dense else []
            levels.append(out)
        flat = levels[-1].flatten(1)
        hidden = torch.tanh(self.fc_hidden(torch.cat([flat, style], dim=1)))
        return self.fc_latent(hidden)


class SqueezeExcitation(nn.Module):
    """x * sigmoid(W2 relu(W1 x)), W1: C/2 x C, W2: C x C/2, no biases (eq. 2-3, standard SE order)."""

    def __init__(self, channels: int):
        super().__init__()
        self.squeeze = nn.Linear(channels, channels // 2, bias=False)
        self.excite = nn.Linear(channels // 2, channels, bias=False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x * torch.sigmoid(self.excite(F.relu(self.squeeze(x))))


class DecoderLayer(nn.Module):
    def __init__(self, in_dim: int, out_dim: int, attention: bool):
        super().__init__()
        self.fc = nn.Linear(in_dim, out_dim)
        self.gate = SqueezeExcitation(out_dim) if attention else None

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = torch.tanh(self.fc(x))
        return self.gate(x) if self.gate is not None else x


class Decoder(nn.Module):
    def __init__(self, cfg: GdpNetConfig):
        super().__init__()
        widths = [cfg.latent_dim, *cfg.decoder_hidden]
        self.layers = nn.ModuleList(DecoderLayer(a, b, cfg.attention) for a, b in zip(widths[:-1], widths[1:]))

    def forward(self, r: torch.Tensor) -> torch.Tensor:
        for layer in self.layers:
            r = layer(r)
        return r


class GdpNet(nn.Module):
    """windows [B, W, D] + style [B, S] -> displacements [B, 3N] (and the latent r [B, 64])."""

    def __init__(self, cfg: GdpNetConfig):
        super().__init__()
        self.cfg = cfg
        self.input_norm = nn.BatchNorm1d(cfg.feature_dim, eps=cfg.batch_norm_eps)
        self.encoder = Encoder(cfg)
        self.decoder = Decoder(cfg)
        # Initialised from the PCA basis of the training displacements by the trainer.
        self.output = nn.Linear(cfg.decoder_hidden[-1], 3 * cfg.num_vertices)

    def forward_with_latent(self, windows: torch.Tensor, style: torch.Tensor):
        b, w, _ = windows.shape
        x = self.input_norm(windows.transpose(1, 2))  # [B, D, W]
        x0 = torch.cat([x, style[:, :, None].expand(b, style.shape[1], w)], dim=1)
        r = self.encoder(x0, style)
        return self.output(self.decoder(r)), r

    def forward(self, windows: torch.Tensor, style: torch.Tensor) -> torch.Tensor:
        return self.forward_with_latent(windows, style)[0]


def one_style(style: int, n: int, num_subjects: int) -> torch.Tensor:
    """[n, S]: n one-hot rows of training subject `style` (every frame conditioned on one subject)."""
    return F.one_hot(torch.full((n,), style, dtype=torch.long), num_subjects).float()


def save_gdpnet(model: GdpNet, path: str) -> None:
    """Writes the weights with the config in the metadata, exactly as gdp-core loads them."""
    from safetensors.torch import save_file

    tensors = {
        k: v.detach().float().contiguous()
        for k, v in model.state_dict().items()
        if not k.endswith("num_batches_tracked")
    }
    save_file(tensors, path, metadata={METADATA_KEY: model.cfg.to_json()})


def load_gdpnet(path: str) -> GdpNet:
    from safetensors import safe_open
    from safetensors.torch import load_file

    with safe_open(path, "pt") as f:
        cfg = GdpNetConfig.from_json(f.metadata()[METADATA_KEY])
    model = GdpNet(cfg)
    model.load_state_dict(load_file(path), strict=False)
    return model.eval()
