"""The ablation runner: VOCA baseline (a) and GDPnet with the HSIC constraint (f) on the smoke corpus,
the exported constrained model in the Rust CLI, and both tables rendered."""

import json
import subprocess
import tomllib

import numpy as np
import pytest
from safetensors import safe_open

from gdp_train import table1
from gdp_train.features import ROOT, gdp_binary
from gdp_train.mgcn import train_mgcn


@pytest.fixture(scope="module")
def reports(smoke, tmp_path_factory):
    out = tmp_path_factory.mktemp("tables")
    mgcn = out / "mgcn.pt"
    train_mgcn(smoke, mgcn, epochs=1, frame_stride=4, batch=32)
    base = tomllib.loads((ROOT / "training/configs/default.toml").read_text())
    base["train"]["epochs"] = 2
    return out, {v: table1.run_variant(smoke, base, v, out, mgcn, "mouth") for v in ("a", "f")}


def test_variants_record_their_switches_and_train(reports):
    out, reps = reports
    for v, want in (
        ("a", '"dense": false, "attention": false, "constraint": "none"'),
        ("f", '"dense": true, "attention": true, "constraint": "hsic"'),
    ):
        with safe_open(str(out / f"{v}.safetensors"), "pt") as f:
            assert want in f.metadata()["gdpnet_config"]
        assert np.isfinite(reps[v]["best_val_mm"]) and len(reps[v]["history"]) == 2
        assert {r["split"] for r in reps[v]["rows"]} == {"val"}  # the smoke corpus has no test subject


def test_constrained_export_runs_in_the_rust_cli(reports, tmp_path):
    out, _ = reports
    clip = ROOT / "tests/data/speech/espeak_fox_16k.wav"
    anim = tmp_path / "f.npy"
    subprocess.run(
        [
            str(gdp_binary()),
            "animate",
            str(clip),
            "--model",
            str(out / "f.safetensors"),
            "--template",
            str(ROOT / "assets/face/mediapipe_face.obj"),
            "--out",
            str(anim),
        ],
        check=True,
    )
    assert np.isfinite(np.load(anim)).all()


def test_constrained_variant_without_mgcn_is_refused(smoke):
    base = tomllib.loads((ROOT / "training/configs/default.toml").read_text())
    with pytest.raises(SystemExit, match="needs a trained MGCN"):
        table1.variant_config(base, "e", None)


def test_tables_render(reports):
    _, reps = reports
    t1 = table1.table1_markdown(reps)
    assert "| (a) | no | no | none |" in t1 and "| (f) | yes | yes | hsic |" in t1
    t2 = table1.table2_markdown(reps["a"]["rows"], reps["f"]["rows"])
    assert t2.count("\n| val | S01 | none |") == 1


def test_real_speech_table_has_a_row_per_variant(reports):
    _, reps = reports
    rows = {v: [dict(r, split="real") for r in rep["rows"]] for v, rep in reps.items()}
    md = table1.real_speech_markdown(rows, "whisper-tiny.en")
    assert md.count("| whisper-tiny.en |") == 2 and "nan" not in md


@pytest.mark.parametrize("name", ["default.toml", "paper.toml"])
def test_configs_hold_every_setting_the_trainer_reads(name):
    cfg = tomllib.loads((ROOT / "training/configs" / name).read_text())
    assert {"dense", "attention", "window_frames", "constraint"} <= cfg["model"].keys()
    assert {"front_end", "feature_fps", "region"} <= cfg["data"].keys()
    assert {
        "epochs",
        "lr",
        "batch_pairs",
        "lambda_v",
        "lambda_c",
        "lambda_lip",
        "lambda_bilabial",
        "lr_schedule",
        "pca_components",
        "seed",
        "threads",
        "device",
    } <= cfg["train"].keys()
    for v in table1.VARIANTS:
        assert (
            table1.variant_config(cfg, v, ROOT / "mgcn.pt")["model"]["constraint"] == table1.VARIANTS[v]["constraint"]
        )


def test_lipsync_scores_rows_per_split_and_voice_with_the_teacher_as_ceiling(reports, smoke):
    from gdp_train.evaluate import lipsync_markdown, lipsync_scores

    out, _ = reports
    rows = lipsync_scores(out / "f.safetensors", smoke, ("val",))
    who = {r["who"]: r for r in rows if r["split"] == "val" and r["clip"] == "all"}
    assert set(who) == {"model", "teacher"} and rows[0]["source"] == "flite"
    assert who["teacher"]["bilabials"] > 0 and who["teacher"]["closure_rate"] == 1.0  # the sealing teacher
    assert who["teacher"]["median_gap_mm"] < 0.3 and who["teacher"]["openness_correlation"] > 0.5
    assert 0.0 <= who["model"]["closure_rate"] <= 1.0 and np.isfinite(who["model"]["open_vowel_gap_mm"])
    assert "| val | flite | all |" in lipsync_markdown(rows)


def test_lipsync_scores_of_several_styles_equal_each_style_scored_alone(smoke):
    """gdp_train.default_style scores every style in one pass over the corpus (the shipped model: the
    smoke models have one training subject)."""
    from gdp_train.evaluate import lipsync_scores

    shipped = ROOT / "assets/models/gdpnet-default.safetensors"
    both = lipsync_scores(shipped, smoke, ("val",), styles=[0, 5])
    assert {r["style"] for r in both} == {0, 5, None}
    for k in (0, 5):
        alone = lipsync_scores(shipped, smoke, ("val",), styles=[k])

        def of_style(rows):
            return json.dumps(sorted((r for r in rows if r["style"] in (k, None)), key=json.dumps), sort_keys=True)

        assert of_style(both) == of_style(alone)
