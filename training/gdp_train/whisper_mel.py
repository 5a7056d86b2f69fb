"""Whisper's log-mel front-end as openai-whisper's `log_mel_spectrogram` computes it (torch.stft +
librosa-style Slaney filters, written out here), the twin of gdp-core's `features::mel`: shared by
the golden files, the transcriber and the stream encoder's trainer."""

from __future__ import annotations

import numpy as np
import torch


def slaney_mel_filters(sr: int = 16000, n_fft: int = 400, n_mels: int = 80) -> np.ndarray:
    """librosa.filters.mel(sr, n_fft, n_mels) with its defaults (Slaney scale and norm), [n_mels, 1 + n_fft/2]."""
    f_sp, min_log_hz, logstep = 200.0 / 3, 1000.0, np.log(6.4) / 27.0
    min_log_mel = min_log_hz / f_sp

    def hz_to_mel(f):
        f = np.asanyarray(f, dtype=np.float64)
        return np.where(f >= min_log_hz, min_log_mel + np.log(np.maximum(f, 1e-12) / min_log_hz) / logstep, f / f_sp)

    def mel_to_hz(m):
        return np.where(m >= min_log_mel, min_log_hz * np.exp(logstep * (m - min_log_mel)), f_sp * m)

    fft_hz = np.linspace(0, sr / 2, 1 + n_fft // 2)
    mel_hz = mel_to_hz(np.linspace(hz_to_mel(0.0), hz_to_mel(sr / 2), n_mels + 2))
    fdiff = np.diff(mel_hz)
    ramps = mel_hz[:, None] - fft_hz[None, :]
    lower = -ramps[:-2] / fdiff[:-1, None]
    upper = ramps[2:] / fdiff[1:, None]
    weights = np.maximum(0, np.minimum(lower, upper))
    weights *= (2.0 / (mel_hz[2:] - mel_hz[:-2]))[:, None]
    return weights.astype(np.float32)


def whisper_log_mel(audio: np.ndarray) -> np.ndarray:
    """openai-whisper's log_mel_spectrogram without the 30 s padding: [80, floor(len / 160)]."""
    log = log10_mel(torch.from_numpy(audio))
    return normalise(log, log.max()).T.numpy()


def log10_mel(audio: torch.Tensor) -> torch.Tensor:
    """Whisper's log10 mel before normalisation, as gdp-core's `MelSpectrogram::log10_mel`:
    audio [..., N] (16 kHz) -> [..., floor(N / 160), 80]."""
    stft = torch.stft(audio, 400, 160, window=torch.hann_window(400), return_complex=True)
    power = stft[..., :-1].abs() ** 2  # [..., 201, T]
    mel = torch.from_numpy(slaney_mel_filters()) @ power
    return torch.clamp(mel, min=1e-10).log10().transpose(-1, -2)


def normalise(log: torch.Tensor, peak: float | torch.Tensor) -> torch.Tensor:
    """Whisper's normalisation of a log10 mel with peak `peak` (a number, or one per item [..., 1, 1]):
    floored at peak - 8, then (x + 4) / 4."""
    return (torch.maximum(log, torch.as_tensor(peak) - 8.0) + 4.0) / 4.0
