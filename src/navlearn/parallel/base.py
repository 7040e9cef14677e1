"""The executor abstraction and its local implementation (this process or spawned processes).

An executor runs independent tasks, `fn(item)` for each item, and yields `(index, result)` in the
order the tasks finish; callers that write files order what they write by index, so the output
never depends on that order. A task that raises does not stop the others: after every other task
has finished, `map` raises `TasksFailed`, naming each failed task (by `name(item)`) and its error.
"""

from __future__ import annotations

import os
import signal
import threading
import time
import traceback
from collections.abc import Callable, Generator, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from functools import partial
from multiprocessing import get_context
from typing import TYPE_CHECKING, Any, Generic, TypeVar

from navlearn.errors import ConfigError, NavlearnError, interrupted
from navlearn.registry import registrations, restore_registrations

if TYPE_CHECKING:
    from stable_baselines3.common.vec_env import VecEnv

T = TypeVar("T")
R = TypeVar("R")
EXECUTORS = ("local", "ray")
SHOWN_FAILURES = 5
"""Failed tasks named in a TasksFailed message (all are in its `failures`)."""


@dataclass(frozen=True)
class TaskFailure:
    """A task that raised: its item's name, the error (type and first line) and its traceback."""

    name: str
    error: str
    detail: str = ""


class TasksFailed(NavlearnError):
    """Some tasks raised; the others finished and their results were yielded."""

    def __init__(self, failures: Sequence[TaskFailure], total: int) -> None:
        self.failures = list(failures)
        shown = "; ".join(f"{f.name}: {f.error}" for f in self.failures[:SHOWN_FAILURES])
        more = f"; and {len(self.failures) - SHOWN_FAILURES} more" if len(self.failures) > SHOWN_FAILURES else ""
        super().__init__(f"{len(self.failures)} of {total} tasks failed (the others' results are kept): {shown}{more}")


@dataclass(frozen=True)
class Done(Generic[R]):
    """What a task sends back: its index, and its result or the error it raised (type and first
    line of the message; `detail`: the traceback)."""

    index: int
    result: R | None = None
    error: str | None = None
    detail: str = ""


def call(fn: Callable[[T], R], index: int, item: T) -> Done[R]:
    """Run one task, catching what it raises but a Ctrl-C (`errors.interrupted`: it stops the
    command, not this task only)."""
    try:
        return Done(index, fn(item))
    except Exception as exc:
        if interrupted(exc):
            raise KeyboardInterrupt from None
        first = next((line for line in str(exc).splitlines() if line.strip()), "")
        return Done(index, error=f"{type(exc).__name__}: {first}", detail=traceback.format_exc())


class Executor:
    """Runs tasks; subclasses give `_run` (the Done of every task, in completion order)."""

    workers: int
    """Tasks run at once (processes, or Ray CPUs)."""

    def map(
        self, fn: Callable[[T], R], items: Sequence[T], name: Callable[[T], str] = str
    ) -> Generator[tuple[int, R], None, None]:
        """(index, fn(items[index])) as the tasks finish; then TasksFailed if any raised."""
        failures = []
        for done in self._run(fn, items):
            if done.error is None:
                yield done.index, done.result  # type: ignore[misc]
            else:
                failures.append(TaskFailure(name(items[done.index]), done.error, done.detail))
        if failures:
            raise TasksFailed(failures, len(items))

    def _run(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[Done[R]]:
        raise NotImplementedError

    def vec_env(self, env_fns: list[Callable[[], Any]]) -> VecEnv:
        """The VecEnv of PPO's environments (stable-baselines3's `vec_env_cls` signature)."""
        raise NotImplementedError

    def close(self) -> None:
        """Release what the executor holds (nothing here)."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


MAX_LOCAL_WORKERS = 256
"""Most local worker processes (each imports numpy, numba and the planners: ~150 MB)."""


class LocalExecutor(Executor):
    """This process (workers <= 1, or a single task), else a pool of `workers` spawned processes."""

    def __init__(self, workers: int = 1) -> None:
        _check_local_workers(workers)
        self.workers = workers

    def _run(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[Done[R]]:
        if self.workers <= 1 or len(items) <= 1:
            for index, item in enumerate(items):
                yield call(fn, index, item)
            return
        with _ignoring_ctrl_c():  # the workers inherit it: Ctrl-C stops this process, which stops them
            pool = get_context("spawn").Pool(
                min(self.workers, len(items)), _init_worker, (os.getpid(), registrations())
            )
        with pool:
            yield from pool.imap_unordered(partial(_call_pair, fn), enumerate(items))

    def vec_env(self, env_fns: list[Callable[[], Any]]) -> VecEnv:
        """A DummyVecEnv (every environment in this process) whatever `workers`: an environment
        step takes about a millisecond, and SubprocVecEnv (a process per environment) stepped
        1.6-2.2x slower and trained 3.1x slower on this 2-core machine (BENCHMARKS.md)."""
        from stable_baselines3.common.vec_env import DummyVecEnv

        return DummyVecEnv(env_fns)


@contextmanager
def _ignoring_ctrl_c() -> Iterator[None]:
    """SIGINT ignored while the block runs (in the main thread; elsewhere nothing changes), so
    that processes started in it ignore Ctrl-C: a worker interrupted while it imports or runs
    printed its own traceback beside this process's one line."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


PARENT_CHECK_S = 1.0
"""How often a worker looks whether the process that started it still runs [s]."""


def _init_worker(parent: int, entries: list[tuple[str, str, str, str]]) -> None:
    """A pool worker's initializer: the parent's registrations (`registry.registrations`: a
    planner registered at run time is known in the workers too), and `_watch_parent`."""
    restore_registrations(entries)
    _watch_parent(parent)


def _watch_parent(parent: int) -> None:
    """A daemon thread that ends this worker once `parent` is gone (killed with SIGKILL, which
    no handler sees: its workers ran on and kept writing results)."""

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_CHECK_S)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="navlearn-parent-watch").start()


def _call_pair(fn: Callable[[T], R], pair: tuple[int, T]) -> Done[R]:
    return call(fn, *pair)


def check_executor_options(kind: str = "local", workers: int | None = None, address: str | None = None) -> None:
    """ConfigError for options `make_executor` would refuse, checked without starting anything
    (before a command takes its output folder): the kind, the workers, an address without Ray,
    a Ray address where nothing answers."""
    if kind not in EXECUTORS:
        raise ConfigError(f"--executor must be one of {EXECUTORS}, got {kind!r}")
    if kind == "local":
        if address:
            raise ConfigError("--ray-address goes with --executor ray")
        if workers is not None:
            _check_local_workers(workers)
        return
    if workers is not None and workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}")
    if address:
        from navlearn.parallel.ray_cluster import check_address

        check_address(address)


def _check_local_workers(workers: int) -> None:
    if not 1 <= workers <= MAX_LOCAL_WORKERS:
        raise ConfigError(f"--workers must be 1..{MAX_LOCAL_WORKERS} (local processes), got {workers}")


def make_executor(kind: str = "local", workers: int | None = None, address: str | None = None) -> Executor:
    """The executor `kind` ("local" or "ray"); `workers`: local processes (default 1), or the CPUs
    of the local Ray cluster started when there is no `address` (a running Ray cluster's), or half
    the tasks kept submitted to a joined one (default: its CPUs)."""
    if kind == "ray":  # it checks its own options
        from navlearn.parallel.ray_cluster import RayExecutor

        return RayExecutor(address, workers)
    check_executor_options(kind, workers, address)
    return LocalExecutor(1 if workers is None else workers)
