"""A distillation corpus: the teacher's animation as the targets, everything else linked."""

import numpy as np
import pytest
import torch

from gdp_train import distill
from gdp_train.data import Corpus
from gdp_train.evaluate import predict
from gdp_train.model import GdpNet, GdpNetConfig, save_gdpnet


def _teacher(path, subjects):
    torch.manual_seed(0)
    model = GdpNet(GdpNetConfig(feature_dim=384, subject_names=subjects, num_vertices=468)).eval()
    with torch.no_grad():
        model.output.bias.normal_(0.0, 1.0)  # an animation far from the rig's targets
    save_gdpnet(model, str(path))
    return model


def test_targets_are_the_teachers_and_the_rest_is_linked(smoke, tmp_path):
    teacher = _teacher(tmp_path / "teacher.safetensors", ["S00"])
    out = tmp_path / "distilled"
    n = distill.build(smoke, tmp_path / "teacher.safetensors", out, mix=1.0)
    assert n == 4  # 2 subjects x 2 clips

    source, taught = Corpus(smoke), Corpus(out)
    for split in ("train", "val"):
        for src, dst in zip(source.sequences(split), taught.sequences(split)):
            want = predict(teacher, src, src.subject).reshape(len(src.features), -1)
            assert np.abs(dst.displacements - want).max() < 1e-4
            assert np.abs(dst.displacements - src.displacements[: len(want)]).max() > 0.1
            assert (dst.features == src.features).all()
            assert (dst.folder / "phones.tsv").is_symlink()

    half = tmp_path / "half"
    distill.build(smoke, tmp_path / "teacher.safetensors", half, mix=0.5)
    for src, dst, mid in zip(source.sequences("train"), taught.sequences("train"), Corpus(half).sequences("train")):
        assert np.abs(mid.displacements - 0.5 * (src.displacements + dst.displacements)).max() < 1e-4


def test_a_teacher_of_other_subjects_is_refused(smoke, tmp_path):
    _teacher(tmp_path / "teacher.safetensors", ["S07"])
    with pytest.raises(ValueError, match="training subjects"):
        distill.build(smoke, tmp_path / "teacher.safetensors", tmp_path / "out")
    with pytest.raises(ValueError, match="mix"):
        distill.build(smoke, tmp_path / "teacher.safetensors", tmp_path / "out", mix=1.5)
