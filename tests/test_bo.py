"""GP-LCB Bayesian optimisation: it optimises, resumes exactly, and rejects bad settings."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

from turbo.agents.bo import BOConfig, GPLCB, minimize
from turbo.errors import ConfigError, InputError

TARGET = np.array([0.3, -0.2, 0.5, -0.6])


def quadratic(x: np.ndarray) -> float:
    return float(np.sum((x - TARGET) ** 2))


def test_finds_the_minimum_of_a_quadratic_in_40_evaluations() -> None:
    opt = minimize(quadratic, BOConfig(seed=1), n_evals=40)
    hist = opt.history()
    assert hist.height == 40 and hist["best_y"].is_sorted(descending=True)
    initial_best = hist["y"][:8].min()
    assert opt.best_y < 0.05 < initial_best
    assert np.all(np.abs(opt.best_x - TARGET) < 0.2)


def test_resume_continues_exactly(tmp_path: pathlib.Path) -> None:
    path = tmp_path / "bo.json"
    straight = minimize(quadratic, BOConfig(seed=2), n_evals=14)
    minimize(quadratic, BOConfig(seed=2), n_evals=10, state_path=path)
    resumed = minimize(quadratic, None, n_evals=14, state_path=path)
    assert np.allclose(np.array(resumed.xs), np.array(straight.xs), atol=1e-9)
    assert GPLCB.load(path).history().height == 14


def test_fitted_length_scale_also_optimises() -> None:
    opt = minimize(quadratic, BOConfig(seed=3, length_scale_bounds=(0.05, 10.0)), n_evals=30)
    assert opt.best_y < 0.1


def test_bad_settings() -> None:
    with pytest.raises(InputError, match=r"bounds\[1\] = \(1.0, -1.0\)"):
        BOConfig(bounds=((-1.0, 1.0), (1.0, -1.0)))
    with pytest.raises(InputError):
        BOConfig(n_initial=0)
    opt = GPLCB(BOConfig())
    with pytest.raises(InputError, match="4 entries"):
        opt.observe([0.0, 0.0], 1.0)
    with pytest.raises(InputError, match="non-finite"):
        opt.observe([0.0, 0.0, 0.0, float("nan")], 1.0)


def test_bad_state_file(tmp_path: pathlib.Path) -> None:
    path = tmp_path / "bad.json"
    path.write_text('{"xs": []}')
    with pytest.raises(ConfigError, match="not a saved GP-LCB state"):
        GPLCB.load(path)
