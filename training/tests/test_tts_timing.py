"""flite's phone timing agrees with pocketsphinx forced alignment on the generated audio."""

from gdp_train.corpus import generate
from gdp_train.corpus.timing_check import check


def test_flite_phone_boundaries_match_forced_alignment(tmp_path):
    generate.generate(tmp_path, seed=3, subjects=4, per_subject=2)  # all four flite voices
    r = check(tmp_path, clips=8)
    assert r["matched_phones"] > 0.9 * r["tts_phones"], r
    assert r["median_ms"] < 30.0, r
