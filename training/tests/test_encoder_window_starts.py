"""bench_ct2.window_starts, the trainer's twin of gdp_core's EncoderWindow::starts: both are held to
the same table (tests/data/encoder_window_starts.json; the Rust side in features/whisper.rs)."""

import json

from gdp_train.bench_ct2 import window_starts
from gdp_train.features import ROOT


def test_window_starts_match_the_table_the_rust_encoder_window_is_held_to():
    cases = json.loads((ROOT / "tests/data/encoder_window_starts.json").read_text())["cases"]
    assert len(cases) >= 50
    wrong = [c for c in cases if window_starts(c["t_mel"], c["window_mel"], c["overlap_mel"]) != c["starts"]]
    assert not wrong, wrong[:3]
