"""Run independent tasks (seeds x controllers x reward weights) on a local process pool or Ray.

A task is a picklable `Task`: a module-level function named by its import path, and keyword
arguments. Each task writes its own results to disk, so that a sweep that fails part-way keeps
every completed task, and a rerun redoes only what is missing.

>>> from turbo.experiments.sweep import Task, run_tasks
>>> run_tasks([Task("fractions:Fraction", {"numerator": 3, "denominator": 6})], backend="serial")
[Fraction(1, 2)]
"""

from __future__ import annotations

import concurrent.futures as cf
import ctypes
import importlib
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from tqdm import tqdm

from turbo.errors import ConfigError

__all__ = ["BACKENDS", "Task", "run_tasks"]

BACKENDS = ("process", "ray", "serial")


@dataclass(frozen=True)
class Task:
    """``target`` is ``"package.module:function"``; ``kwargs`` its keyword arguments."""

    target: str
    kwargs: dict[str, Any] = field(default_factory=dict)
    label: str = ""

    def resolve(self) -> Callable[..., Any]:
        module, _, name = self.target.partition(":")
        if not module or not name:
            raise ConfigError(f"task target must be 'module:function', got {self.target!r}")
        fn: Callable[..., Any] = getattr(importlib.import_module(module), name)
        return fn


def _run(task: Task) -> Any:
    return task.resolve()(**task.kwargs)


_PR_SET_PDEATHSIG = 1


def _exit_with_parent(parent_pid: int) -> None:
    """Ends this worker when the process that started it dies: the kernel sends SIGTERM
    (Linux's ``PR_SET_PDEATHSIG``), elsewhere a thread polls the parent's pid."""
    installed = False
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        installed = libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0) == 0
    if os.getppid() != parent_pid:  # the parent died before the signal was armed
        os._exit(1)
    if not installed:

        def watch() -> None:
            while os.getppid() == parent_pid:
                time.sleep(1.0)
            os._exit(1)

        threading.Thread(target=watch, daemon=True, name="turbo-parent-watch").start()


def _worker_init(parent_pid: int) -> None:
    _exit_with_parent(parent_pid)
    # Tasks run side by side: each keeps to one core for its Rust and torch threads.
    os.environ["RAYON_NUM_THREADS"] = "1"
    os.environ["OMP_NUM_THREADS"] = "1"


def _terminate(pool: cf.ProcessPoolExecutor) -> None:
    """Stops ``pool`` now: queued tasks are cancelled and running workers are killed, so that
    none writes on after an interrupt (their atomic writes leave at most a temporary file)."""
    processes = list((getattr(pool, "_processes", None) or {}).values())  # shutdown forgets them
    for proc in processes:
        proc.terminate()
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        proc.join(timeout=5.0)


def _raise_on_sigterm(signum: int, frame: object) -> None:
    raise SystemExit(128 + signum)


def _run_pool(tasks: Sequence[Task], workers: int, bar: Any) -> list[Any]:
    ctx = multiprocessing.get_context("spawn")
    # SIGTERM of this process unwinds like Ctrl-C, so that the pool is stopped either way.
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _raise_on_sigterm) if main_thread else None
    pool = cf.ProcessPoolExecutor(
        max_workers=workers, mp_context=ctx, initializer=_worker_init, initargs=(os.getpid(),)
    )
    try:
        futures = [pool.submit(_run, t) for t in tasks]
        pending = set(futures)
        while pending:
            # Waits with a timeout: a signal that another thread received still gets handled.
            done, pending = cf.wait(pending, timeout=0.5, return_when=cf.FIRST_COMPLETED)
            bar.update(len(done))
        results = [f.result() for f in futures]
    except BaseException:
        _terminate(pool)
        raise
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)
    pool.shutdown()
    return results


def run_tasks(
    tasks: Sequence[Task],
    *,
    backend: str = "process",
    max_workers: int | None = None,
    ray_address: str | None = None,
    progress: bool = False,
    description: str = "tasks",
) -> list[Any]:
    """Runs ``tasks`` and returns their results in order.

    Args:
        backend: ``"process"`` (a local process pool, the default), ``"ray"`` (Ray tasks on a
            local Ray instance, or the cluster at ``ray_address``) or ``"serial"`` (in this
            process, for debugging).
        max_workers: pool size (process backend); the number of CPUs by default.
        ray_address: passed to ``ray.init(address=...)``; ``None`` starts or joins a local one.

    Raises:
        ConfigError: an unknown backend, or Ray not installed for ``backend="ray"``.
        Exception: the first task's exception, after every other task has finished (their
            results are on disk).

    Ctrl-C or SIGTERM stops the process pool's workers, and so does the death of this process
    (a SIGKILL included): no task writes on after its caller is gone.
    """
    if backend not in BACKENDS:
        raise ConfigError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    for t in tasks:
        t.resolve()
    bar = tqdm(total=len(tasks), desc=description, unit="task", disable=not progress)
    try:
        if backend == "serial":
            results = []
            for t in tasks:
                results.append(_run(t))
                bar.update(1)
            return results
        if backend == "ray":
            return _run_ray(tasks, ray_address, bar)
        return _run_pool(tasks, max_workers or os.cpu_count() or 1, bar)
    finally:
        bar.close()


def _run_ray(tasks: Sequence[Task], address: str | None, bar: Any) -> list[Any]:
    try:
        import ray
    except ImportError as e:
        raise ConfigError("backend='ray' needs Ray: pip install 'turbo-wind[ray]'") from e
    started = not ray.is_initialized()
    if started:
        ray.init(
            address=address,
            include_dashboard=False,
            log_to_driver=False,
            runtime_env={"env_vars": {"RAYON_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}},
        )
    try:
        remote = ray.remote(_run)
        refs = [remote.remote(t) for t in tasks]
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            bar.update(len(done))
        return list(ray.get(refs))
    finally:
        if started:
            ray.shutdown()
