"""GP-LCB Bayesian optimisation: it optimises, resumes exactly, and rejects bad settings."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest
from turbo.agents.bo import GPLCB, BOConfig, minimize
from turbo.errors import ConfigError, InputError
from turbo.plant import EnvSpec, rollout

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


def episode_reward(spec: EnvSpec, w: np.ndarray, seeds: list[int]) -> float:
    summaries, _ = rollout(spec, "linear", seeds, w=[float(v) for v in w])
    return float(summaries["total_reward"].mean())


@pytest.mark.slow
def test_learns_a_linear_law_on_case_a_that_beats_zero_and_the_pi() -> None:
    # The seed's budget: 40 episodes on one training wind (seed 0), W in [-5, 5]^4.
    spec = EnvSpec(case="A")
    opt = minimize(
        lambda w: -episode_reward(spec, w, [0]), BOConfig(bounds=((-5.0, 5.0),) * 4, seed=0), n_evals=40
    )
    best = -opt.best_y
    zero = episode_reward(spec, np.zeros(4), [0])
    pi = float(rollout(spec, "pi", [0])[0]["total_reward"][0])
    # Measured: best -844, the seed's PI -1174, the zero law -1815.
    assert best >= pi > zero
    assert best - zero > 500.0
    # The law is not tuned to one wind: on held-out winds it still beats the zero law.
    assert (
        episode_reward(spec, opt.best_x, [100, 101]) > episode_reward(spec, np.zeros(4), [100, 101]) + 300.0
    )


def test_an_output_warp_keeps_rare_large_losses_from_flattening_the_surrogate() -> None:
    # A bowl at x = 0.3, with a cliff (a 'trip') beyond x = 0.8 that costs 50 times the bowl's range.
    def f(x: np.ndarray) -> float:
        return float(2.0 + (x[0] - 0.3) ** 2 + (50.0 if x[0] > 0.8 else 0.0))

    for warp in (None, 0.5):
        opt = minimize(
            f, BOConfig(bounds=((0.0, 1.0),), n_initial=4, noise=1e-6, warp=warp, seed=1), n_evals=15
        )
        x, mean = opt.recommend()
        # The recommendation and its predicted value are in the objective's own units (the warped
        # value of 2.0 would be asinh(4) = 2.09).
        assert 0.0 <= x[0] <= 0.8 and abs(mean - f(x)) < 0.05, (warp, x, mean)
    with pytest.raises(InputError, match="warp"):
        BOConfig(warp=0.0)


def test_recommend_keeps_only_admissible_inputs() -> None:
    opt = GPLCB(BOConfig(bounds=((-1.0, 1.0),), n_initial=3, seed=0))
    for x in (-0.9, 0.0, 0.9):
        opt.observe([x], x**2)
    best, _ = opt.recommend()
    assert best[0] == 0.0
    best, _ = opt.recommend(admissible=[True, False, True])
    assert abs(best[0]) == 0.9
    assert opt.recommend(admissible=[False, False, False])[0][0] == 0.0  # none admissible: all compete
    with pytest.raises(InputError, match="3 flags"):
        opt.recommend(admissible=[True])


@pytest.mark.parametrize("length_scale_bounds", [None, (0.05, 10.0)])
def test_the_analytic_acquisition_is_the_gps_and_its_gradient_the_finite_difference(
    length_scale_bounds: tuple[float, float] | None,
) -> None:
    from turbo.agents.bo import lcb_with_gradient

    rng = np.random.default_rng(4)
    opt = GPLCB(BOConfig(seed=4, noise=0.1, warp=10.0, length_scale_bounds=length_scale_bounds))
    for _ in range(60):
        x = rng.uniform(-1.0, 1.0, 4)
        opt.observe(x, quadratic(x) + 0.1 * rng.normal())
    gp = opt._gp()
    lcb = lcb_with_gradient(gp, 2.0)
    for u in rng.random((5, 4)):
        mu, sd = gp.predict(u[None, :], return_std=True)
        value, grad = lcb(u)
        assert value == pytest.approx(float(mu[0] - 2.0 * sd[0]), abs=1e-12)
        step = 1e-6
        fd = [(lcb(u + step * e)[0] - lcb(u - step * e)[0]) / (2 * step) for e in np.eye(4)]
        np.testing.assert_allclose(grad, fd, atol=1e-7)


def test_suggest_finds_an_acquisition_no_worse_than_a_finite_difference_search() -> None:
    """The analytic gradient reaches what the old search (L-BFGS-B on finite differences of
    `predict`, from the same starts) reached, to within the GP's noise."""
    from scipy.optimize import minimize as scipy_minimize
    from turbo.agents.bo import lcb_with_gradient

    rng = np.random.default_rng(5)
    opt = GPLCB(BOConfig(seed=5, noise=0.01))
    for _ in range(40):
        x = rng.uniform(-1.0, 1.0, 4)
        opt.observe(x, quadratic(x))
    gp = opt._gp()
    lcb = lcb_with_gradient(gp, opt.config.kappa)
    state = opt._rng.bit_generator.state
    u_new = opt._to_unit(opt.suggest())
    opt._rng.bit_generator.state = state
    starts = np.vstack(
        [
            opt._to_unit(np.array(opt.xs))[int(np.argmin(opt.ys))],
            opt._rng.random((opt.config.n_restarts - 1, 4)),
        ]
    )

    def predicted(u: np.ndarray) -> float:
        mu, sd = gp.predict(u.reshape(1, -1), return_std=True)
        return float(mu[0] - opt.config.kappa * sd[0])

    old = min(scipy_minimize(predicted, s, method="L-BFGS-B", bounds=[(0.0, 1.0)] * 4).fun for s in starts)
    assert lcb(u_new)[0] <= old + 0.01 * float(np.std(opt.ys))
