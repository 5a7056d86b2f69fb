"""Lip-sync metrics (closure on p/b/m, openness correlation) and real voices in the corpus."""

import json
import shutil
from pathlib import Path

import numpy as np

from gdp_train import lipsync
from gdp_train.corpus import teacher, tts
from gdp_train.corpus.real_voices import add_real_voices, summary
from gdp_train.corpus.rig import load_mediapipe
from gdp_train.audio_io import read_wav_mono, resample_fft, write_wav
from gdp_train.corpus.transcribe import transcribe

ROOT = Path(__file__).resolve().parents[2]
FOX = ROOT / "tests/data/speech/espeak_fox_16k.wav"
FPS = 60.0

PHONES = [
    ("pau", 0.0, 0.3),
    ("m", 0.3, 0.4),
    ("aa", 0.4, 0.6),
    ("p", 0.6, 0.7),
    ("ae", 0.7, 0.9),
    ("b", 0.9, 1.0),
    ("eh", 1.0, 1.2),
    ("t", 1.2, 1.3),
    ("pau", 1.3, 1.7),
]


def gap_curve(closed_at: set[str], open_mm: float = 8.0) -> np.ndarray:
    """A gap that is `open_mm` on open vowels, 0.1 mm at the bilabials in `closed_at`, 3 mm elsewhere."""
    gap = np.full(int(1.7 * FPS), 3.0)
    for p, s, e in PHONES:
        span = slice(int(s * FPS), int(e * FPS))
        gap[span] = open_mm if p in lipsync.OPEN_VOWELS else 0.1 if p in closed_at or p == "pau" else 3.0
    return gap


def test_closure_counts_only_bilabials_that_close():
    all_closed = lipsync.score(gap_curve({"m", "p", "b"}), PHONES, FPS)
    assert (all_closed.bilabials, all_closed.closed) == (3, 3)
    assert all_closed.median_gap_mm < 0.2
    # 25 % of the 8 mm open-vowel median is 2 mm: a 3 mm "closure" is not one.
    one_open = lipsync.score(gap_curve({"m", "b"}), PHONES, FPS)
    assert one_open.closed == 2 and abs(one_open.closure_rate - 2 / 3) < 1e-9
    # Pooled over clips.
    pooled = all_closed + one_open
    assert (pooled.bilabials, pooled.closed) == (6, 5) and len(pooled.correlations) == 2


def test_a_clip_without_open_vowels_leaves_its_bilabials_unjudged():
    # "him, me": no open vowel, so no opening to measure closure against; the lips meet on the m's,
    # which must not count as open p/b/m (nor as closed ones).
    phones = [("pau", 0.0, 0.3), ("hh", 0.3, 0.4), ("ih", 0.4, 0.5), ("m", 0.5, 0.6), ("m", 0.6, 0.7), ("iy", 0.7, 0.9)]
    gap = np.full(int(0.9 * FPS), 3.0)
    gap[int(0.5 * FPS) : int(0.7 * FPS)] = 0.1
    alone = lipsync.score(gap, phones, FPS)
    assert (alone.bilabials, alone.closed) == (0, 0) and np.isnan(alone.closure_rate)
    assert alone.bilabial_gaps_mm == [0.1, 0.1]  # their gaps still tell how far the lips are apart
    pooled = alone + lipsync.score(gap_curve({"m", "p", "b"}), PHONES, FPS)
    assert (pooled.bilabials, pooled.closed) == (3, 3) and pooled.closure_rate == 1.0


def test_each_bilabial_is_judged_with_its_context_and_a_wider_span_finds_a_late_closure():
    # The p (0.6-0.7 s, frames 36-41) stays 3 mm open over its span ±1 frame (35-42); the lips meet
    # at frame 44.
    gap = gap_curve({"m", "b"})
    late = int(0.7 * FPS) + 2
    gap[late] = 0.1
    judged = lipsync.bilabials(gap, PHONES, FPS)
    assert [(b.before, b.phone, b.after, b.closed) for b in judged] == [
        ("pau", "m", "aa", True),
        ("aa", "p", "ae", False),
        ("ae", "b", "eh", True),
    ]
    assert judged[1].threshold_mm == 2.0 and judged[1].gap_mm == 3.0
    assert lipsync.score(gap, PHONES, FPS).closed == 2  # the score is the ±1-frame judgement
    assert not lipsync.bilabials(gap, PHONES, FPS, extra_frames=1)[1].closed
    assert lipsync.bilabials(gap, PHONES, FPS, extra_frames=2)[1].closed

    from dataclasses import asdict

    from gdp_train.closure_misses import report

    wide = lipsync.bilabials(gap, PHONES, FPS, extra_frames=7)
    rows = [
        {
            "clip": "000",
            "text": "ma pa ba",
            **asdict(b),
            "closed": b.closed,
            "closed_within": {"1": b.closed, "3": w.closed, "5": w.closed, "8": w.closed},
        }
        for b, w in zip(judged, wide)
    ]
    text = report(rows)
    assert "| the phone ±1 frames | 2/3 (66.7%) |" in text and "| the phone ±8 frames | 3/3 (100.0%) |" in text
    assert "| 000 | 0.60 s | aa [p] ae | 100 ms | 3.00 / 2.00 mm | yes | ma pa ba |" in text
    assert text.count("| 000 |") == 1  # only the miss is listed


