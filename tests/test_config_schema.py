"""Experiment configs against their schema: every broken key of every table is a `ConfigError`
that names the file, the table, the key and its line, and `turbo reproduce` exits 2 on it with
one line and no traceback."""

from __future__ import annotations

import pathlib
import re

import pytest
from click.testing import CliRunner
from turbo.cli import main
from turbo.errors import ConfigError
from turbo.experiments.config import ENV_KEYS, load_config

BASE = """\
version = 1
name = "tiny"
title = "Tiny"

[env]
case = "A"
episode_steps = 120
dt_s = 0.025
trip = true

[seeds]
train = [0, 1]
evaluate = [500, 501]

[bo]
episodes = 3
bound = 5.0
kappa = 2.0
n_initial = 2
noise = 0.1
warp = 1000.0

[ddpg]
total_episodes = 2
num_envs = 2
gamma = 0.99
batch_size = 32
learning_starts = 60
action = "pi_residual"
action_repeat = 10
observe = ["pitch", "torque"]

[sweep]
load_weight = [0.0, 1.0]
seeds = 1

[quick]
train = [0]
evaluate = [500]
bo_episodes = 3
ddpg_episodes = 2
"""


def edit(table: str, key: str, value: str | None) -> tuple[str, int | None]:
    """BASE with ``key`` of ``[table]`` set to ``value`` (TOML text; None deletes the key; a new
    key is added at the table's top), and the line the key is on."""
    lines = BASE.splitlines()
    current, first = "", 0
    for i, line in enumerate(lines):
        m = re.match(r"\[(\w+)\]", line)
        if m:
            current = m.group(1)
            if current == table:
                first = i + 1
        elif current == table and re.match(rf"{key} =", line):
            if value is None:
                del lines[i]
                return "\n".join(lines) + "\n", None
            lines[i] = f"{key} = {value}"
            return "\n".join(lines) + "\n", i + 1
    assert value is not None, f"no {key} in [{table}]"
    lines.insert(first, f"{key} = {value}")
    return "\n".join(lines) + "\n", first + 1


# (table, key, value, what the message says); "" is the top level.
BROKEN = [
    ("bo", "episodes", "nan", "must be an integer, got nan"),
    ("bo", "episodes", "0", "must be >= 1, got 0"),
    ("bo", "episodes", "2.5", "must be an integer"),
    ("bo", "kappa", '"x"', "must be a number, got 'x' \\(a string\\)"),
    ("bo", "kappa", "-1.0", "must be >= 0"),
    ("bo", "kappa", "inf", "must be finite"),
    ("bo", "bound", "0.0", "must be > 0"),
    ("bo", "noise", "-0.1", "must be >= 0"),
    ("bo", "n_initial", "true", "must be an integer, got True"),
    ("bo", "warp", "0.0", "must be > 0"),
    ("bo", "kapa", "2.0", "unknown key in \\[bo\\] \\(did you mean 'kappa'\\?\\)"),
    ("seeds", "train", "[-1]", "entry 0 must be >= 0, got -1"),
    ("seeds", "train", "[0, 0]", "repeats \\[0\\]"),
    ("seeds", "train", "[]", "must not be empty"),
    ("seeds", "train", '"0"', "must be an array"),
    ("seeds", "train", "[0.5]", "entry 0 must be an integer"),
    ("seeds", "train", "[4294967296]", "must be <= 4294967295"),
    ("seeds", "train", None, "is required"),
    ("seeds", "evaluate", "[1, 7]", "evaluation seeds \\[1\\] are also training seeds"),
    ("quick", "bo_episodes", "0", "must be >= 1"),
    ("quick", "ddpg_episodes", '"two"', "must be an integer"),
    ("quick", "train", "[1, 1]", "repeats \\[1\\]"),
    ("quick", "evaluate", "[0]", "also training seeds"),
    ("sweep", "load_weight", "[-1.0]", "entry 0 must be >= 0"),
    ("sweep", "load_weight", "[nan]", "entry 0 must be finite"),
    ("sweep", "seeds", "0", "must be >= 1"),
    ("sweep", "weights", "[1.0]", "unknown key in \\[sweep\\]"),
    ("env", "case", '"C"', "must be 'A' or 'B'"),
    ("env", "dt_s", '"fast"', "must be a number"),
    ("env", "dt_s", "nan", "must be finite"),
    ("env", "dt_s", "true", "must be a number, got True"),
    ("env", "dt", "0.025", "renamed with their units: dt -> dt_s$"),
    ("env", "noise_sigma", "0.1", "renamed with their units: noise_sigma -> noise_sigma_m_s$"),
    ("env", "wind_mean", "10.5", "renamed with their units: wind_mean -> wind_mean_m_s$"),
    ("env", "hub_height", "90.0", "renamed with their units: hub_height -> hub_height_m$"),
    ("env", "wind_record", "600.0", "renamed with their units: wind_record -> wind_record_s$"),
    ("env", "trip_speed", "1.5", "renamed with their units: trip_speed -> trip_speed_rad_s$"),
    ("env", "trip", "1", "must be true or false"),
    ("env", "episode_steps", "0", "episode_steps = 0 is out of range"),
    ("env", "weight_tsr", "-1.0", "weight_tsr = -1 is out of range"),
    ("env", "loads", '"tower"', "loads must be 'thrust', 'blade', 'thrust_rate' or 'tower_rate'"),
    ("env", "channels", '"pitch"', "must be an array"),
    ("env", "channels", '["x"]', "unknown observation channel"),
    ("env", "tsr_weight", "1.0", "unknown key in \\[env\\] \\(did you mean 'weight_tsr'\\?\\)"),
    ("env", "wind", '"steady"', "unknown key in \\[env\\]"),
    ("ddpg", "gamma", "1.5", "gamma must be a number in \\[0.0, 1.0\\]"),
    ("ddpg", "num_envs", "0", "num_envs must be an int >= 1"),
    ("ddpg", "actor_hidden", "[0]", "actor_hidden must be a non-empty tuple"),
    ("ddpg", "gama", "0.9", "unknown key in \\[ddpg\\] \\(did you mean 'gamma'\\?\\)"),
    ("ddpg", "seed", "3", "is set per training seed"),
    ("ddpg", "observe", '["x"]', "unknown observation channel"),
    ("ddpg", "action_repeat", "0", "action_repeat = 0 is out of range"),
    ("ddpg", "action_repeat", "2.0", "must be an integer"),
    ("", "version", "2", "must be 1, got 2"),
    ("", "name", '"../x"', "must be a folder name"),
    ("", "title", "3", "must be a string"),
    ("", "foo", "1", "unknown key in the top level"),
]


