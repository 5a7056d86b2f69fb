"""The committed Whisper golden file and converted weights must match what the scripts make now,
up to float rounding (numpy and ctranslate2 pick CPU kernels at run time; see gdp_train.tensor_compare)."""

from pathlib import Path

from safetensors.numpy import load_file

from gdp_train import whisper_convert, whisper_golden, whisper_models
from gdp_train.tensor_compare import assert_tensors_match

ROOT = Path(__file__).resolve().parents[2]


def test_whisper_golden_is_fresh(tmp_path):
    fresh = load_file(str(whisper_golden.write_golden(tmp_path / "g.safetensors")))
    committed = load_file(str(whisper_golden.OUT))
    # Both are held to 1e-4 absolute (the Rust parity tests' bound), not float32 rounding: ctranslate2's
    # encoder sums in another order on another CPU, and the log-mel takes log10 of float32 FFT power,
    # which turns rounding in the quiet bins near the "max - 8" floor into ~3e-5 (measured between an
    # AVX2 and an AVX-512 machine). A changed formula moves the mel by 1e-2 or more.
    loose = {"rtol": 0.0, "atol": 1e-4}
    assert_tensors_match(
        fresh,
        committed,
        whisper_golden.OUT.name,
        "python -m gdp_train.whisper_golden",
        tolerances={"features": loose, "mel": loose},
    )


def test_converted_encoder_is_fresh(tmp_path):
    out = tmp_path / "enc.safetensors"
    whisper_convert.convert(whisper_models.model_dir("whisper-tiny.en"), out)
    committed = ROOT / "assets/models/whisper-tiny.en-encoder.safetensors"
    assert_tensors_match(
        load_file(str(out)), load_file(str(committed)), committed.name, "python -m gdp_train.whisper_convert"
    )
