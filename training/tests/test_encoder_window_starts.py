"""bench_ct2.window_starts and window_length, the trainer's twins of gdp_core's EncoderWindow::starts and ::length: both are held to
the same table (tests/data/encoder_window_starts.json; the Rust side in features/whisper.rs)."""

import json

from gdp_train.bench_ct2 import window_length, window_starts
from gdp_train.features import ROOT


def test_window_starts_match_the_table_the_rust_encoder_window_is_held_to():
    cases = json.loads((ROOT / "tests/data/encoder_window_starts.json").read_text())["cases"]
    assert len(cases) >= 50
    wrong = [
        c
        for c in cases
        if window_starts(c["t_mel"], c["window_mel"], c["overlap_mel"]) != c["starts"]
        or window_length(c["t_mel"], c["window_mel"], c["overlap_mel"]) != c["length"]
    ]
    assert not wrong, wrong[:3]