def write(tmp_path: pathlib.Path, table: str, key: str, value: str | None) -> tuple[pathlib.Path, str]:
    """The broken file, and the start its error message must have."""
    text, line = edit(table, key, value)
    path = tmp_path / "broken.toml"
    path.write_text(text)
    at = f"{path}:{line}" if line is not None else str(path)
    where = f"[{table}] {key}" if table else key
    return path, f"{re.escape(at)}: {re.escape(where)}: "


def test_the_base_config_loads(tmp_path: pathlib.Path) -> None:
    path = tmp_path / "ok.toml"
    path.write_text(BASE)
    cfg = load_config(path)
    assert cfg.bo.kappa == 2.0 and cfg.train_seeds == (0, 1) and cfg.quick().train_seeds == (0,)


@pytest.mark.parametrize(("table", "key", "value", "message"), BROKEN)
def test_a_broken_key_names_the_file_the_table_the_key_and_its_line(
    tmp_path: pathlib.Path, table: str, key: str, value: str | None, message: str
) -> None:
    path, start = write(tmp_path, table, key, value)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert re.match(start + ".*" + message, str(info.value)), str(info.value)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(("table", "key", "value", "message"), BROKEN)
def test_turbo_reproduce_exits_2_with_one_line(
    tmp_path: pathlib.Path, table: str, key: str, value: str | None, message: str
) -> None:
    path, start = write(tmp_path, table, key, value)
    result = CliRunner().invoke(main, ["reproduce", "--config", str(path), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output and isinstance(result.exception, SystemExit)
    (line,) = result.stderr.splitlines()
    line = re.sub(r" \(see '[^']*--help'\)$", "", line)
    assert re.match("error: Invalid value for '--config': " + start + ".*" + message, line), line


def test_toml_syntax_errors_name_the_file_and_the_line(tmp_path: pathlib.Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(BASE.replace("kappa = 2.0", "kappa = = 2.0"))
    with pytest.raises(ConfigError, match=re.escape(str(bad)) + ": not a readable TOML file: .*line 18"):
        load_config(bad)
    bad.write_bytes(b"version = 1\n\xff\n")
    with pytest.raises(ConfigError, match="not a readable TOML file"):
        load_config(bad)
    bad.write_text("bo = 1\n" + re.sub(r"\[bo\]\n(.+\n)+\n", "", BASE))
    with pytest.raises(ConfigError, match=re.escape(str(bad)) + ":1: bo: must be a table"):
        load_config(bad)
    bad.write_text(BASE.replace("[bo]\n", "[boo]\n"))
    with pytest.raises(ConfigError, match=re.escape(str(bad)) + ":15: boo: unknown key.*'bo'"):
        load_config(bad)


def test_env_keys_are_the_env_specs_keywords() -> None:
    import inspect

    from turbo.plant import EnvSpec

    signature = inspect.signature(EnvSpec)
    # Every settable keyword of EnvSpec has a type; wind and params take objects, and turbine is
    # a shipped deck's name or a .fst path in a config; initial_conditions (a dict of a deck's
    # initial state) is not yet a config key.
    assert set(ENV_KEYS) == set(signature.parameters) - {"wind", "params", "initial_conditions"}
    assert ENV_KEYS["turbine"] is str


def test_shipped_configs_pass_the_schema() -> None:
    for name in ("case_a", "case_b", "case_b_fatigue"):
        cfg = load_config(name)
        assert cfg.quick().bo.episodes >= 1 and cfg.ddpg["total_episodes"] == 40
