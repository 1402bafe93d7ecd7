"""Controllers on batches: the native policies reproduce native rollouts, and bad input fails clearly."""

from __future__ import annotations

import numpy as np
import pytest
from turbo.controllers import (
    Controller,
    LinearPolicy,
    NativePolicy,
    Rosco,
    baseline,
    seed_pi,
    setpoint_actions,
)
from turbo.errors import ConfigError, NonFiniteError, OutOfRangeError, ShapeError
from turbo.plant import BatchEnv, EnvSpec, WindSeries, rollout

STEPS = 300
SPEC = EnvSpec(case="A", episode_steps=STEPS, channels=["pitch", "torque"])


def returns_through_batch_env(policy: Controller, seed: int, n: int) -> np.ndarray:
    env = BatchEnv(SPEC, num_envs=n, seed=seed)
    obs = env.reset(seed=seed)
    policy.reset(obs)
    total = np.zeros(n)
    for _ in range(STEPS):
        obs, reward, terminated, truncated, _ = env.step(policy.act(obs))
        total += reward
    assert truncated.all() and not terminated.any()
    return total


@pytest.mark.parametrize(
    ("name", "make", "w"),
    [
        ("baseline", lambda n: baseline(SPEC, n), None),
        ("pi", lambda n: seed_pi(SPEC, n), None),
        ("linear", lambda n: LinearPolicy(SPEC, [0.5, 2.0, 0.3, 3.0], num_envs=n), [0.5, 2.0, 0.3, 3.0]),
    ],
)
def test_native_policies_reproduce_native_rollouts(name: str, make: object, w: list[float] | None) -> None:
    policy = make(2)  # type: ignore[operator]
    assert isinstance(policy, Controller)
    got = returns_through_batch_env(policy, seed=5, n=2)
    summaries, _ = rollout(SPEC, name, [5, 6], w=w)
    np.testing.assert_allclose(got, summaries["total_reward"].to_numpy(), rtol=1e-12)


def test_reset_mask_restarts_only_the_masked_sub_envs() -> None:
    env = BatchEnv(SPEC, num_envs=2, seed=0)
    obs = env.reset(seed=0)
    a, b = baseline(SPEC, 2), baseline(SPEC, 2)
    a.reset(obs)
    b.reset(obs)
    for _ in range(50):
        actions = a.act(obs)
        b.act(obs)
        obs, *_ = env.step(actions)
    a.reset(obs, mask=[False, True])
    fresh = baseline(SPEC, 2)
    fresh.reset(obs)
    got, kept, restarted = a.act(obs), b.act(obs), fresh.act(obs)
    np.testing.assert_array_equal(got[0], kept[0])
    np.testing.assert_array_equal(got[1], restarted[1])
    assert not np.array_equal(got[1], kept[1])


def test_bad_input() -> None:
    with pytest.raises(ConfigError, match="pitch and torque"):
        NativePolicy(EnvSpec(case="A"), "baseline", 1)
    with pytest.raises(ConfigError, match="controller must be"):
        NativePolicy(SPEC, "mpc", 1)
    with pytest.raises(ConfigError, match="needs w"):
        NativePolicy(SPEC, "linear", 1)
    with pytest.raises(ConfigError, match="finite"):
        LinearPolicy(SPEC, [0.0, np.nan, 0.0, 0.0])
    with pytest.raises(ShapeError, match="4 gains"):
        LinearPolicy(SPEC, [1.0, 2.0])
    p = baseline(SPEC, 2)
    with pytest.raises(ShapeError, match=r"shape \(2, 4\)"):
        p.act(np.zeros((3, 4)))
    bad = np.zeros((2, 4))
    bad[1, 0] = np.nan
    with pytest.raises(NonFiniteError, match="non-finite"):
        p.act(bad)
    with pytest.raises(ConfigError, match="setpoint_scale"):
        rollout(SPEC, "linear", [0], w=[0.0] * 4, setpoint_scale=[1.0, 0.0])


def test_native_controllers_refuse_an_env_whose_actions_are_not_rates() -> None:
    residual = EnvSpec(channels=["pitch", "torque"], episode_steps=40, action="pi_residual")
    with pytest.raises(ConfigError, match="action_repeat=1"):
        NativePolicy(residual, "pi", 2)
    with pytest.raises(OutOfRangeError, match="action_repeat = 4.*rates at every step"):
        rollout(EnvSpec(episode_steps=40, action_repeat=4), "pi", seeds=[0])


def test_setpoint_actions_reach_the_setpoints() -> None:
    spec = EnvSpec(episode_steps=50, channels=["pitch", "torque"])
    env = BatchEnv(spec, num_envs=3, seed=0)
    obs = env.reset(seed=0)
    target = obs[:, 2:4] + np.array([[0.002, -100.0], [0.0, 200.0], [-1.0, 1e6]])
    a = setpoint_actions(spec, obs, target)
    assert np.array_equal(a[2], [-1.0, 1.0])  # beyond the rate limits: full rate toward them
    nxt, *_ = env.step(a)
    assert np.allclose(nxt[:2, 2:4], target[:2], rtol=0, atol=1e-9)
    with pytest.raises(NonFiniteError, match="setpoints"):
        setpoint_actions(spec, obs, np.full((3, 2), np.nan))
    with pytest.raises(ShapeError, match="setpoints"):
        setpoint_actions(spec, obs, np.zeros((2, 2)))
    with pytest.raises(ConfigError, match="pitch and torque"):
        setpoint_actions(EnvSpec(), obs[:, :2], target)


def test_spec_surface_is_the_plants() -> None:
    """`EnvSpec.surface` is the table the plant looks up: its Cq gives the step's aero torque."""
    spec = EnvSpec(episode_steps=10, channels=["pitch", "torque"], wind=WindSeries.steady(9.0))
    surface = spec.surface
    assert surface is not None and EnvSpec(aero="bem").surface is None
    env = BatchEnv(spec, num_envs=1, seed=0)
    obs = env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros((1, 2)))
    channel = dict(zip(env.info_channels, info[0], strict=True))
    u, omega, pitch = 9.0, obs[0, 1], obs[0, 2]
    cq = surface.cq_at(np.array([omega * spec.radius_m / u]), np.array([np.degrees(pitch)]))[0]
    expected = 0.5 * spec.air_density_kg_m3 * np.pi * spec.radius_m**3 * cq * u**2
    assert abs(channel["aero_torque"] - expected) < 1e-9 * expected


def test_rosco_refuses_envs_it_cannot_drive() -> None:
    with pytest.raises(ConfigError, match="pitch and torque"):
        Rosco(EnvSpec())
    with pytest.raises(ConfigError, match="rate actions"):
        Rosco(EnvSpec(channels=["pitch", "torque"], action="pi_residual"))
