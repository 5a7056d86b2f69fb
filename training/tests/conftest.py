"""Fixtures shared by the trainer's tests."""

import pytest

from gdp_train.corpus import generate


@pytest.fixture(scope="session")
def smoke(tmp_path_factory):
    """The smoke corpus: 2 subjects (S00 train, S01 val) x 2 clips of the MediaPipe rig."""
    out = tmp_path_factory.mktemp("smoke")
    generate.generate(out, seed=0, subjects=2, per_subject=2)
    return out
