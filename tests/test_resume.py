"""No completed work is lost: atomic writes under SIGKILL, the output folder's lock, stale
temporary files, pool workers that die with their parent, and `turbo train` / `turbo
reproduce` killed at random points (SIGKILL, SIGTERM, SIGINT) and resumed."""

from __future__ import annotations

import json
import os
import pathlib
import random
import signal
import subprocess
import sys
import textwrap
import time
from collections.abc import Callable

import polars as pl
import pytest
import turbo
from click.testing import CliRunner
from turbo.agents.bo import GPLCB, BOConfig, minimize
from turbo.atomic_io import LOCK_NAME, lock_output, output_folder, remove_stale_temp_files
from turbo.cli import main
from turbo.errors import ConfigError, OutputLockedError, StaleLockWarning, TurboError

ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(pathlib.Path(turbo.__file__).parents[1])])}
SIGNALS = [signal.SIGKILL, signal.SIGTERM, signal.SIGINT]


def python(code: str, *args: str, cwd: pathlib.Path | None = None) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(code), *args],
        env=ENV,
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for(ready: Callable[[], bool], timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not ready():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.02)


def alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie counts as gone)."""
    try:
        state = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state not in ("Z", "X")


# --- atomic writes ------------------------------------------------------------------------


SAVER = """
import sys
import numpy as np
from turbo.agents.bo import GPLCB, BOConfig
opt = GPLCB(BOConfig())
rng = np.random.default_rng(0)
for x in rng.uniform(-1, 1, (20000, 4)):  # a state of ~2 MB: each save takes a while
    opt.xs.append(x); opt.ys.append(float(x.sum()))
opt.save(sys.argv[1])
print("saved", flush=True)
while True:
    opt.observe(rng.uniform(-1, 1, 4), 0.0)
    opt.save(sys.argv[1])
"""


@pytest.mark.parametrize("trial", [0, *(pytest.param(t, marks=pytest.mark.slow) for t in range(1, 6))])
def test_a_kill_during_a_save_leaves_the_old_state_or_the_new(tmp_path: pathlib.Path, trial: int) -> None:
    path = tmp_path / "bo.json"
    proc = python(SAVER, str(path))
    assert proc.stdout is not None and proc.stdout.readline() == "saved\n", proc.communicate()
    time.sleep(random.Random(trial).uniform(0.05, 0.5))
    proc.kill()
    proc.communicate()
    assert len(GPLCB.load(path).ys) >= 20000
    # Only temporary files are left over, and the next command on the folder removes them.
    with output_folder(tmp_path):
        assert sorted(p.name for p in tmp_path.iterdir()) == [LOCK_NAME, "bo.json"]


def test_empty_or_cut_off_state_is_a_typed_error_naming_the_file(tmp_path: pathlib.Path) -> None:
    path = tmp_path / "bo.json"
    opt = minimize(lambda x: float(x.sum()), BOConfig(n_initial=3), n_evals=3, state_path=path)
    text = path.read_text()
    path.write_text("")
    with pytest.raises(ConfigError, match=f"{path}: not a saved GP-LCB state: the file is empty"):
        GPLCB.load(path)
    path.write_text(text[: len(text) // 2])
    with pytest.raises(ConfigError, match=f"{path}: not a saved GP-LCB state: invalid JSON at line 1"):
        minimize(lambda x: 0.0, None, n_evals=4, state_path=path)
    path.write_bytes(b"\xff\xfe")
    with pytest.raises(ConfigError, match=f"{path}: not a saved GP-LCB state .not UTF-8"):
        GPLCB.load(path)
    path.write_text(text)
    assert GPLCB.load(path).ys == opt.ys
    # Through the CLI: exit 2, one line naming the file.
    folder = tmp_path / "out" / "case_a" / "bo" / "seed_0"
    folder.mkdir(parents=True)
    (folder / "bo.json").write_text("")
    result = CliRunner().invoke(main, ["train", "bo", "--episodes", "2", "--out", str(tmp_path / "out")])
    assert result.exit_code == 2 and "Traceback" not in result.output
    assert result.stderr.strip().splitlines() == [
        f"error: {folder / 'bo.json'}: not a saved GP-LCB state: the file is empty (0 bytes), a write "
        "cut off by a kill; delete it to start the run afresh"
    ]


def test_stale_temporary_files_are_removed_and_nothing_else(tmp_path: pathlib.Path) -> None:
    deep = tmp_path / "case_a" / "bo" / "seed_0"
    deep.mkdir(parents=True)
    stale = [deep / ".bo.json.k2x_9qzp.tmp", tmp_path / ".REPORT.md.abcdefgh.tmp"]
    kept = [deep / "bo.json", deep / ".notes.tmp", tmp_path / "x.tmp", tmp_path / ".git" / ".a.abcdefgh.tmp"]
    for p in stale + kept:
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text("x")
    assert sorted(remove_stale_temp_files(tmp_path)) == sorted(stale)
    assert all(p.exists() for p in kept) and not any(p.exists() for p in stale)


# --- the lock -----------------------------------------------------------------------------

HOLDER = """
import sys, time
from turbo.atomic_io import lock_output
with lock_output(sys.argv[1]):
    print("held", flush=True)
    time.sleep(60)
