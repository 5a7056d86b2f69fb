"""Every TTS engine's phone timing agrees with pocketsphinx forced alignment on its audio, and every
phone it emits maps to ARPAbet (the teacher accepts it)."""

import json

from gdp_train.corpus import generate, teacher
from gdp_train.corpus.alignments import read_phones_tsv
from gdp_train.corpus.timing_check import check


def test_phone_boundaries_match_forced_alignment_for_every_engine(tmp_path):
    # 8 subjects = every voice once: flite slt/rms/awb/kal16, festival us-slt-hts/kallpc16k, espeak-ng en-us/en.
    generate.generate(tmp_path, seed=3, subjects=8, per_subject=3, voice_sets=["flite", "festival", "espeak"])
    voices = {s["voice"] for s in json.loads((tmp_path / "subjects.json").read_text())["subjects"]}
    assert len(voices) == 8
    for seq in tmp_path.glob("S*/sequences/*"):
        assert all(teacher.normalise_phone(p) for p, _, _ in read_phones_tsv(seq / "phones.tsv"))
    for engine in ("flite", "festival", "espeak"):
        r = check(tmp_path, clips=12, engine=engine)
        aligned = r["clips"] - r["unaligned_clips"]
        assert aligned >= 1, f"{engine}: pocketsphinx aligned no clip"
        assert r["matched_phones"] > 0.9 * r["tts_phones"] * aligned / r["clips"] - 1, (engine, r)
        assert r["median_ms"] < 30.0, (engine, r)
