"""Phone timings for languages pocketsphinx cannot align: the phonemizer's phones per language, and
both estimates (espeak-ng's rendition warped onto the recording; Whisper base's word times with the
phones spread over them) against a clip whose true timings are known (flite's own, as it spoke it);
the per-language table's arguments."""

from pathlib import Path

import numpy as np
import pytest

from gdp_train.corpus import tts
from gdp_train.corpus.estimated_timing import bilabial_centres, compare, estimate
from gdp_train.corpus.phonemize import ipa_segment_phones, japanese_words, pinyin_phones, word_phones
from gdp_train.corpus.word_timing import RATE
from gdp_train.audio_io import read_wav_mono


def test_spanish_b_between_vowels_is_the_approximant_and_after_m_the_stop():
    words, phones = word_phones("la boca y ambos", "es")
    assert words == ["la", "boca", "y", "ambos"]
    assert phones[1][0] == "bh"  # [β]: lips approach, the teacher does not seal them
    assert phones[3][:3] == ["aa", "m", "b"]


def test_ipa_segments_map_or_say_what_is_missing():
    assert ipa_segment_phones("pf") == ["p", "f"]
    assert ipa_segment_phones("ˈaʊ") == ["aw"]
    assert ipa_segment_phones("ɔ̃") == ["ao"]
    with pytest.raises(ValueError, match="ʘ"):
        ipa_segment_phones("ʘ")


def test_pinyin_syllables():
    assert pinyin_phones("bai2") == ["b", "ay"]
    assert pinyin_phones("mao") == ["m", "aw"]
    assert pinyin_phones("yuan") == ["y", "eh", "n"]
    assert pinyin_phones("xu") == ["sh", "uw"]
    with pytest.raises(ValueError, match="final"):
        pinyin_phones("bq")
    words, phones = word_phones("这 并 不 是", "zh")
    assert words == ["这", "并", "不", "是"] and phones[1][0] == "b" and phones[2][0] == "b"


def test_japanese_kanji_get_their_readings():
    words, readings = japanese_words("日本の文化")
    assert "".join(words) == "日本の文化"
    assert readings[0] in ("ニホン", "ニッポン")
    _, phones = word_phones("文化", "ja")
    assert phones[0][0] == "b"


@pytest.mark.parametrize("method", ["synthesis", "whisper"])
def test_estimated_bilabials_sit_on_another_voices_own(tmp_path, method):
    # flite (another synthesizer) speaks it; its phone times are the truth; espeak-ng's rendition
    # (synthesis) or Whisper base's word times (whisper) estimate them.
    text = "the quick brown fox jumps over the lazy dog, then speaks to a mouse by the pond"
    wav = tmp_path / "a.wav"
    truth = tts.synthesize("flite:slt", text, wav)
    audio, rate = read_wav_mono(wav)
    assert rate == RATE
    est = estimate(audio, text, "en", method)
    assert all(a < b for _, a, b in est) and all(abs(est[k][2] - est[k + 1][1]) < 1e-9 for k in range(len(est) - 1))
    assert est[0][1] == 0.0 and abs(est[-1][2] - len(audio) / RATE) < 1e-9
    row = compare(est, truth)
    offsets = np.array(row["offsets_s"])
    print(
        f"{method}: {row['bilabials']} p/b/m, offsets {np.round(1000 * offsets)} ms, classes agree {row['class_agreement']:.0%}"
    )
    assert len(bilabial_centres(est)) == row["bilabials"] == 7
    # Measured: synthesis median 32 ms, largest 57 ms; whisper median 95 ms, largest 217 ms (its
    # words start up to 250 ms early). A phone given to the wrong word is off by 300 ms and more.
    assert np.median(offsets) <= {"synthesis": 0.05, "whisper": 0.1}[method] and offsets.max() <= 0.3


def test_methods_are_named():
    with pytest.raises(ValueError, match="method"):
        estimate(np.zeros(16000, np.float32), "a", "en", "guess")


def test_language_table_reads_named_paths():
    import argparse

    from gdp_train.language_table import named_path

    assert named_path("de=../data/ml-de") == ("de", Path("../data/ml-de"))
    for bad in ("../data/ml-de", "=x", "de="):
        with pytest.raises(argparse.ArgumentTypeError, match="NAME=PATH"):
            named_path(bad)
