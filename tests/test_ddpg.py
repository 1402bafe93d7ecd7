"""DDPG: the seed's architecture, terminated-only bootstrap, no autoreset transitions,
determinism, checkpoints, interrupted-and-resumed training, bad input, and that it learns."""

from __future__ import annotations

import dataclasses
import doctest
import pathlib
from typing import Any

import numpy as np
import polars as pl
import pytest
import torch
import turbo  # noqa: F401  (registers the environments)
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from turbo.agents import ddpg, episode_log
from turbo.agents.ddpg import (
    EPISODE_SCHEMA,
    Actor,
    Critic,
    DDPGAgent,
    DDPGConfig,
    ObsScaling,
    OrnsteinUhlenbeckNoise,
    ReplayBuffer,
    evaluate,
    n_parameters,
    train,
)
from turbo.agents.episode_log import EpisodeLog
from turbo.errors import ConfigError, NonFiniteError, ShapeError

SHORT = dict(episode_steps=60)  # a short episode of the real env, for the plumbing tests
TINY = DDPGConfig(total_episodes=4, num_envs=2, seed=3, learning_starts=60, batch_size=32, buffer_size=10_000)


def drop_wall_time(log: pl.DataFrame) -> pl.DataFrame:
    return log.drop("wall_time_s")


def same_weights(a: torch.nn.Module, b: torch.nn.Module) -> bool:
    sa, sb = a.state_dict(), b.state_dict()
    return sa.keys() == sb.keys() and all(torch.equal(sa[k], sb[k]) for k in sa)