"""


def test_a_second_process_on_the_same_folder_gets_a_typed_error(tmp_path: pathlib.Path) -> None:
    out = tmp_path / "out"
    holder = python(HOLDER, str(out))
    try:
        assert holder.stdout is not None and holder.stdout.readline() == "held\n"
        with pytest.raises(OutputLockedError, match=f"{out}: output folder in use by process {holder.pid}"):
            with lock_output(out):
                pass
        assert issubclass(OutputLockedError, TurboError) and issubclass(OutputLockedError, OSError)
        for args in (["reproduce", "--quick"], ["train", "bo"], ["surface"], ["report"]):
            result = CliRunner().invoke(main, [*args, "--out", str(out)])
            assert result.exit_code == 2, (args, result.output)
            (line,) = result.stderr.splitlines()
            assert line.startswith(f"error: {out}: output folder in use by process {holder.pid}"), line
    finally:
        holder.kill()
        holder.communicate()
    # The kernel released the dead holder's lock: it is taken over, with a warning naming it.
    with pytest.warns(StaleLockWarning, match=f"took over the lock of process {holder.pid}"):
        with lock_output(out):
            assert (out / LOCK_NAME).read_text() == f"{os.getpid()}\n"
            with lock_output(out):  # re-entrant within a process
                pass
    assert (out / LOCK_NAME).read_text() == ""  # released: the next taker gets no warning
    with lock_output(out):
        pass


# --- pool workers ---------------------------------------------------------------------------

POOL = """
import os, pathlib, sys, time
from turbo.experiments.sweep import Task, run_tasks

def hold(folder):
    (pathlib.Path(folder) / f"{os.getpid()}.pid").write_text("")
    time.sleep(120)

if __name__ == "__main__":
    run_tasks([Task("pool_script:hold", {"folder": sys.argv[1]})] * 2, max_workers=2)
"""


@pytest.mark.parametrize("sig", SIGNALS, ids=lambda s: s.name)
def test_pool_workers_end_with_their_parent(tmp_path: pathlib.Path, sig: signal.Signals) -> None:
    script = tmp_path / "pool_script.py"
    script.write_text(textwrap.dedent(POOL))
    pids = tmp_path / "pids"
    pids.mkdir()
    parent = subprocess.Popen([sys.executable, str(script), str(pids)], env=ENV, cwd=tmp_path)
    try:
        wait_for(lambda: len(list(pids.iterdir())) == 2, 60, "two workers")
        workers = [int(p.stem) for p in pids.iterdir()]
        parent.send_signal(sig)
        parent.wait(timeout=15)
        wait_for(lambda: not any(alive(w) for w in workers), 10, f"workers {workers} to end")
    finally:
        parent.kill()
        parent.wait()


# --- kill and resume ------------------------------------------------------------------------

EPISODES = 10


def train_bo(out: pathlib.Path) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "turbo.cli", "train", "bo", "--episodes", str(EPISODES), "--out", str(out)],
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def observations(path: pathlib.Path) -> list[float]:
    return [] if not path.exists() else GPLCB.load(path).ys


def uninterrupted_bo(out: pathlib.Path) -> list[float]:
    """The evaluations of an uninterrupted `turbo train bo` run into ``out``."""
    proc = train_bo(out)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    ys = observations(out / "case_a" / "bo" / "seed_0" / "bo.json")
    assert len(ys) == EPISODES
    return ys


@pytest.fixture(scope="module")
def straight_bo(tmp_path_factory: pytest.TempPathFactory) -> list[float]:
    return uninterrupted_bo(tmp_path_factory.mktemp("straight"))


def kill_and_resume_bo(
    tmp_path: pathlib.Path, sig: signal.Signals, rng: random.Random, straight: list[float]
) -> None:
    out = tmp_path / f"out_{sig.name}"
    state = out / "case_a" / "bo" / "seed_0" / "bo.json"
    at = rng.randint(1, EPISODES - 2)  # evaluations done before the kill
    proc = train_bo(out)
    wait_for(lambda: len(observations(state)) >= at or proc.poll() is not None, 120, f"{at} evaluations")
    time.sleep(rng.uniform(0.0, 0.3))
    proc.send_signal(sig)
    proc.communicate(timeout=60)
    kept = observations(state)  # a readable state: the kill cut no write short
    assert len(kept) >= at
    rerun = train_bo(out)
    _, err = rerun.communicate(timeout=300)
    assert rerun.returncode == 0, err
    final = observations(state)
    # Every completed evaluation is kept, and the resumed run is the uninterrupted one.
    assert final[: len(kept)] == kept and final == straight
    history = pl.read_parquet(state.parent / "history.parquet")
    assert history["return"].to_list() == [-y for y in straight]
    assert not list(out.rglob(".*.tmp"))
    assert json.loads((state.parent / "best.json").read_text())["w"]


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT], ids=lambda s: s.name)
def test_train_bo_killed_and_resumed_keeps_every_evaluation(
    tmp_path: pathlib.Path, sig: signal.Signals, straight_bo: list[float]
) -> None:
    kill_and_resume_bo(tmp_path, sig, random.Random(sig.value), straight_bo)


@pytest.mark.slow
@pytest.mark.parametrize("trial", range(9))
def test_train_bo_killed_at_random_points(
    tmp_path: pathlib.Path, trial: int, straight_bo: list[float]
) -> None:
    rng = random.Random(1000 + trial)
    kill_and_resume_bo(tmp_path, rng.choice(SIGNALS), rng, straight_bo)


TINY = """
version = 1
name = "tiny"
title = "Tiny case A"

