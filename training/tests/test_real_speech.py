"""Real recordings' alignments parse into ARPAbet timelines the teacher accepts, and become targets."""

from pathlib import Path

import numpy as np
import pytest

from gdp_train.corpus import teacher
from gdp_train.corpus.alignments import ipa_to_arpabet, read_pocketsphinx_tsv, read_textgrid
from gdp_train.corpus.real_speech import build

REAL = Path(__file__).resolve().parents[3] / "shared/data/real_speech"
needs_shared = pytest.mark.skipif(not REAL.exists(), reason=f"{REAL} is absent (../shared is not beside the checkout)")


def test_ipa_and_arpabet_phones_map():
    assert [ipa_to_arpabet(p) for p in ["ɑː", "tʲ", "ɹ", "ŋ", "AA1", "spn", ""]] == [
        "aa",
        "t",
        "r",
        "ng",
        "aa",
        "pau",
        "pau",
    ]
    with pytest.raises(ValueError, match="no ARPAbet phone"):
        ipa_to_arpabet("ʘ")


def test_short_textgrid_format(tmp_path):
    grid = tmp_path / "g.TextGrid"
    grid.write_text(
        'File type = "ooTextFile"\nObject class = "TextGrid"\n\n0\n1\n<exists>\n1\n"IntervalTier"\n"phones"\n0\n1\n2\n0\n0.4\n"m"\n0.4\n1\n"ɑ"\n'
    )
    assert read_textgrid(grid) == [("m", 0.0, 0.4), ("aa", 0.4, 1.0)]


@needs_shared
def test_shared_alignments_drive_the_teacher(tmp_path):
    for phones in [
        read_textgrid(REAL / "mfa_michael.TextGrid"),
        read_textgrid(REAL / "acoustic_corpus.TextGrid"),
        read_pocketsphinx_tsv(REAL / "61-70968-0000.pocketsphinx_align.tsv"),
    ]:
        assert all(teacher.normalise_phone(p) for p, _, _ in phones)
        assert all(s <= e for _, s, e in phones)
    meta = build(REAL, tmp_path)
    clips = meta["subjects"][0]["clips"]
    assert len(clips) == 3
    verts = np.load(tmp_path / "real" / "sequences" / "000" / "verts.npy")
    assert verts.shape == (clips[0]["frames"], 468, 3)
