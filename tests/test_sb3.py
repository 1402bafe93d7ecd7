"""stable-baselines3 on turbo: the single env as Gymnasium makes it, and `TurbineSB3VecEnv`, SB3's
`VecEnv` over the native batch, which must keep SB3's semantics exactly."""

from __future__ import annotations

import doctest
import subprocess
import sys
from collections.abc import Iterator
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
import turbo  # noqa: F401  (registers the environments)
import turbo.envs.sb3
from stable_baselines3 import PPO, SAC, TD3
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import VecCheckNan, VecMonitor
from turbo.envs import ENV_ID, TurbineSB3VecEnv, make_sb3_vec_env
from turbo.errors import ConfigError, InputError, NonFiniteError, OutOfRangeError, ShapeError, TurboError

N = 4
#: A trip speed low enough that random actions with torque pushed down trip sub-envs at
#: different steps, so that episodes end out of step (some sub-envs reset, others go on).
TRIPPING = {"case": "A", "episode_steps": 100, "trip_speed_rad_s": 1.3}
#: No trip: every episode ends on the time limit, all sub-envs on the same step.
IN_STEP = {"case": "A", "episode_steps": 100, "trip": False}


@pytest.fixture(autouse=True)
def one_torch_thread() -> Iterator[None]:
    """Small nets on 2 shared cores: torch's second thread only spins (10x slower)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def test_sb3_td3_trains_and_predicts() -> None:
    env = gym.make(ENV_ID, case="A", episode_steps=100)
    model = TD3("MlpPolicy", env, learning_starts=100, batch_size=64, seed=0, device="cpu", verbose=0)
    model.learn(total_timesteps=300)  # three episodes: autoreset and time-limit handling included
    assert model.num_timesteps == 300
    obs, _ = env.reset(seed=1)
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (2,) and env.action_space.contains(action.astype(np.float32))
    batch, _ = model.predict(np.stack([obs, obs]), deterministic=True)
    assert batch.shape == (2, 2)
    env.close()


# ----------------------------------------------------------------------------- the adapter


class Reference:
    """SB3's VecEnv semantics written out over N `gym.make` single envs (as DummyVecEnv does)."""

    def __init__(self, n: int, **kwargs: Any) -> None:
        self.envs = [gym.make(ENV_ID, **kwargs) for _ in range(n)]

    def reset(self, seed: int | None) -> np.ndarray:
        seeds = [None if seed is None else seed + i for i in range(len(self.envs))]
        return np.stack([env.reset(seed=s)[0] for env, s in zip(self.envs, seeds)])

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        out = []
        for env, a in zip(self.envs, actions):
            obs, reward, terminated, truncated, info = env.step(a)
            info["TimeLimit.truncated"] = truncated and not terminated
            if terminated or truncated:
                info["terminal_observation"] = obs
                obs, _ = env.reset()  # same step, no seed: the seed's sequence goes on
            out.append((obs, np.float32(reward), terminated or truncated, info))
        obs, rewards, dones, infos = zip(*out)
        return np.stack(obs), np.array(rewards), np.array(dones), list(infos)


def random_actions(rng: np.random.Generator, k: int) -> np.ndarray:
    """Random actions whose torque rate leans down half the time (the rotor speeds up)."""
    a = rng.uniform(-1.0, 1.0, (N, 2))
    if k % 40 < 20:
        a[:, 1] = np.clip(a[:, 1] - 0.6, -1.0, 1.0)
    return a.astype(np.float32)


@pytest.mark.parametrize(
    "kwargs",
    [TRIPPING, IN_STEP, {**TRIPPING, "action": "pi_residual", "action_repeat": 2}],
    ids=["trips-out-of-step", "time-limits-in-step", "pi-residual-repeat-2"],
)
def test_vec_env_equals_single_envs_bit_for_bit(kwargs: dict[str, Any]) -> None:
    """Same seeds, same actions: observations (after a done, the next episode's first),
    rewards, dones and infos equal the single envs', float32 bit for bit, across seeded and
    unseeded resets. Keywords reach EnvSpec untouched (the action form and repeat too)."""
    venv, ref = TurbineSB3VecEnv(N, **kwargs), Reference(N, **kwargs)
    rng = np.random.default_rng(0)
    partial_dones = full_dones = 0
    for seed, steps in [(7, 300), (None, 150), (100, 150)]:
        if seed is not None:
            assert venv.seed(seed) == [seed + i for i in range(N)]
        obs = venv.reset()
        assert obs.dtype == np.float32 and np.array_equal(obs, ref.reset(seed))
        for k in range(steps):
            a = random_actions(rng, k)
            obs, rewards, dones, infos = venv.step(a)
            r_obs, r_rewards, r_dones, r_infos = ref.step(a)
            assert obs.dtype == np.float32 and rewards.dtype == np.float32 and dones.dtype == np.bool_
            assert np.array_equal(obs, r_obs) and np.array_equal(rewards, r_rewards)
            assert np.array_equal(dones, r_dones)
            for info, r_info, done in zip(infos, r_infos, dones):
                assert ("terminal_observation" in info) == done
                if done:
                    last, r_last = info.pop("terminal_observation"), r_info.pop("terminal_observation")
                    assert last.dtype == np.float32 and np.array_equal(last, r_last)
                assert info == r_info  # the channels and TimeLimit.truncated
            partial_dones += int(0 < dones.sum() < N)
            full_dones += int(dones.all())
    if kwargs is TRIPPING:
        assert partial_dones > 0
    elif kwargs is IN_STEP:
        assert partial_dones == 0 and full_dones == 5