def test_openness_correlation_rewards_following_the_vowels():
    follows = lipsync.score(gap_curve({"m", "p", "b"}), PHONES, FPS).openness_correlation
    flat = lipsync.score(
        np.full(int(1.7 * FPS), 4.0) + np.random.default_rng(0).normal(0, 0.01, int(1.7 * FPS)), PHONES, FPS
    )
    assert follows > 0.8 and abs(flat.openness_correlation) < 0.3
    assert flat.closure_rate == 0.0  # a half-open mouth never closes


def test_rest_gap_reads_the_middle_of_long_pauses_only():
    # PHONES has pauses of 0.3 s (start) and 0.4 s (end); the mouth hangs 2 mm open in the last one.
    gap = gap_curve({"m", "p", "b"})
    gap[int(1.3 * FPS) :] = 2.0
    s = lipsync.score(gap, PHONES, FPS)
    assert s.rest_gaps_mm == [0.1, 2.0] and s.rest_gap_mm == 1.05
    # A short pause (< 0.3 s) is not a rest; adjacent silence phones join into one pause.
    short = [("pau", 0.0, 0.2), ("m", 0.2, 0.4), ("sil", 0.4, 0.6), ("pau", 0.6, 0.8)]
    assert len(lipsync.rest_gaps(np.zeros(int(0.8 * FPS)), short, FPS)) == 1


def test_target_curve_is_smoothed_over_7_frames():
    t = lipsync.openness_target(PHONES, int(1.7 * FPS), FPS)
    assert t.min() >= 0 and t.max() <= 1
    edge = int(0.4 * FPS)  # m -> aa
    assert 0 < t[edge] < 1 and abs(t[edge + 4] - 1.0) < 1e-9 and abs(t[edge - 4]) < 1e-9


def test_the_sealing_teacher_closes_every_bilabial_by_the_metric():
    rig = load_mediapipe()
    n = teacher.frame_count(PHONES[-1][2])
    verts = rig.weights_to_vertices(teacher.weights(PHONES, n, rig.shape_names, closure=rig.closure_coefficients()))
    s = lipsync.score(lipsync.centre_gap_mm(verts, *rig.centre_pair), PHONES, FPS)
    assert s.closure_rate == 1.0 and s.median_gap_mm < 0.3 and s.openness_correlation > 0.6


def test_whisper_transcribes_a_clip():
    x, rate = read_wav_mono(FOX)
    text = transcribe(resample_fft(x, rate, 16000)).lower()
    assert "quick brown fox" in text and "lazy dog" in text, text


def test_real_recordings_join_the_corpus_in_training_styles(smoke, tmp_path):
    corpus = tmp_path / "corpus"
    shutil.copytree(smoke, corpus)
    data = tmp_path / "recordings"
    data.mkdir()
    # A recording (here flite's, which pocketsphinx aligns) at another rate than 16 kHz, as real
    # recordings are; the Rust front-end resamples it, pocketsphinx gets a 16 kHz copy.
    text = "The quick brown fox jumps over the lazy dog, then speaks to a mouse."
    tts.synthesize("flite:slt", text, tmp_path / "fox16k.wav")
    x16, _ = read_wav_mono(tmp_path / "fox16k.wav")
    x, rate = resample_fft(x16, 16000, 22050), 22050
    write_wav(data / "fox.wav", x, rate)
    (data / "fox.lab").write_text(text)
    meta = add_real_voices(corpus, data, styles_per_clip=1, val_clips=0, dataset="test")
    seq = corpus / "S00" / "sequences" / "real_fox"
    assert (seq / "source.txt").read_text().strip() == "real:test"
    phones = [line.split("\t")[0] for line in (seq / "phones.tsv").read_text().splitlines()[1:]]
    assert {"m", "b"} <= set(phones), phones  # "jumps", "mouse"
    verts = np.load(seq / "verts.npy")
    assert verts.shape[1:] == (468, 3) and abs(len(verts) / FPS - len(x) / rate) < 0.1
    assert meta["real_voices"]["test"]["clips"][0]["subjects"] == ["S00"]
    rows = {(r["split"], r["source"]): r for r in summary(corpus)}
    assert rows[("train", "real:test")]["sequences"] == 1
    assert json.loads((corpus / "subjects.json").read_text())["real_voices"]["test"]["seconds"] > 4
