"""Fine-tunes Whisper tiny.en's encoder for a stream, so that the offline model streams as it is.

Each training example is one animation frame as `gdp_core::stream` makes it (`windows.py`): the one
encoder pass it is made from (the last `context + hop + right` feature frames of audio up to
`right` frames past the last feature its GdpNet window reads, log-mel normalised to the running
peak) and its window's rows interpolated from that pass. The loss is how far the frozen offline
model's output for that window (in a random training style) is from its output for the window
`gdp animate` builds from the offline encoder's features of the whole clip (`audio_set.py`), in
mm²; plus the same for the inner-lip pairs' vertical gaps (whether the lips meet is what a viewer
sees first, and a few vertices of 468 weigh little in the whole face's mean), and a small term on
the window's feature rows themselves (each channel scaled by its spread). The encoder starts from
Whisper's own weights. A checkpoint is kept only if, streamed, it closes as many of the validation
clips' p/b/m as the stream with Whisper's own weights does (or as the offline animation, if fewer;
`gdp_train.lipsync`); of those, the one closest to the offline animation.

Why: Whisper attends over its whole input, and frames near the end of a short window differ from
the same frames encoded with the future around them (docs/results.md, "Streaming"). The features
alone are a poor guide: halving their error moved the animation *away* from the offline one on a
real recording (0.19 -> 0.22 mm), the network being far more sensitive to some directions of the
384 channels than to others; so the loss is the animation's.

Tuning the whole encoder lost more of the real recordings' lip closures than it gained elsewhere;
the shipped encoder tunes only the last block and the final LayerNorm (docs/results.md, "Streaming"):

    python -m gdp_train.stream_encoder.train --audio ../data/stream-encoder-audio \
        --window whisper-tiny.en-stream-c1000-h60-r0 \
        --out ../assets/models/whisper-tiny.en-stream-encoder.safetensors \
        --steps 500 --lr 5e-5 --tune blocks.3,final_norm --validate-every 100 --threads 1
"""

from __future__ import annotations

import argparse
import json
import math
import random
import sys
import time
from pathlib import Path

import numpy as np
import torch

from .. import lipsync
from ..audio_io import read_wav_mono
from ..corpus.alignments import read_phones_tsv
from ..features import cache_path
from ..model import load_gdpnet, one_style
from .audio_set import OFFLINE_FRONT_END, PHONES
from .whisper_encoder import WhisperEncoder
from .windows import (
    SAMPLES_PER_FEATURE,
    GdpNetWindowing,
    StreamWindow,
    offline_windows,
    pass_mel,
    pass_peaks,
    stream_windows,
)

ROOT = Path(__file__).resolve().parents[3]
BASE_WEIGHTS = ROOT / "assets/models/whisper-tiny.en-encoder.safetensors"
OFFLINE_MODEL = ROOT / "assets/models/gdpnet-default.safetensors"


class Clip:
    """audio [N] at 16 kHz, target [T, D] offline features, phones [(arpabet, start_s, end_s)] where
    the audio set has them (validation clips)."""

    def __init__(self, wav: Path):
        audio, rate = read_wav_mono(wav)
        if rate != 16_000:
            raise ValueError(f"{wav}: {rate} Hz; the audio set is written at 16 kHz")
        self.audio = torch.from_numpy(audio.astype(np.float32))
        self.target = torch.from_numpy(np.load(cache_path(wav, OFFLINE_FRONT_END)))
        self.whole_frames = len(self.audio) // SAMPLES_PER_FEATURE
        self.peaks: dict[StreamWindow, dict[int, torch.Tensor]] = {}
        phones = wav.parent / PHONES
        self.phones = read_phones_tsv(phones) if phones.exists() else None

    def cut_stream_peaks(self, window: StreamWindow) -> dict[int, torch.Tensor]:
        """`pass_peaks` of the stream of the clip cut to whole 20 ms frames (as training streams it)."""
        if window not in self.peaks:
            self.peaks[window] = pass_peaks(self.audio[: self.whole_frames * SAMPLES_PER_FEATURE], window)
        return self.peaks[window]


def load_clips(audio_dir: Path, split: str) -> list[Clip]:
    names = (audio_dir / f"{split}.txt").read_text().split()
    if not names:
        raise SystemExit(f"{audio_dir / f'{split}.txt'}: no clips")
    return [Clip(audio_dir / n) for n in names]


