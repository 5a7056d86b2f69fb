"""The committed Whisper golden file and converted weights must match what the scripts make now."""

from pathlib import Path

import numpy as np
from safetensors.numpy import load_file

from gdp_train import whisper_convert, whisper_golden

ROOT = Path(__file__).resolve().parents[2]


def test_whisper_golden_is_fresh(tmp_path):
    fresh = load_file(str(whisper_golden.write_golden(tmp_path / "g.safetensors")))
    committed = load_file(str(whisper_golden.OUT))
    assert fresh.keys() == committed.keys()
    assert np.array_equal(fresh["mel"], committed["mel"]), "mel is stale: rerun python -m gdp_train.whisper_golden"
    # ctranslate2 may sum in a different order on another CPU: allow float noise, nothing more.
    assert np.abs(fresh["features"] - committed["features"]).max() < 1e-4, "features are stale: rerun python -m gdp_train.whisper_golden"


def test_converted_encoder_is_fresh(tmp_path):
    out = tmp_path / "enc.safetensors"
    whisper_convert.convert(whisper_convert.default_model_dir(), out)
    fresh, committed = load_file(str(out)), load_file(str(ROOT / "assets/models/whisper-tiny.en-encoder.safetensors"))
    assert fresh.keys() == committed.keys()
    for k in fresh:
        assert np.array_equal(fresh[k], committed[k]), f"{k} is stale: rerun python -m gdp_train.whisper_convert"