def test_terminated_and_truncated_flags() -> None:
    """A trip is a done without TimeLimit.truncated; the time limit is one with it."""
    venv = TurbineSB3VecEnv(N, **TRIPPING)
    venv.seed(0)
    venv.reset()
    push = np.tile(np.array([0.0, -1.0], dtype=np.float32), (N, 1))  # no torque: over-speed
    seen = set()
    for _ in range(250):
        _, _, dones, infos = venv.step(push)
        for done, info in zip(dones, infos):
            assert isinstance(info["TimeLimit.truncated"], bool)
            if done:
                seen.add(info["TimeLimit.truncated"])
                assert info["TimeLimit.truncated"] == (info["overspeed"] == 0.0)
            else:
                assert not info["TimeLimit.truncated"]
    assert seen == {True, False}


def test_bad_input_raises_typed_errors() -> None:
    venv = TurbineSB3VecEnv(N, case="A", episode_steps=100)
    venv.reset()
    with pytest.raises(ShapeError, match=r"\(4, 2\)"):
        venv.step(np.zeros((N, 3), dtype=np.float32))
    with pytest.raises(ShapeError):
        venv.step(np.zeros(2 * N, dtype=np.float32))
    a = np.zeros((N, 2), dtype=np.float32)
    a[2, 1] = np.nan
    with pytest.raises(NonFiniteError, match=r"actions\[2, 1\] = nan \(sub-env 2\)"):
        venv.step(a)
    a[2, 1] = np.inf
    with pytest.raises(NonFiniteError, match="sub-env 2"):
        venv.step(a)
    with pytest.raises(InputError):
        venv.step_async(np.array([["a", "b"]] * N))
    with pytest.raises(TurboError, match="step_async"):
        venv.step_wait()
    with pytest.raises(OutOfRangeError):
        venv.seed(-1)
        venv.reset()
    with pytest.raises(OutOfRangeError):
        TurbineSB3VecEnv(0)
    with pytest.raises(ConfigError, match="not_a_keyword"):
        TurbineSB3VecEnv(N, not_a_keyword=1.0)
    venv.close()
    with pytest.raises(TurboError, match="closed"):
        venv.reset()


def test_sub_env_access() -> None:
    venv = TurbineSB3VecEnv(N, case="A", episode_steps=100)
    assert venv.get_attr("render_mode") == [None] * N and venv.render_mode is None
    assert venv.get_attr("index", [1, 3]) == [1, 3]
    assert venv.get_attr("spec_plant", 0)[0].episode_steps == 100
    assert venv.get_attr("observation_space")[0] == venv.observation_space
    assert not venv.has_attr("no_such_attribute")
    venv.set_attr("tag", "x", indices=[0, 2])
    assert venv.get_attr("tag", [0, 2]) == ["x", "x"] and not venv.has_attr("tag")
    with pytest.raises(ConfigError, match="spec_plant"):
        venv.set_attr("spec_plant", None)
    with pytest.raises(AttributeError):
        venv.env_method("render")
    assert venv.env_is_wrapped(Monitor) == [False] * N
    assert list(venv.get_images()) == [None] * N
    checked = VecCheckNan(VecMonitor(venv), raise_exception=True)  # no warning: not Monitor-wrapped
    checked.reset()
    rng = np.random.default_rng(1)
    for _ in range(120):
        checked.step(rng.uniform(-1.0, 1.0, (N, 2)).astype(np.float32))


def test_sb3_is_imported_lazily() -> None:
    code = (
        "import sys, turbo, turbo.envs; assert 'stable_baselines3' not in sys.modules; "
        "from turbo.envs import TurbineSB3VecEnv; assert 'stable_baselines3' in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_module_doctest() -> None:
    assert doctest.testmod(turbo.envs.sb3, optionflags=doctest.ELLIPSIS).failed == 0


# ----------------------------------------------------------------------------- training


@pytest.mark.parametrize("algo", ["PPO", "SAC", "TD3"])
def test_sb3_trains_on_native_sub_envs(algo: str) -> None:
    """PPO, SAC and TD3 learn on N native sub-envs (the default trip included), no warnings."""
    venv = make_sb3_vec_env(N, seed=0, case="A", episode_steps=100)
    if algo == "PPO":
        model: PPO | SAC | TD3 = PPO(
            "MlpPolicy",
            venv,
            n_steps=128,
            batch_size=128,
            n_epochs=2,
            policy_kwargs={"net_arch": [16, 16]},
            seed=0,
            device="cpu",
        )
        steps = 2048
    else:
        cls = SAC if algo == "SAC" else TD3
        model = cls(
            "MlpPolicy",
            venv,
            learning_starts=200,
            batch_size=64,
            policy_kwargs={"net_arch": [16, 16]},
            seed=0,
            device="cpu",
        )
        steps = 2000
    model.learn(total_timesteps=steps)
    assert model.num_timesteps == steps
    episodes = list(model.ep_info_buffer)  # from the VecMonitor
    assert len(episodes) >= N and all(np.isfinite(e["r"]) and 1 <= e["l"] <= 100 for e in episodes)
    obs = venv.reset()
    actions, _ = model.predict(obs, deterministic=True)
    assert actions.shape == (N, 2)
    venv.close()
