"""Phone timings of a transcript in a recording by synthesis and time warping, for any language
espeak-ng speaks (the method of aeneas): espeak-ng says the transcript, which gives its phones with
exact times in the synthetic audio; dynamic time warping of the two log-mel spectrograms (each band
normalised over its utterance) maps every synthetic frame to one of the recording; the phones'
edges go through that map. espeak-ng's allophones follow their context (Spanish /b/ between vowels
is [β]), since it says the transcript whole.

How we read it: a step advances the recording by one 10 ms frame and the synthesis by 0, 1 or 2, so
the recording may be up to twice as fast as the synthesis and as slow as it likes (a pause espeak
does not make); both are trimmed to their speech first (`estimated_timing.speech_span`).

Shapes: audio [S] float32 @ 16 kHz, text -> phones [(phone, start_s, end_s)].
"""

from __future__ import annotations

import functools
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from .phonemize import drop_language_switches, ipa_segment_phones, japanese_words, transcript_words

RATE = 16000
FRAME_S = 0.01


def _init_ipa_worker() -> None:
    from . import tts

    tts.PHONEME_IPA = True


@functools.lru_cache(maxsize=1)
def _ipa_worker() -> ProcessPoolExecutor:
    """A process whose espeak-ng reports phonemes in IPA (a process-wide choice: see tts.PHONEME_IPA)."""
    import multiprocessing

    return ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"), initializer=_init_ipa_worker)


def _speak(voice: str, text: str, stretch: float):
    from . import tts

    return tts.espeak_events(voice, text, stretch)


def spoken_text(text: str, language: str) -> str:
    """What espeak-ng is given to say a transcript: its words, punctuation dropped; for Japanese
    their kana readings (it cannot read kanji)."""
    if language == "ja":
        return "".join(japanese_words(text)[1])
    return " ".join(transcript_words(text, language))


def synthesize_ipa(voice: str, text: str, stretch: float = 1.0) -> tuple[np.ndarray, list[tuple[str, float, float]]]:
    """16 kHz audio of espeak-ng voice `voice` saying `text`, and its teacher phones with their times
    (an IPA event of two phones, an affricate like [pf], is split in half; its pauses are `pau`; the
    marker of a word it reads as another language's, `(en)`, is dropped, its phones kept)."""
    audio, events, _ = _ipa_worker().submit(_speak, voice, text, stretch).result()
    phones = []
    for ipa, a, b in events:
        ipa = drop_language_switches(ipa)
        parts = ipa_segment_phones(ipa) if ipa.strip() else ["pau"]
        edges = np.linspace(a, b, len(parts) + 1)
        phones.extend((p, float(s), float(e)) for p, s, e in zip(parts, edges[:-1], edges[1:]))
    return audio, phones


def normalised_log_mel(audio_16k: np.ndarray) -> np.ndarray:
    """[F, 80] Whisper's log-mel at 100 frames a second, each band's mean and spread over the clip removed."""
    from ..whisper_mel import whisper_log_mel

    mel = whisper_log_mel(audio_16k).T[: len(audio_16k) // 160]
    return (mel - mel.mean(axis=0)) / (mel.std(axis=0) + 1e-3)


def warp(real: np.ndarray, synth: np.ndarray) -> np.ndarray:
    """[S] the recording's frame for each synthetic frame, from the cheapest path (Euclidean frame
    distances) from both firsts to both lasts with the step pattern above."""
    n, m = len(real), len(synth)
    squared = (real**2).sum(1)[:, None] + (synth**2).sum(1)[None, :] - 2 * real @ synth.T
    cost = np.sqrt(np.maximum(squared, 0.0))
    total = np.full((n, m), np.inf)
    back = np.zeros((n, m), dtype=np.int8)
    total[0, 0] = cost[0, 0]
    for i in range(1, n):
        prev = total[i - 1]
        options = np.stack([prev, np.concatenate([[np.inf], prev[:-1]]), np.concatenate([[np.inf, np.inf], prev[:-2]])])
        back[i] = options.argmin(axis=0)
        total[i] = cost[i] + options.min(axis=0)
    if not np.isfinite(total[-1, -1]):
        raise ValueError(f"the recording ({n} frames) is more than twice as fast as the synthesis ({m})")
    frame_of = np.zeros(m, dtype=np.int64)
    j = m - 1
    for i in range(n - 1, -1, -1):
        frame_of[j] = i  # walking back: a synthetic frame held over several keeps the first
        step = int(back[i, j])
        for jj in range(j - step + 1, j):
            frame_of[jj] = i  # a synthetic frame skipped by a 2-step lands with its neighbour
        j -= step
    return frame_of
