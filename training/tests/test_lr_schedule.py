"""[train] lr_schedule: the rate each step of a run trains at."""

import pytest
import torch

from gdp_train.train import learning_rate_schedule


def rates(name: str, steps: int, lr: float = 3e-4) -> list[float]:
    opt = torch.optim.Adam([torch.nn.Parameter(torch.zeros(1))], lr=lr)
    schedule = learning_rate_schedule(opt, name, steps, lr)
    out = []
    for _ in range(steps):
        out.append(opt.param_groups[0]["lr"])
        opt.step()
        schedule.step()
    return out


def test_constant_keeps_the_configured_rate():
    assert rates("constant", 50) == [3e-4] * 50


def test_cosine_falls_from_the_rate_to_a_tenth_without_rising():
    r = rates("cosine", 100)
    assert r[0] == pytest.approx(3e-4)
    assert r[-1] == pytest.approx(3e-5, rel=0.01)
    assert r[50] == pytest.approx((3e-4 + 3e-5) / 2, rel=0.02)  # half way down at half the run
    assert all(a >= b for a, b in zip(r, r[1:]))


def test_an_unknown_schedule_is_refused_by_name():
    opt = torch.optim.Adam([torch.nn.Parameter(torch.zeros(1))], lr=1e-3)
    with pytest.raises(ValueError, match="lr_schedule = 'step'"):
        learning_rate_schedule(opt, "step", 10, 1e-3)