[env]
case = "A"
episode_steps = 120

[seeds]
train = [0, 1]
evaluate = [500]

[bo]
episodes = 6
n_initial = 3

[ddpg]
total_episodes = 4
num_envs = 2
learning_starts = 60
batch_size = 32
observe = ["pitch", "torque"]

[quick]
train = [0, 1]
evaluate = [500]
bo_episodes = 6
ddpg_episodes = 4
"""


def reproduce(config: pathlib.Path, out: pathlib.Path) -> subprocess.Popen[str]:
    args = [
        "reproduce",
        "--quick",
        "--no-case-c",
        "--config",
        str(config),
        "--out",
        str(out),
        "--workers",
        "2",
    ]
    return subprocess.Popen(
        [sys.executable, "-m", "turbo.cli", *args],
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def completed(out: pathlib.Path) -> dict[str, object]:
    """The completed work under ``out``: BO evaluations, DDPG episodes up to the checkpoint,
    and finished evaluation logs."""
    from turbo.agents.checkpoint import read_checkpoint

    work: dict[str, object] = {}
    for state in out.rglob("bo.json"):
        work[str(state.relative_to(out))] = observations(state)
    for ckpt in out.rglob("checkpoint.pt"):
        n = read_checkpoint(ckpt)["counters"]["episodes"]
        log = pl.read_parquet(ckpt.parent / "episodes.parquet").head(n)
        work[str(ckpt.relative_to(out))] = log.drop("wall_time_s", strict=False).rows()
    for log in (out / "tiny" / "eval").glob("*.parquet"):
        work[str(log.relative_to(out))] = pl.read_parquet(log).rows()
    return work


def uninterrupted_reproduce(folder: pathlib.Path) -> tuple[pathlib.Path, dict[str, object]]:
    """The TINY config written in ``folder`` and the completed work of its uninterrupted run."""
    config = folder / "tiny.toml"
    config.write_text(TINY)
    proc = reproduce(config, folder / "out")
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    return config, completed(folder / "out")


@pytest.fixture(scope="module")
def straight_reproduce(tmp_path_factory: pytest.TempPathFactory) -> tuple[pathlib.Path, dict[str, object]]:
    return uninterrupted_reproduce(tmp_path_factory.mktemp("straight_reproduce"))


def kill_and_resume_reproduce(
    out: pathlib.Path,
    config: pathlib.Path,
    sig: signal.Signals,
    rng: random.Random,
    straight: dict[str, object],
) -> None:
    """`turbo reproduce --quick` on ``config`` killed with ``sig`` at a random point after its first
    evaluation, then rerun: the completed work before the kill is kept and the result is the
    uninterrupted run's (``straight``). Also the fuzz pass's trial (scripts/fuzz/fuzz_pass.py)."""
    proc = reproduce(config, out)
    wait_for(lambda: any(out.rglob("bo.json")) or proc.poll() is not None, 300, "the first evaluation")
    time.sleep(rng.uniform(0.0, 20.0))
    proc.send_signal(sig)
    proc.communicate(timeout=60)
    before = completed(out)
    proc = reproduce(config, out)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    after = completed(out)
    assert set(after) == set(straight)
    for key, work in before.items():
        assert isinstance(work, list) and after[key][: len(work)] == work, key  # type: ignore[index]
    assert after == straight
    assert not list(out.rglob(".*.tmp"))


@pytest.mark.slow
@pytest.mark.parametrize("trial", range(3))
def test_reproduce_killed_at_a_random_point_resumes_and_keeps_its_work(
    tmp_path: pathlib.Path, trial: int, straight_reproduce: tuple[pathlib.Path, dict[str, object]]
) -> None:
    config, straight = straight_reproduce
    kill_and_resume_reproduce(
        tmp_path / "out", config, SIGNALS[trial % 3], random.Random(2000 + trial), straight
    )
