"""16-bit PCM in and out: one conversion each way (`audio_io.pcm16`, `audio_io.from_pcm16`), exact on
the round trip, clipped outside [-1, 1]; and the stream route's frame count fitting."""

import numpy as np

from gdp_train.audio_io import from_pcm16, pcm16, read_wav_mono, write_wav
from gdp_train.stream_route import frames_to


def test_every_16_bit_value_comes_back_through_float_and_a_wav(tmp_path):
    every = np.arange(-32768, 32768, dtype=np.int16)
    assert np.array_equal(pcm16(from_pcm16(every)), every)
    assert np.array_equal(from_pcm16(every.astype("<i2").tobytes()), from_pcm16(every))
    write_wav(tmp_path / "a.wav", from_pcm16(every), 16000)
    x, rate = read_wav_mono(tmp_path / "a.wav")
    assert rate == 16000 and np.array_equal(pcm16(x), every)
    write_wav(tmp_path / "b.wav", every, 16000)  # integers are taken as PCM as they are
    assert np.array_equal(pcm16(read_wav_mono(tmp_path / "b.wav")[0]), every)


def test_floats_outside_the_range_clip():
    assert pcm16(np.array([-2.0, -1.0, 0.0, 0.99999, 1.0, 3.0])).tolist() == [-32768, -32768, 0, 32767, 32767, 32767]


def test_recordings_are_cut_or_held_on_their_last_frame():
    rec = np.arange(3 * 2 * 3, dtype=np.float32).reshape(3, 2, 3)
    assert np.array_equal(frames_to(rec, 2), rec[:2])
    held = frames_to(rec, 5)
    assert held.shape == (5, 2, 3) and np.array_equal(held[3], rec[2]) and np.array_equal(held[4], rec[2])