class ScriptedVectorEnv(VectorEnv):  # type: ignore[type-arg]
    """Two sub-envs with NEXT_STEP autoreset: sub-env 0 terminates after 3 steps, sub-env 1 is
    truncated after 5. The autoreset step gives reward 999 and observation [-1, -1]; a normal
    step t of an episode gives reward -t and observation [t, seed]."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, nan_at: int | None = None) -> None:
        self.num_envs = 2
        self.single_observation_space = spaces.Box(-1e6, 1e6, shape=(2,), dtype=np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.lengths, self.ends_by_termination = np.array([3, 5]), np.array([True, False])
        self.nan_at = nan_at
        self.t = np.zeros(2, dtype=np.int64)
        self.seeds = np.zeros(2)
        self.pending_reset = np.zeros(2, dtype=bool)

    def reset(self, *, seed: Any = None, options: Any = None) -> tuple[np.ndarray, dict[str, Any]]:
        self.t[:] = 0
        self.seeds = float(seed or 0) + np.arange(2)
        self.pending_reset[:] = False
        return np.stack([self.t.astype(float), self.seeds], axis=1).astype(np.float32), {}

    def step(self, actions: np.ndarray) -> tuple[Any, ...]:
        assert actions.shape == (2, 2) and np.all(np.abs(actions) <= 1.0)
        obs, rew = np.zeros((2, 2)), np.zeros(2)
        term, trunc = np.zeros(2, dtype=bool), np.zeros(2, dtype=bool)
        for i in range(2):
            if self.pending_reset[i]:
                self.pending_reset[i], self.t[i] = False, 0
                obs[i], rew[i] = (-1.0, -1.0), 999.0
                continue
            self.t[i] += 1
            obs[i], rew[i] = (self.t[i], self.seeds[i]), -float(self.t[i])
            end = self.t[i] == self.lengths[i]
            term[i], trunc[i] = end and self.ends_by_termination[i], end and not self.ends_by_termination[i]
            self.pending_reset[i] = end
        if self.nan_at is not None and self.t[1] == self.nan_at:
            obs[1, 1] = np.nan
        info = {"power": np.full(2, 4.0e6), "tsr": np.full(2, 7.5)}
        return obs.astype(np.float32), rew, term, trunc, info


# --- architecture ---------------------------------------------------------------------------


def test_parameter_counts_match_the_design() -> None:
    actor, critic = Actor(obs_dim=2), Critic(obs_dim=2)
    assert n_parameters(actor) == 1222
    assert n_parameters(critic) == 5537
    agent = DDPGAgent(DDPGConfig())
    assert n_parameters(agent.actor) + n_parameters(agent.critic) == 6759
    # two extra channels: the actor's first layer and its skip input grow
    assert n_parameters(Actor(obs_dim=4)) == 4 * 32 + 32 + 32 * 32 + 32 + (32 + 4) * 2 + 2
    assert n_parameters(Critic(obs_dim=4)) == 5537 + 2 * 32


def test_actor_represents_a_linear_law_exactly() -> None:
    agent = DDPGAgent(DDPGConfig(seed=1))
    w = np.array([[0.3, -1.2], [0.8, 0.5]])
    b = np.array([0.05, -0.1])
    agent.actor.set_linear_law(w, b)
    with torch.no_grad():  # the hidden layers no longer matter
        for p in agent.actor.body.parameters():
            p.add_(torch.randn_like(p))
    obs = np.array([[10.5, 1.267], [12.0, 1.35], [8.7, 1.05], [14.0, 1.5]])
    s = (obs - np.array([10.5, 1.267])) / np.array([1.5, 0.1])
    expected = np.tanh(s @ w.T + b)
    np.testing.assert_allclose(agent.act(obs), expected, rtol=0, atol=2e-6)
    with pytest.raises(ShapeError, match=r"weight \(2, 2\)"):
        agent.actor.set_linear_law(np.zeros((2, 3)))


def test_act_is_batch_in_batch_out() -> None:
    agent = DDPGAgent(DDPGConfig(final_layer_init=None))
    obs = np.array([[10.5, 1.267], [12.0, 1.35], [8.7, 1.05]])
    a64, a32 = agent.act(obs), agent.act(obs.astype(np.float32))
    assert a64.shape == (3, 2) and a64.dtype == np.float32 and np.all(np.abs(a64) <= 1.0)
    np.testing.assert_allclose(a64, a32, atol=1e-6)
    assert agent.act(obs[0]).shape == (2,)
    np.testing.assert_array_equal(agent.act(obs), agent.act(obs))  # no noise
    assert not np.allclose(agent.act(obs)[0], agent.act(obs)[1])


# --- replay buffer and collection -----------------------------------------------------------


def test_replay_buffer_bootstraps_through_truncation_not_termination() -> None:
    buf = ReplayBuffer(capacity=4, obs_dim=2, act_dim=2)
    obs = np.arange(6.0).reshape(3, 2)
    stored = buf.add(
        obs,
        np.zeros((3, 2)),
        np.array([-1.0, -2.0, 999.0]),
        obs + 1,
        terminated=np.array([False, True, False]),
        truncated=np.array([True, False, False]),
        store=np.array([True, True, False]),  # row 2 is an autoreset step
    )
    assert stored == 2 and buf.size == 2
    np.testing.assert_array_equal(buf.masks[:2], [1.0, 0.0])  # truncated -> 1, terminated -> 0
    np.testing.assert_array_equal(buf.rewards[:2], [-1.0, -2.0])
    for k in range(3):  # the ring wraps at its capacity
        no = np.array([False])
        buf.add(obs[:1], np.zeros((1, 2)), np.array([float(k)]), obs[:1], terminated=no, truncated=no)
    assert buf.size == 4 and buf.pos == 1 and buf.rewards[0] == 2.0


def test_autoreset_steps_and_idle_sub_envs_are_not_stored(capsys: pytest.CaptureFixture[str]) -> None:
    cfg = DDPGConfig(total_episodes=5, num_envs=2, learning_starts=0, batch_size=4, buffer_size=100)
    agent, log = train(cfg, envs=ScriptedVectorEnv(), progress=True)
    err = capsys.readouterr().err  # the tqdm bar, with the latest return
    assert "DDPG" in err and "5/5" in err and "ret=-6.0" in err
    # three rounds: (3 + 5) + (3 + 5) + 3 (sub-env 1 idles in the last, partial round)
    assert log["episode"].to_list() == [0, 1, 2, 3, 4]
    assert log["length"].to_list() == [3, 5, 3, 5, 3]
    assert log["terminated"].to_list() == [True, False, True, False, True]
    assert log["seed"].to_list() == [0, 1, 2, 3, 4]
    assert log["return"].to_list() == [-6.0, -15.0, -6.0, -15.0, -6.0]
    n = agent.buffer.size
    assert n == 19 == agent.global_step == log["length"].sum()
    rewards, masks, obs = agent.buffer.rewards[:n], agent.buffer.masks[:n], agent.buffer.obs[:n]
    assert not np.any(rewards == 999.0) and not np.any(agent.buffer.next_obs[:n] == -1.0)
    assert np.all(obs[:, 0] < np.where(obs[:, 1] % 2 == 0, 3, 5))  # every stored state is within its episode
    assert np.sum(masks == 0.0) == 3  # one per terminated episode, none for truncation
    assert set(np.flatnonzero(masks == 0.0)) == set(np.flatnonzero((rewards == -3.0) & (obs[:, 1] % 2 == 0)))


# --- determinism, checkpoints, resume -------------------------------------------------------


def test_same_seed_same_log_and_weights() -> None:
    threads = torch.get_num_threads()
    first = train(TINY, env_kwargs=SHORT, progress=False)
    second = train(TINY, env_kwargs=SHORT, progress=False)
    assert first.log.height == 4 and first.log["critic_loss"].null_count() < 4
    assert drop_wall_time(first.log).equals(drop_wall_time(second.log))
    assert same_weights(first.agent.actor, second.agent.actor)
    assert same_weights(first.agent.critic, second.agent.critic)
    other = train(dataclasses.replace(TINY, seed=4), env_kwargs=SHORT, progress=False)
    assert not drop_wall_time(first.log).equals(drop_wall_time(other.log))
    assert first.log.schema == EPISODE_SCHEMA
    assert first.log["mean_power"].is_between(1e6, 7e6).all()
    assert torch.get_num_threads() == threads and not torch.are_deterministic_algorithms_enabled()  # restored


def test_checkpoint_round_trip_and_architecture_mismatch(tmp_path: pathlib.Path) -> None:
    agent, _ = train(TINY, env_kwargs=SHORT, progress=False)
    path = tmp_path / "agent.pt"
    agent.save_checkpoint(path)
    obs = np.random.default_rng(0).normal([10.5, 1.27], [1.5, 0.1], size=(16, 2))
    loaded = DDPGAgent.from_checkpoint(path)
    np.testing.assert_array_equal(loaded.act(obs), agent.act(obs))
    assert loaded.episodes == 4 and loaded.buffer.size == agent.buffer.size and loaded.config == agent.config
    assert loaded.rng.bit_generator.state == agent.rng.bit_generator.state

    wide = DDPGAgent(dataclasses.replace(TINY, actor_hidden=(64, 64)))
    message = r"architecture mismatch: actor_hidden \(32, 32\) in the checkpoint, \(64, 64\) here"
    with pytest.raises(ConfigError, match=message):
        wide.load_checkpoint(path)
    extra = DDPGAgent(TINY, obs_dim=3)
    with pytest.raises(ConfigError, match="obs_dim 2 in the checkpoint, 3 here"):
        extra.load_checkpoint(path)
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(ConfigError, match="not a DDPG checkpoint"):
        DDPGAgent.from_checkpoint(bad)


class Interrupt(Exception):
    pass


def test_interrupted_training_keeps_every_episode_and_resumes(tmp_path: pathlib.Path) -> None:
    cfg = dataclasses.replace(TINY, total_episodes=6)
    straight = train(cfg, env_kwargs=SHORT, progress=False)

    def stop_after_third(row: dict[str, Any]) -> None:
        if row["episode"] == 2:
            raise Interrupt

    with pytest.raises(Interrupt):
        train(cfg, env_kwargs=SHORT, out_dir=tmp_path, callback=stop_after_third, progress=False)
    on_disk = pl.read_parquet(tmp_path / "episodes.parquet")
    assert on_disk["episode"].to_list() == [0, 1, 2]  # every completed episode, mid-round included
    assert DDPGAgent.from_checkpoint(tmp_path / "checkpoint.pt").episodes == 2  # last full round
    assert not list(tmp_path.glob("*.tmp"))

    with pytest.raises(ConfigError, match="resume=True"):
        train(cfg, env_kwargs=SHORT, out_dir=tmp_path, progress=False)
    with pytest.raises(ConfigError, match=r"gamma 0.99 in the checkpoint, 0.9 here"):
        other = dataclasses.replace(cfg, gamma=0.9)
        train(other, env_kwargs=SHORT, out_dir=tmp_path, resume=True, progress=False)

    resumed = train(cfg, env_kwargs=SHORT, out_dir=tmp_path, resume=True, progress=False)
    assert resumed.log["episode"].to_list() == list(range(6))
    assert drop_wall_time(resumed.log).equals(drop_wall_time(straight.log))  # as if never interrupted
    assert same_weights(resumed.agent.actor, straight.agent.actor)
    assert pl.read_parquet(tmp_path / "episodes.parquet").height == 6
    again = train(cfg, env_kwargs=SHORT, out_dir=tmp_path, resume=True, progress=False)  # nothing left to do
    assert again.log.height == 6


# --- bad input ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (dict(tau=-0.1), "tau"),
        (dict(tau=0.0), "tau"),
        (dict(batch_size=0), "batch_size"),
        (dict(batch_size=2.5), "batch_size"),
        (dict(gamma=1.5), "gamma"),
        (dict(total_episodes=0), "total_episodes"),
        (dict(num_envs=0), "num_envs"),
        (dict(learning_starts=-1), "learning_starts"),
        (dict(buffer_size=10, batch_size=32), "buffer_size"),
        (dict(actor_lr=0.0), "actor_lr"),
        (dict(noise="pink"), "noise"),
        (dict(noise_sigma=float("nan")), "noise_sigma"),
        (dict(actor_hidden=()), "actor_hidden"),
        (dict(critic_hidden=(32, 0)), "critic_hidden"),
        (dict(obs_offset=(10.5, 1.27)), "both"),
        (dict(obs_offset=(10.5, 1.27), obs_scale=(1.5, 0.0)), "obs_scale"),
    ],
)
def test_bad_config(change: dict[str, Any], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        DDPGConfig(**change)


def test_config_takes_lists_as_toml_gives_them() -> None:
    from_toml: dict[str, Any] = {
        "actor_hidden": [64, 64],
        "obs_offset": [10.5, 1.27],
        "obs_scale": [1.5, 0.1],
    }
    cfg = DDPGConfig(**from_toml)
    assert cfg.actor_hidden == (64, 64) and cfg.obs_offset == (10.5, 1.27)
    assert cfg == DDPGConfig(actor_hidden=(64, 64), obs_offset=(10.5, 1.27), obs_scale=(1.5, 0.1))


def test_bad_observations_and_envs() -> None:
    agent = DDPGAgent(DDPGConfig())
    with pytest.raises(ShapeError, match=r"shape \(n, 2\)"):
        agent.act(np.zeros((4, 3)))
    with pytest.raises(NonFiniteError, match="'rotor_speed'"):
        agent.act(np.array([[10.5, 1.2], [10.5, np.nan]]))
    cfg = DDPGConfig(total_episodes=2, num_envs=2, learning_starts=0, batch_size=4, buffer_size=100)
    with pytest.raises(NonFiniteError, match="sub-env 1"):
        train(cfg, envs=ScriptedVectorEnv(nan_at=2), progress=False)
    with pytest.raises(ConfigError, match="2 sub-envs, config.num_envs is 3"):
        train(dataclasses.replace(cfg, num_envs=3), envs=ScriptedVectorEnv(), progress=False)
    with pytest.raises(ConfigError, match="observation scaling has 2 channels, obs_dim 3"):
        DDPGAgent(DDPGConfig(), obs_dim=3, scaling=ObsScaling((0.0, 0.0), (1.0, 1.0)))


def test_noise_and_scaling() -> None:
    rng = np.random.default_rng(0)
    ou = OrnsteinUhlenbeckNoise(sigma=0.1, theta=0.15, n_envs=2, act_dim=2)
    xs = np.array([ou.sample(rng) for _ in range(20_000)])
    assert abs(xs.std() - 0.1 / np.sqrt(2 * 0.15 - 0.15**2)) < 0.02
    assert np.corrcoef(xs[1:, 0, 0], xs[:-1, 0, 0])[0, 1] > 0.8  # correlated in time
    ou.reset(np.array([True, False]))
    assert np.all(ou.x[0] == 0.0) and np.all(ou.x[1] != 0.0)
    scaling = ObsScaling.for_channels(["wind_filtered", "rotor_speed", "torque", "mystery"])
    assert scaling.offset == (10.5, 1.267, 38_000.0, 0.0) and scaling.scale == (1.5, 0.1, 4_000.0, 1.0)


def test_episode_log_is_atomic_and_resumes(tmp_path: pathlib.Path) -> None:
    schema = pl.Schema({"episode": pl.Int64, "return": pl.Float64})
    path = tmp_path / "log.parquet"
    log = EpisodeLog(schema, path)
    for k in range(3):
        log.append({"episode": k, "return": -float(k)})
        assert pl.read_parquet(path).height == k + 1
    assert [p.name for p in tmp_path.iterdir()] == ["log.parquet"]
    with pytest.raises(ConfigError, match=r"missing columns \['return'\], unknown columns \['ret'\]"):
        log.append({"episode": 3, "ret": 0.0})
    assert len(EpisodeLog.resume(schema, path, keep=2)) == 2 and pl.read_parquet(path).height == 2
    with pytest.raises(ConfigError, match="columns"):
        EpisodeLog.resume(pl.Schema({"episode": pl.Int64}), path)


@pytest.mark.parametrize("module", [ddpg, episode_log])
def test_module_doctests(module: Any) -> None:
    assert doctest.testmod(module, optionflags=doctest.ELLIPSIS).failed == 0


# --- learning -------------------------------------------------------------------------------


@pytest.mark.slow
def test_ddpg_beats_the_pi_on_held_out_winds(tmp_path: pathlib.Path) -> None:
    """The study's case A and its [ddpg] settings (a residual around the PI, 0.25-s decisions),
    on a short budget: 3 training seeds of 12 episodes, each evaluated on 4 held-out winds.

    Measured with ``python benches/bench_ddpg.py --episodes 12 --seeds 5`` (8 held-out winds):
    4 of 5 seeds beat the PI's mean held-out return (by +43 to +105; seed 4 falls short by 86),
    with no trip and no stall; seeds 0-2 beat it here. The test asks for 2 of 3, so that a
    change of torch's arithmetic does not fail it; 40 episodes and 10 seeds are the bench's.
    """
    from turbo.experiments.config import load_config
    from turbo.experiments.reproduce import evaluate_task
    from turbo.experiments.train import train_ddpg

    cfg = load_config("case_a")
    winds = [1000, 1001, 1002, 1003]
    pi = evaluate_task(cfg.env, "pi", winds, str(tmp_path / "pi.parquet"))
    wins = []
    for t in range(3):
        out = tmp_path / f"seed_{t}"
        train_ddpg(cfg.env, {**cfg.ddpg, "total_episodes": 12}, train_seed=t, out_dir=out)
        ev = evaluate_task(
            cfg.env,
            "ddpg",
            winds,
            str(out / "eval.parquet"),
            train_seed=t,
            checkpoint=str(out / "checkpoint.pt"),
        )
        assert not ev["tripped"].any()
        assert ev["min_rotor_speed_rad_s"].min() > 0.7 * 1.2671  # no stall
        wins.append(ev["total_reward"].mean() > pi["total_reward"].mean())
    assert sum(wins) >= 2, wins


def test_a_residual_agent_plays_the_same_episodes_step_by_step(tmp_path: pathlib.Path) -> None:
    """`evaluate` on the decision env and the study's step-by-step evaluation (each decision held
    for its plant steps) play the same episodes: equal returns to the float32 arithmetic of the
    actor, which torch may order differently between calls."""
    from turbo.experiments.reproduce import evaluate_task

    kw = dict(episode_steps=95, channels=["pitch", "torque"], action="pi_residual", action_repeat=10)
    agent = DDPGAgent(
        DDPGConfig(seed=5, final_layer_init=None),
        obs_dim=4,
        channels=["wind_filtered", "rotor_speed", "pitch", "torque"],
        env_options=ddpg.env_options(turbo.plant.EnvSpec(**kw)),
    )
    path = tmp_path / "ckpt.pt"
    agent.save_checkpoint(path)
    direct = evaluate(agent, episodes=2, seed=1000, env_kwargs=kw)
    assert direct["length"].to_list() == [10, 10]  # 9 decisions of 10 steps, one of 5
    study = evaluate_task(
        {"episode_steps": 95}, "ddpg", [1000, 1001], str(tmp_path / "e.parquet"), checkpoint=str(path)
    )
    assert study["steps"].to_list() == [95, 95]
    np.testing.assert_allclose(study["total_reward"].to_numpy(), direct["return"].to_numpy(), rtol=1e-7)
    # The untrained actor is not the PI: the comparison is not trivially of zero actions.
    pi = evaluate_task({"episode_steps": 95}, "pi", [1000, 1001], str(tmp_path / "p.parquet"))
    assert not np.allclose(pi["total_reward"].to_numpy(), study["total_reward"].to_numpy())


def test_an_old_checkpoint_is_refused_by_name(tmp_path: pathlib.Path) -> None:
    agent = DDPGAgent(DDPGConfig(seed=0))
    path = tmp_path / "old.pt"
    agent.save_checkpoint(path)
    state = torch.load(path, weights_only=True)
    state["format"] = "turbo.ddpg/1"
    del state["env_options"]
    torch.save(state, path)
    with pytest.raises(ConfigError, match=r"turbo\.ddpg/1.*rates.*Retrain"):
        DDPGAgent.from_checkpoint(path)


def test_env_options_must_match_the_agents() -> None:
    agent = DDPGAgent(DDPGConfig(seed=0), env_options={"action": "pi_residual", "action_repeat": 10})
    with pytest.raises(ConfigError, match="action_repeat=1"):
        evaluate(agent, episodes=1, env_kwargs={"action_repeat": 1, "episode_steps": 20})
    with pytest.raises(ConfigError, match="unknown keys"):
        DDPGAgent(DDPGConfig(seed=0), env_options={"actoin": "rate"})


def test_training_writes_tensorboard_scalars(tmp_path: pathlib.Path) -> None:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    train(TINY, env_kwargs=SHORT, out_dir=tmp_path, progress=False)
    events = EventAccumulator(str(tmp_path / "tensorboard"))
    events.Reload()
    returns = events.Scalars("episode/return")
    assert len(returns) == TINY.total_episodes
    log = pl.read_parquet(tmp_path / "episodes.parquet")
    np.testing.assert_allclose([e.value for e in returns], log["return"].to_numpy(), rtol=1e-6)
    with pytest.raises(ConfigError, match="needs an out_dir"):
        train(TINY, env_kwargs=SHORT, progress=False, tensorboard=True)


def test_a_plant_step_policy_needs_the_agents_channels() -> None:
    agent = DDPGAgent(
        DDPGConfig(seed=0), obs_dim=4, channels=["wind_filtered", "rotor_speed", "pitch", "torque"]
    )
    with pytest.raises(ConfigError, match=r"\['torque'\]"):
        agent.plant_step_policy(["wind_filtered", "rotor_speed", "pitch"])
    assert agent.plant_step_options() == {"action": "rate", "action_repeat": 1}
