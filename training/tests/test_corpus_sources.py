"""More training speech: the real recordings of Debian's pocketsphinx-testdata, and long clips joined
from a corpus' own sequences, frames, phones and audio still aligned."""

import shutil

import numpy as np
import pytest

from gdp_train.audio_io import read_wav_mono, write_wav
from gdp_train.corpus import join_sequences, sphinx_testdata
from gdp_train.corpus.alignments import read_phones_tsv
from gdp_train.corpus.layout import read_subjects
from gdp_train.corpus.timing_check import pocketsphinx_align


def test_sphinx_transcriptions_parse_and_bad_lines_name_the_file(tmp_path):
    good = tmp_path / "good.transcription"
    good.write_text("<s> ten of clubs  </s> (001)\n\n<s> He was NOT ill </s> (a-0880)\n")
    assert sphinx_testdata.parse_transcription(good) == {"001": "ten of clubs", "a-0880": "he was not ill"}
    bad = tmp_path / "bad.transcription"
    bad.write_text("<s> ten of clubs </s> (001)\nno id here\n")
    with pytest.raises(ValueError, match=r"bad\.transcription:2"):
        sphinx_testdata.parse_transcription(bad)
    empty = tmp_path / "empty.transcription"
    empty.write_text("<s> </s> (002)\n")
    with pytest.raises(ValueError, match="no words"):
        sphinx_testdata.parse_transcription(empty)


def test_the_package_recordings_become_clips_with_transcripts(tmp_path):
    if not sphinx_testdata.PACKAGE_DATA.is_dir():
        pytest.skip(
            f"{sphinx_testdata.PACKAGE_DATA} absent: apt install pocketsphinx-testdata (scripts/install-system-packages.sh)"
        )
    names = sphinx_testdata.export(sphinx_testdata.PACKAGE_DATA, tmp_path)
    assert len(names) == 12
    seconds = 0.0
    for name in names:
        x, rate = read_wav_mono(tmp_path / f"{name}.wav")
        assert rate == 16000 and 0.5 < len(x) / rate < 10 and np.abs(x).max() > 0.05, name
        words = (tmp_path / f"{name}.lab").read_text().split()
        assert words and all(w.isalpha() or "'" in w for w in words), name
        seconds += len(x) / rate
    assert 40 < seconds < 60


def test_missing_package_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="pocketsphinx-testdata"):
        sphinx_testdata.export(tmp_path / "nowhere", tmp_path / "out")


def test_joined_sequences_keep_frames_phones_and_audio_aligned(smoke, tmp_path):
    src = tmp_path / "src"
    shutil.copytree(smoke, src)
    meta = read_subjects(src)
    fps = float(meta["fps"])
    subject = meta["subjects"][0]["name"]
    originals = sorted((src / subject / "sequences").iterdir())
    assert len(originals) == 2
    out = tmp_path / "joined"
    joined = join_sequences.join_corpus(src, out, max_s=30.0)
    assert joined["joined"]["sequences"] == 2  # one per subject: both clips fit in 30 s
    seq = next((out / subject / "sequences").iterdir())
    pieces = [np.load(p / "weights.npy") for p in originals]
    weights = np.load(seq / "weights.npy")
    np.testing.assert_array_equal(weights, np.concatenate(pieces))
    np.testing.assert_array_equal(
        np.load(seq / "verts.npy"), np.concatenate([np.load(p / "verts.npy") for p in originals])
    )
    audio, rate = read_wav_mono(seq / "audio.wav")
    assert rate == 16000 and abs(len(audio) / rate - len(weights) / fps) < 1 / rate
    # The second piece's phones start where its frames start.
    first_end = len(pieces[0]) / fps
    second = read_phones_tsv(originals[1] / "phones.tsv")
    phones = read_phones_tsv(seq / "phones.tsv")
    shifted = [p for p in phones if p[1] >= first_end - 1e-9]
    assert [p[0] for p in shifted][: len(second)] == [p[0] for p in second][: len(shifted)]
    assert abs(shifted[0][1] - (second[0][1] + first_end)) < 1e-6
    assert phones[-1][2] <= len(weights) / fps + 1e-9
    assert (seq / "pieces.txt").read_text().split() == [f"{subject}/{p.name}" for p in originals]

    with pytest.raises(FileExistsError):
        join_sequences.join_corpus(src, out, max_s=30.0)
    with pytest.raises(ValueError, match="30 s"):
        join_sequences.join_corpus(src, tmp_path / "too-long", max_s=45.0)


def test_short_limits_keep_clips_apart():
    assert join_sequences.groups([300, 300, 300], 60.0, 12.0) == [[0, 1], [2]]
    assert join_sequences.groups([900, 100], 60.0, 12.0) == [[0], [1]]


def test_digits_in_a_transcript_are_refused_not_aligned_as_pauses(tmp_path):
    wav = tmp_path / "clip.wav"
    write_wav(wav, np.zeros(16000, dtype=np.float32), 16000)
    with pytest.raises(ValueError, match="digits"):
        pocketsphinx_align(wav, "go forward 10 meters")
