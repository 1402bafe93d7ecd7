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
import importlib
import multiprocessing
import os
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


def _worker_init() -> None:
    # Tasks run side by side: each keeps to one core for its Rust and torch threads.
    os.environ["RAYON_NUM_THREADS"] = "1"
    os.environ["OMP_NUM_THREADS"] = "1"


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
        workers = max_workers or os.cpu_count() or 1
        ctx = multiprocessing.get_context("spawn")
        with cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_init) as pool:
            futures = [pool.submit(_run, t) for t in tasks]
            for _ in cf.as_completed(futures):
                bar.update(1)
            return [f.result() for f in futures]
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
