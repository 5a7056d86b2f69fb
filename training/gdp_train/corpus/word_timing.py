"""Word timings of a known transcript in any of Whisper's languages: the multilingual Whisper base
(`whisper_models`) aligns the transcript's tokens to the audio with its cross-attention alignment
heads (CTranslate2 `Whisper.align`: dynamic time warping over the heads' attention, 20 ms steps), and
each word spans from the step its first token is reached to the step the next word's is.

How we read it: this is faster-whisper's `word_timestamps` route with the transcript given instead
of decoded; a word is the run of tokens from one that starts with a space to the next such token.
Clips are 30 s at most (one Whisper window).

Shapes: audio [S] float32 @ 16 kHz, words: list[str] -> list[(word, start_s, end_s)].
"""

from __future__ import annotations

import functools

import numpy as np

from .transcribe import RATE, window_mel

SECONDS_PER_STEP = 0.02  # one encoder output frame (two mel hops of 10 ms)


@functools.lru_cache(maxsize=1)
def _aligner(threads: int):
    import ctranslate2
    from tokenizers import Tokenizer

    from ..whisper_models import model_dir

    path = model_dir("whisper-base")
    model = ctranslate2.models.Whisper(str(path), device="cpu", compute_type="float32", intra_threads=threads)
    return model, Tokenizer.from_file(str(path / "tokenizer.json"))


def _special(tokenizer, token: str) -> int:
    ident = tokenizer.token_to_id(token)
    if ident is None:
        raise ValueError(f"Whisper's tokenizer has no token {token}")
    return ident


def word_times(
    audio_16k: np.ndarray, words: list[str], language: str, threads: int = 2
) -> list[tuple[str, float, float]]:
    """(word, start, end) in seconds for each of `words` (in order, as spoken) in the audio;
    `language` is Whisper's code (en, de, fr, es, pt, ja, zh)."""
    import ctranslate2

    if not words:
        raise ValueError("no words to align")
    model, tokenizer = _aligner(threads)
    tokens = [tokenizer.encode(" " + w, add_special_tokens=False).ids for w in words]
    if any(not t for t in tokens):
        raise ValueError(f"a word has no Whisper tokens: {[w for w, t in zip(words, tokens) if not t]}")
    mel = window_mel(audio_16k)
    content_frames = min(3000, len(audio_16k) // 160)
    start = [
        _special(tokenizer, "<|startoftranscript|>"),
        _special(tokenizer, f"<|{language}|>"),
        _special(tokenizer, "<|transcribe|>"),
        _special(tokenizer, "<|notimestamps|>"),
    ]
    text = [t for w in tokens for t in w] + [_special(tokenizer, "<|endoftext|>")]
    result = model.align(
        ctranslate2.StorageView.from_array(np.ascontiguousarray(mel[None])),
        start,
        [text],
        [content_frames],
        median_filter_width=7,
    )[0]
    pairs = np.array(result.alignments)
    text_index, time_index = pairs[:, 0], pairs[:, 1]
    # The DTW path's first step on each text token: when the model reaches that token.
    jumps = np.concatenate([[True], np.diff(text_index) > 0])
    jump_times = time_index[jumps] * SECONDS_PER_STEP
    if len(jump_times) < len(text):
        raise ValueError(f"the alignment reached {len(jump_times)} of {len(text)} tokens")
    bounds = np.concatenate([[0], np.cumsum([len(t) for t in tokens])])
    clip_end = len(audio_16k) / RATE
    return [
        (w, float(jump_times[a]), float(min(jump_times[b], clip_end)))
        for w, a, b in zip(words, bounds[:-1], bounds[1:])
    ]
