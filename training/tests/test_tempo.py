"""Faster speech in training (corpus.tempo): the stretch keeps the speech, its delay is measured, and
the phones follow it."""

import shutil
from pathlib import Path

import numpy as np
import pytest

from gdp_train.audio_io import read_wav_mono, write_wav
from gdp_train.corpus.alignments import read_phones_tsv
from gdp_train.corpus.tempo import add_tempo, scale_phones, stretch_audio, stretch_lag_s

ROOT = Path(__file__).resolve().parents[2]
FOX = ROOT / "tests/data/speech/espeak_fox_16k.wav"


def test_the_stretch_is_shorter_by_its_rate_and_its_delay_is_measured(tmp_path):
    stretch_audio(FOX, tmp_path / "fast.wav", 1.25)
    x, hz = read_wav_mono(FOX)
    y, fast_hz = read_wav_mono(tmp_path / "fast.wav")
    assert fast_hz == hz and abs(len(y) / hz - len(x) / hz / 1.25) < 0.03
    lag = stretch_lag_s(x, hz, y, hz, 1.25)
    assert -0.005 <= lag <= 0.02, lag  # WSOLA's own small delay
    # 20 ms of silence before the fast clip: measured as 20 ms more delay.
    late = np.concatenate([np.zeros(int(0.02 * hz), dtype=y.dtype), y])
    assert abs(stretch_lag_s(x, hz, late, hz, 1.25) - lag - 0.02) <= 0.003
    with pytest.raises(ValueError, match="does not follow"):
        stretch_lag_s(x, hz, np.random.default_rng(0).normal(0, 0.1, len(y)).astype(np.float32), hz, 1.25)
    with pytest.raises(ValueError, match="within"):
        stretch_audio(FOX, tmp_path / "too_fast.wav", 3.0)


def test_phones_are_divided_by_the_rate_moved_by_the_delay_and_start_at_zero():
    phones = [("pau", 0.0, 0.5), ("m", 0.5, 0.6), ("aa", 0.6, 1.0)]
    moved = scale_phones(phones, 1.25, 0.01)
    assert [p for p, *_ in moved] == ["pau", "m", "aa"]
    assert [t for _, *span in moved for t in span] == pytest.approx([0.0, 0.41, 0.41, 0.49, 0.49, 0.81])
    assert scale_phones(phones, 1.25, -0.01)[0][1:] == pytest.approx((0.0, 0.39))


def test_training_clips_are_said_faster_once_and_validation_clips_are_not(smoke, tmp_path):
    from gdp_train.corpus.layout import read_subjects
    from gdp_train.corpus.real_voices import add_aligned

    corpus = tmp_path / "corpus"
    shutil.copytree(smoke, corpus)
    x, hz = read_wav_mono(FOX)
    seconds = len(x) / hz
    phones = [("pau", 0.0, 0.3), ("m", 0.3, 0.4), ("aa", 0.4, seconds)]
    for name in ("fox_a", "fox_b"):
        write_wav(tmp_path / f"{name}.wav", x, hz)
    clips = [(tmp_path / "fox_a.wav", "the fox", phones, False), (tmp_path / "fox_b.wav", "the fox", phones, True)]
    add_aligned(corpus, clips, 1, "real_speech_train")
    add_tempo(corpus, "real_speech_train", 1.25)
    add_tempo(corpus, "real_speech_train", 0.9)

    fast = corpus / "S00/sequences/tempo_fox_a_x1.25"
    assert (fast / "source.txt").read_text().strip() == "tempo:real_speech_train"
    assert not list(corpus.glob("*/sequences/tempo_fox_b*"))  # S01's validation clip stays as it is
    moved = read_phones_tsv(fast / "phones.tsv")
    assert [p for p, *_ in moved] == ["pau", "m", "aa"] and moved[0][1] == 0.0
    assert abs(moved[-1][2] - seconds / 1.25) < 0.03
    assert len(np.load(fast / "weights.npy")) < len(np.load(corpus / "S00/sequences/real_fox_a/weights.npy"))
    slow = read_phones_tsv(corpus / "S00/sequences/tempo_fox_a_x0.9/phones.tsv")
    assert abs(slow[-1][2] - seconds / 0.9) < 0.03  # a second rate is a second clip, not a replacement
    voices = read_subjects(corpus)["real_voices"]
    assert voices["real_speech_train@1.25"]["clips"][0]["subjects"] == ["S00"]
    assert voices["real_speech_train@0.9"]["clips"][0]["clip"] == "fox_a_x0.9.wav"
    with pytest.raises(ValueError, match="no real voices from 'vctk'"):
        add_tempo(corpus, "vctk", 1.25)