class AnimationLoss:
    """The offline model (frozen) on GdpNet windows as the stream builds them vs as `gdp animate`
    builds them from the offline features."""

    def __init__(self, model_path: Path, window: StreamWindow):
        self.model = load_gdpnet(str(model_path))
        for p in self.model.parameters():
            p.requires_grad_(False)
        cfg = self.model.cfg
        self.net = GdpNetWindowing(cfg.window_frames, cfg.past_frames, cfg.fps, cfg.feature_fps)
        self.subjects = cfg.num_subjects
        self.window = window
        from ..corpus.rig import load_mediapipe

        rig = load_mediapipe()
        if len(rig.neutral) != cfg.num_vertices:
            raise SystemExit(
                f"{model_path}: {cfg.num_vertices} vertices; the lip term needs the MediaPipe face's {len(rig.neutral)}"
            )
        self.upper, self.lower = torch.from_numpy(rig.upper_lip), torch.from_numpy(rig.lower_lip)
        self.neutral, self.centre = torch.from_numpy(rig.neutral), rig.centre_pair
        # The first animation frame made from a pass with its whole context.
        far = 10 * window.frames
        self.first_whole_pass_frame = next(
            t for t in range(far) if window.pass_end(int(self.net.rows(t, far, far)[1].max()), far) >= window.frames
        )

    def sample(self, clips: list[Clip], size: int, rng: random.Random, start_prob: float):
        """A batch of frames, each with the one pass it is made from: (mel [B, T_mel, 80], lo and
        hi [B, W] into the pass's rows, frac [B, W], offline windows [B, W, D], lo and hi into the
        offline features, one-hot styles [B, S]). Mostly passes with their whole context, the
        stream's last pass among them (each clip cut to whole 20 ms frames, so that all passes are
        as long); with `start_prob` a batch of frames at one time near the start (a stream's first,
        shorter passes)."""
        win = self.window
        # A frame early enough that its pass starts at the stream's start, the same for the whole batch.
        early = rng.randrange(0, self.first_whole_pass_frame) if rng.random() < start_prob else None
        weights = [len(c.target) for c in clips]
        mels, picks, targets = [], [], []
        while len(mels) < size:
            clip = rng.choices(clips, weights)[0]
            n_feat, n_anim = self.net.counts(clip.whole_frames * SAMPLES_PER_FEATURE)
            t = early if early is not None else rng.randrange(0, n_anim)
            lo, hi, frac = self.net.rows(t, n_feat, n_anim)
            end = win.pass_end(int(hi.max()), n_feat)
            if n_feat <= win.frames or (early is None) != (end >= win.frames):
                continue  # too short a clip, or a pass of another length than the batch's
            start, mel = pass_mel(clip.audio, win, end, clip.cut_stream_peaks(win)[end])
            mels.append(mel)
            picks.append((lo - start, hi - start, frac))
            f = torch.from_numpy(frac)[:, None]
            targets.append((clip.target[lo] * (1 - f) + clip.target[hi] * f, clip.target[lo], clip.target[hi]))
        lo, hi, frac = (torch.from_numpy(np.stack(x)) for x in zip(*picks))
        want, want_lo, want_hi = (torch.stack(x) for x in zip(*targets))
        styles = torch.nn.functional.one_hot(
            torch.tensor([rng.randrange(self.subjects) for _ in mels]), self.subjects
        ).float()
        return torch.stack(mels), lo, hi, frac, want, want_lo, want_hi, styles

    def lip_gaps(self, displacements: torch.Tensor) -> torch.Tensor:
        """[B, 3N] -> [B, pairs]: how much each inner-lip pair's vertical gap opens (mm)."""
        d = displacements.reshape(len(displacements), -1, 3)[..., 1]
        return d[:, self.upper] - d[:, self.lower]

    def __call__(
        self, encoder: WhisperEncoder, batch, scale: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(mean squared vertex difference in mm², mean squared inner-lip gap difference in mm²,
        the window rows' scaled feature error)."""
        mel, lo, hi, frac, want, want_lo, want_hi, styles = batch
        rows = encoder(mel)

        def take(idx: torch.Tensor) -> torch.Tensor:
            return torch.gather(rows, 1, idx[..., None].expand(-1, -1, rows.shape[-1]))

        got_lo, got_hi = take(lo), take(hi)
        streamed = got_lo * (1 - frac[..., None]) + got_hi * frac[..., None]
        with torch.no_grad():
            target = self.model(want, styles)
        got = self.model(streamed, styles)
        anim = ((got - target) ** 2).mean()
        lips = ((self.lip_gaps(got) - self.lip_gaps(target)) ** 2).mean()
        return anim, lips, 0.5 * (scaled_mse(got_lo, want_lo, scale) + scaled_mse(got_hi, want_hi, scale))

    def animate(self, windows: torch.Tensor) -> torch.Tensor:
        """GdpNet windows [T, W, D] -> the offline model's displacements [T, N, 3] in its default
        style (what `gdp stream` shows when no style is asked for)."""
        style = one_style(self.model.cfg.default_style_index, len(windows), self.subjects)
        return self.model(windows, style).reshape(len(windows), -1, 3)

    def lip_sync(self, clips: list[Clip], displacements: list[torch.Tensor]) -> lipsync.LipSync:
        """The pooled lip sync of the clips with phones, from each clip's displacements [T, N, 3]."""
        pooled = lipsync.EMPTY
        for c, d in zip(clips, displacements):
            if c.phones is not None:
                pooled += lipsync.score(
                    lipsync.centre_gap_mm((self.neutral + d).numpy(), *self.centre), c.phones, self.net.fps
                )
        return pooled

    @torch.no_grad()
    def offline_reference(self, clips: list[Clip]) -> "OfflineReference":
        """What validation compares against, made once: each clip's animation from the offline features."""
        animations = [self.animate(offline_windows(c.target, len(c.audio), self.net)) for c in clips]
        return OfflineReference(animations, self.lip_sync(clips, animations))

    @torch.no_grad()
    def validate(self, encoder: WhisperEncoder, clips: list[Clip], offline: "OfflineReference") -> "Validation":
        """Whole validation clips streamed through `encoder`: the mean vertex distance (mm) of their
        animation from the offline one, and its lip sync."""
        encoder.eval()
        streamed = [self.animate(stream_windows(encoder, c.audio, self.window, self.net)) for c in clips]
        encoder.train()
        distances = [float((a - b).norm(dim=-1).mean()) * len(a) for a, b in zip(streamed, offline.animations)]
        return Validation(sum(distances) / sum(map(len, streamed)), self.lip_sync(clips, streamed), offline.lip_sync)


class OfflineReference:
    """The validation clips' offline animations [T, N, 3] and their pooled lip sync."""

    def __init__(self, animations: list[torch.Tensor], lip_sync: lipsync.LipSync):
        self.animations, self.lip_sync = animations, lip_sync


class Validation:
    """One validation: mean vertex distance (mm) streamed vs offline, and the lip sync of each."""

    def __init__(self, distance_mm: float, streamed: lipsync.LipSync, offline: lipsync.LipSync):
        self.distance_mm, self.streamed, self.offline = distance_mm, streamed, offline

    def __str__(self) -> str:
        s, o = self.streamed, self.offline
        return (
            f"{self.distance_mm:.4f} mm, closes {s.closed} of {s.bilabials} p/b/m (offline {o.closed}), "
            f"correlation {s.openness_correlation:.3f} (offline {o.openness_correlation:.3f})"
        )


def channel_scale(clips: list[Clip]) -> torch.Tensor:
    """[D]: 1 / each channel's standard deviation over the training targets."""
    allf = torch.cat([c.target for c in clips])
    return 1.0 / allf.std(dim=0).clamp_min(1e-3)


def scaled_mse(pred: torch.Tensor, target: torch.Tensor, scale: torch.Tensor) -> torch.Tensor:
    return (((pred - target) * scale) ** 2).mean()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument(
        "--audio", type=Path, required=True, help="an audio set (`python -m gdp_train.stream_encoder.audio_set`)"
    )
    ap.add_argument(
        "--window", type=StreamWindow.from_name, required=True, help="whisper-tiny.en-stream-c<ms>-h<ms>-r<ms>"
    )
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--base", type=Path, default=BASE_WEIGHTS)
    ap.add_argument("--model", type=Path, default=OFFLINE_MODEL, help="the offline model the stream must reproduce")
    ap.add_argument(
        "--feature-weight", type=float, default=0.1, help="the feature term's share of the loss at the start"
    )
    ap.add_argument(
        "--lip-weight",
        type=float,
        default=0.4,
        help="the inner-lip gap term's share of the loss at the start (the whole face's is the rest)",
    )
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--batch", type=int, default=24, help="frames (each with its encoder pass) per step")
    ap.add_argument("--lr", type=float, default=5e-5)
    ap.add_argument("--start-prob", type=float, default=0.25)
    ap.add_argument("--validate-every", type=int, default=250)
    ap.add_argument(
        "--tune",
        default="",
        help="comma-separated parameter-name prefixes to train, e.g. blocks.3,final_norm (default: all)",
    )
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    torch.manual_seed(a.seed)
    torch.set_num_threads(a.threads)
    rng = random.Random(a.seed)
    encoder = WhisperEncoder.load(a.base)
    train, val = load_clips(a.audio, "train"), load_clips(a.audio, "val")
    scale = channel_scale(train)
    animation = AnimationLoss(a.model, a.window)
    offline = animation.offline_reference(val)
    base = animation.validate(encoder, val, offline)
    if not base.streamed.bilabials:
        raise SystemExit(f"{a.audio}: no validation clip has {PHONES} with p/b/m; rebuild the audio set")
    must_close = min(base.streamed.closed, base.offline.closed)
    print(
        f"{len(train)} training / {len(val)} validation clips; {a.window.name}; "
        f"validation, Whisper as it is streamed: {base}; checkpoints must close {must_close}",
        flush=True,
    )
    with torch.no_grad():  # the two terms' sizes for Whisper as it is, to weigh them
        anim0, lips0, feat0 = np.mean(
            [
                [x.item() for x in animation(encoder, animation.sample(train, a.batch, rng, a.start_prob), scale)]
                for _ in range(4)
            ],
            axis=0,
        )
    face_share = 1 - a.feature_weight - a.lip_weight
    feature_weight, lip_weight = (
        a.feature_weight / face_share * anim0 / feat0,
        a.lip_weight / face_share * anim0 / lips0,
    )
    prefixes = [p for p in a.tune.split(",") if p]
    for name, p in encoder.named_parameters():
        p.requires_grad_(not prefixes or any(name.startswith(x) for x in prefixes))
    tuned = [p for p in encoder.parameters() if p.requires_grad]
    if not tuned:
        raise SystemExit(f"--tune {a.tune}: no parameter of the encoder starts so")
    opt = torch.optim.AdamW(tuned, lr=a.lr, weight_decay=0.0)
    warmup = max(1, min(100, a.steps // 10))
    sched = torch.optim.lr_scheduler.LambdaLR(
        opt,
        lambda s: min(1.0, (s + 1) / warmup) * (0.1 + 0.9 * 0.5 * (1 + math.cos(math.pi * min(s, a.steps) / a.steps))),
    )
    best, best_step, t0, running = base.distance_mm, 0, time.time(), None
    for step in range(1, a.steps + 1):
        anim, lips, feat = animation(encoder, animation.sample(train, a.batch, rng, a.start_prob), scale)
        loss = anim + lip_weight * lips + feature_weight * feat
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(tuned, 1.0)
        opt.step()
        sched.step()
        now = np.array([anim.item(), lips.item(), feat.item()])
        running = now if running is None else 0.98 * running + 0.02 * now
        if step % a.validate_every == 0 or step == a.steps:
            got = animation.validate(encoder, val, offline)
            print(
                f"step {step}: train {running[0]:.4f} mm² / lips {running[1]:.4f} mm² / features {running[2]:.4f} "
                f"(at the start {anim0:.4f} / {lips0:.4f} / {feat0:.4f}); "
                f"validation {got}, {time.time() - t0:.0f} s",
                flush=True,
            )
            err = got.distance_mm
            if err < best and got.streamed.closed >= must_close:
                best, best_step = err, step
                a.out.parent.mkdir(parents=True, exist_ok=True)
                encoder.save(
                    a.out,
                    {
                        "stream_window": a.window.name,
                        "source": "Whisper tiny.en's encoder ("
                        + encoder.source_metadata.get("source", str(a.base))
                        + "), fine-tuned by gdp_train.stream_encoder.train",
                        "license": encoder.source_metadata.get("license", ""),
                        "training": json.dumps(
                            {
                                "command": " ".join(sys.argv[1:]),
                                "step": step,
                                "validation_mm": err,
                                "base_validation_mm": base.distance_mm,
                                "validation_closed": got.streamed.closed,
                                "validation_bilabials": got.streamed.bilabials,
                            }
                        ),
                    },
                )
    if not best_step:
        raise SystemExit(
            f"no checkpoint came closer to the offline animation than Whisper as it is ({base}) "
            f"while closing {must_close} p/b/m; nothing written"
        )
    print(f"best validation {best:.4f} mm at step {best_step} (Whisper as it is {base.distance_mm:.4f} mm) -> {a.out}")


if __name__ == "__main__":
    main()
