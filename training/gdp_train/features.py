"""Speech features for the trainer, computed by the Rust front-end (`gdp features`) so training and
inference see the same numbers, cached next to each clip as features_<front-end>[_<noise>][_window…][_<tiling>].npy [T, D] @ 50 fps."""

from __future__ import annotations

import subprocess
import tempfile
from pathlib import Path

import numpy as np

from .whisper_convert import encoder_weights

ROOT = Path(__file__).resolve().parents[2]
GDP = ROOT / "target/release/gdp"
# gdp-core's EncoderWindow tiling (windows of one length spread evenly over a long clip, issue 29),
# in the Whisper caches' names: a cache made by the earlier tiling (fixed windows, the last moved
# back to the clip's end) is not read as this one's.
WHISPER_TILING = "even"


def gdp_binary() -> Path:
    """The release `gdp` CLI, built on first use."""
    if not GDP.exists():
        subprocess.run(["cargo", "build", "--release", "-p", "gdp-cli"], cwd=ROOT, check=True)
    return GDP


def cache_path(
    audio: Path, front_end: str, noise: str = "none", encoder_window: tuple[float, float] | None = None
) -> Path:
    suffix = "" if noise == "none" else "_" + noise.replace(":", "")
    if encoder_window is not None:
        suffix += f"_window{encoder_window[0]:g}s{encoder_window[1]:g}s"
    if front_end.startswith("whisper"):
        suffix += f"_{WHISPER_TILING}"
    return audio.with_name(f"features_{front_end}{suffix}.npy")


def ensure_features(
    audios: list[Path], front_end: str, noise: str = "none", encoder_window: tuple[float, float] | None = None
) -> list[Path]:
    """Computes missing or stale caches in one `gdp features --list` call; returns every cache path.
    `noise` (gdp's --noise: none, gaussian:SNR, babble:SNR, outliers:RATE) degrades the audio first;
    `encoder_window` (seconds of window, overlap) overrides the Whisper encoder's default window, for
    measuring it (training and inference both use the default)."""
    outs = [cache_path(a, front_end, noise, encoder_window) for a in audios]
    # A cache older than its clip is stale (the clip was re-generated).
    todo = [(a, o) for a, o in zip(audios, outs) if not o.exists() or o.stat().st_mtime < a.stat().st_mtime]
    if todo:
        window = (
            []
            if encoder_window is None
            else ["--whisper-window-s", str(encoder_window[0]), "--whisper-overlap-s", str(encoder_window[1])]
        )
        weights = encoder_weights(front_end) if front_end.startswith("whisper") else None
        whisper = [] if weights is None else ["--whisper", str(weights)]
        with tempfile.TemporaryDirectory(prefix="gdp-features-") as scratch:
            listing = Path(scratch) / "todo.tsv"
            listing.write_text("".join(f"{a}\t{o}\n" for a, o in todo))
            subprocess.run(
                [
                    str(gdp_binary()),
                    "features",
                    "--front-end",
                    front_end,
                    *whisper,
                    "--noise",
                    noise,
                    *window,
                    "--list",
                    str(listing),
                ],
                check=True,
            )
    return outs


def resample(frames: np.ndarray, src_fps: float, dst_fps: float) -> np.ndarray:
    """Linear interpolation to dst_fps, exactly as gdp_core::SpeechFeatures::resample: [T, D] -> [T', D]."""
    if abs(src_fps - dst_fps) < 1e-6:
        return frames
    n_in = len(frames)
    n_out = max(1, int(round(n_in * dst_fps / src_fps)))
    pos = np.minimum(np.arange(n_out) * (src_fps / dst_fps), n_in - 1)
    lo = np.floor(pos).astype(np.int64)
    hi = np.minimum(lo + 1, n_in - 1)
    frac = (pos - lo).astype(np.float32)[:, None]
    return (frames[lo] * (1 - frac) + frames[hi] * frac).astype(np.float32)
