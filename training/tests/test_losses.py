"""The trainer's lip terms: the inner-lip gap loss, and the same loss on the frames inside a p/b/m
(`[train] lambda_bilabial`), with the frames it is marked on."""

import tomllib

import numpy as np
import torch

from gdp_train import losses
from gdp_train.corpus.alignments import write_phones_tsv
from gdp_train.data import FrameData, Sequence, bilabial_frames
from gdp_train.features import ROOT
from gdp_train.train import train

# Two vertices: an upper and a lower lip point; the gap is upper y minus lower y.
UPPER, LOWER = torch.tensor([0]), torch.tensor([1])


def frames(gaps_mm: list[float]) -> torch.Tensor:
    """[F, 6] displacements whose inner-lip gap is each of `gaps_mm`."""
    out = torch.zeros(len(gaps_mm), 6)
    out[:, 1] = torch.tensor(gaps_mm)
    return out


def test_bilabial_gap_counts_the_marked_frames_only_over_the_whole_batch():
    pred, target = frames([3.0, 2.0, 1.0, 0.0]), frames([0.0, 0.0, 0.0, 0.0])
    assert losses.lip_gap(pred, target, UPPER, LOWER) == (9 + 4 + 1 + 0) / 4
    mask = torch.tensor([0.0, 1.0, 0.0, 0.0])
    assert losses.bilabial_gap(pred, target, UPPER, LOWER, mask) == 4 / 4
    assert losses.bilabial_gap(pred, target, UPPER, LOWER, torch.ones(4)) == losses.lip_gap(pred, target, UPPER, LOWER)
    pred.requires_grad_(True)
    losses.bilabial_gap(pred, target, UPPER, LOWER, mask).backward()
    # d(gap²)/4 by the upper lip's y and by the lower lip's, on the marked frame only.
    assert torch.count_nonzero(pred.grad.abs().sum(dim=1)) == 1
    assert pred.grad[1, 1] == 2 * 2.0 / 4 and pred.grad[1, 4] == -2 * 2.0 / 4


def test_bilabial_frames_are_those_whose_centre_is_inside_a_p_b_or_m():
    phones = [("pau", 0.0, 0.1), ("em", 0.1, 0.2), ("aa", 0.2, 0.35), ("B", 0.35, 0.4), ("t", 0.4, 0.5)]
    # 20 fps: frame centres 0.025, 0.075, ...; "em" is an m, phone names are read case-blind.
    assert np.flatnonzero(bilabial_frames(phones, 10, 20.0)).tolist() == [2, 3, 7]


def test_frame_data_marks_each_sequence_s_bilabials_and_none_without_phones(tmp_path):
    folder = tmp_path / "000"
    folder.mkdir()
    write_phones_tsv(folder / "phones.tsv", [("aa", 0.0, 0.1), ("m", 0.1, 0.2)])
    seqs = [
        Sequence("S00", 0, np.zeros((4, 3), np.float32), np.zeros((4, 6), np.float32), folder),
        Sequence("S00", 0, np.zeros((3, 3), np.float32), np.zeros((3, 6), np.float32), None),
    ]
    data = FrameData(seqs, window=2, num_subjects=1, bilabial_fps=20.0)
    assert data.bilabial.tolist() == [False, False, True, True, False, False, False]
    assert FrameData(seqs, window=2, num_subjects=1).bilabial is None  # not read unless asked for


def test_a_model_trains_with_the_bilabial_term(smoke, tmp_path):
    cfg = tomllib.loads((ROOT / "training/configs/default.toml").read_text())
    cfg["train"].update(epochs=1, lambda_bilabial=10.0)
    report = train(smoke, cfg, tmp_path / "m.safetensors")
    assert (tmp_path / "m.safetensors").exists()
    assert np.isfinite(report["history"][0]["loss"]) and np.isfinite(report["history"][0]["val_mm"])
