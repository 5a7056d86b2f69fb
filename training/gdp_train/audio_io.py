"""Audio files for the trainer's tools: 16-bit PCM WAV in and out, other formats (FLAC, ...) in through
ffmpeg, and band-limited resampling.

Shapes: samples [S] float32 in [-1, 1] (integer arrays are taken as 16-bit PCM).
"""

from __future__ import annotations

import subprocess
import wave
from pathlib import Path

import numpy as np


def read_wav_mono(path: Path) -> tuple[np.ndarray, int]:
    """A 16-bit PCM WAV as float32 mono samples (channels averaged) and its rate."""
    with wave.open(str(path)) as w:
        if w.getsampwidth() != 2:
            raise ValueError(f"{path}: expected 16-bit PCM, got {8 * w.getsampwidth()}-bit")
        x = from_pcm16(w.readframes(w.getnframes()))
        rate, channels = w.getframerate(), w.getnchannels()
    return x.reshape(-1, channels).mean(axis=1), rate


def read_audio_mono(path: Path) -> tuple[np.ndarray, int]:
    """Any recording as float32 mono samples at its own rate: WAV read directly, anything else (the
    FLAC of real_speech_train) decoded by ffmpeg (Debian `ffmpeg`, which the viewer's --video needs too)."""
    path = Path(path)
    if path.suffix.lower() == ".wav":
        return read_wav_mono(path)
    probe = subprocess.run(
        [
            "ffprobe",
            "-v",
            "error",
            "-select_streams",
            "a:0",
            "-show_entries",
            "stream=sample_rate",
            "-of",
            "csv=p=0",
            str(path),
        ],
        capture_output=True,
        text=True,
    )
    if probe.returncode != 0 or not probe.stdout.strip().isdigit():
        raise ValueError(f"{path}: not an audio file ffmpeg can read ({probe.stderr.strip() or 'no audio stream'})")
    rate = int(probe.stdout.strip())
    pcm = subprocess.run(
        ["ffmpeg", "-v", "error", "-i", str(path), "-ac", "1", "-f", "s16le", "-acodec", "pcm_s16le", "-"],
        capture_output=True,
    )
    if pcm.returncode != 0:
        raise ValueError(f"{path}: ffmpeg could not decode it ({pcm.stderr.decode(errors='replace').strip()})")
    return from_pcm16(pcm.stdout), rate


def read_audio_16k(path: Path) -> np.ndarray:
    """Any recording as float32 mono samples at 16 kHz (resample_fft where its rate differs)."""
    x, rate = read_audio_mono(path)
    return resample_fft(x, rate, 16000)


def from_pcm16(raw) -> np.ndarray:
    """16-bit little-endian PCM (bytes or an int16 array) as float32 samples: value / 32768."""
    pcm = np.frombuffer(raw, dtype="<i2") if isinstance(raw, (bytes, bytearray, memoryview)) else np.asarray(raw)
    return pcm.astype(np.float32) / 32768.0


def pcm16(samples: np.ndarray) -> np.ndarray:
    """Float samples in [-1, 1] as 16-bit PCM ("<i2"), clipped: round(x * 32768), so that samples read
    from 16-bit PCM (`from_pcm16`) come back to the same integers."""
    scaled = np.round(np.asarray(samples, dtype=np.float64) * 32768.0)
    return np.clip(scaled, -32768, 32767).astype("<i2")


def write_wav(path: Path, audio: np.ndarray, rate: int = 16000) -> None:
    """Mono 16-bit PCM; integer samples are taken as 16-bit PCM (clipped to its range), floats as
    [-1, 1] (`pcm16`)."""
    a = np.asarray(audio)
    pcm = np.clip(a, -32768, 32767).astype("<i2") if np.issubdtype(a.dtype, np.integer) else pcm16(a)
    with wave.open(str(path), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(int(rate))
        w.writeframes(pcm.tobytes())


def resample_fft(x: np.ndarray, src_hz: int, dst_hz: int) -> np.ndarray:
    """Band-limited resampling by truncating (or zero-padding) the spectrum: exact for the clip taken
    as periodic, good enough for recognition and alignment (the network's audio goes through the
    Rust front-end's own resampler)."""
    if src_hz == dst_hz:
        return x.astype(np.float32)
    n_out = int(round(len(x) * dst_hz / src_hz))
    spectrum = np.fft.rfft(x)
    keep = min(len(spectrum), n_out // 2 + 1)
    out = np.zeros(n_out // 2 + 1, dtype=complex)
    out[:keep] = spectrum[:keep]
    return (np.fft.irfft(out, n_out) * (n_out / len(x))).astype(np.float32)
