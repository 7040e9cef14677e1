"""The Ray executor: tasks on a Ray cluster (a running one at `address`, or one started here).

Each task is a Ray task of one CPU with `MAX_RETRIES`: one whose worker process dies (killed,
out of memory, its node lost) is re-run, so the job completes; one that raises is reported and
not re-run (it would raise again). At most `2 * workers` tasks are in flight, so a long job
holds little in the object store, and results come back in completion order. The function, the
items and the results travel pickled (cloudpickle), so tasks and callers get writable arrays, as
with local processes (Ray's zero-copy arrays are read-only, which numba kernels refuse). Every node needs
navlearn (and the files the tasks read, e.g. model files and BARN worlds) at the same paths.
"""

from __future__ import annotations

import signal
import socket
import threading
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Any, TypeVar

from navlearn.errors import ConfigError, first_line
from navlearn.parallel.base import Done, Executor, call, check_executor_options

if TYPE_CHECKING:
    from stable_baselines3.common.vec_env import VecEnv

T = TypeVar("T")
R = TypeVar("R")
MAX_RETRIES = 3
"""Re-runs of a task whose worker died (Ray's `max_retries`)."""
CONNECT_TIMEOUT_S = 5.0
"""How long to wait for a cluster's address to answer [s]."""


def import_ray() -> Any:
    """The ray module, or a ConfigError saying how to install it."""
    try:
        import ray
    except ImportError:
        raise ConfigError("--executor ray needs Ray: pip install 'navlearn[ray]'") from None
    return ray


def check_address(address: str) -> None:
    """ConfigError unless `address` is HOST:PORT and something listens there ("auto" and
    ray:// client addresses are left to Ray)."""
    if address == "auto" or address.startswith("ray://"):
        return
    host, sep, port = address.rpartition(":")
    if not sep or not host or not port.isdigit():
        raise ConfigError(f"--ray-address {address!r}: expected HOST:PORT of a Ray head node (its GCS port)")
    try:
        socket.create_connection((host, int(port)), timeout=CONNECT_TIMEOUT_S).close()
    except OSError as exc:
        raise ConfigError(
            f"--ray-address {address}: no Ray cluster answers there ({exc.strerror or exc}); "
            "start one with `ray start --head` or check the address"
        ) from None


def call_pickled(fn: bytes, index: int, item: bytes) -> bytes:
    """`call` on a pickled function and item; its Done pickled."""
    from ray import cloudpickle

    return cloudpickle.dumps(call(cloudpickle.loads(fn), index, cloudpickle.loads(item)))


class RayExecutor(Executor):
    """Tasks on a Ray cluster: the one this process is already connected to, the one at
    `address`, or (no address) a local one of `workers` CPUs started here and stopped by `close`
    (a new one: not a cluster named by RAY_ADDRESS or the machine's latest `ray start`, which
    Ray's default would join)."""

    def __init__(self, address: str | None = None, workers: int | None = None) -> None:
        check_executor_options("ray", workers)
        self.ray = import_ray()
        self.started = not self.ray.is_initialized()
        if self.started:
            if address:
                check_address(address)
            on_term = signal.getsignal(signal.SIGTERM)
            try:
                self.ray.init(
                    address=address or "local", num_cpus=None if address else workers, include_dashboard=False
                )
            except (ConnectionError, RuntimeError, ValueError, self.ray.exceptions.RayError) as exc:
                where = f"--ray-address {address}: cannot join the Ray cluster" if address else "cannot start Ray"
                raise ConfigError(f"{where} ({exc})") from None
            if threading.current_thread() is threading.main_thread():  # ray.init took SIGTERM (a core dump)
                signal.signal(signal.SIGTERM, on_term)  # the CLI's: stop as at Ctrl-C, closing Ray
        self.workers = workers or max(1, int(self.ray.cluster_resources().get("CPU", 1)))
        self.task = self.ray.remote(num_cpus=1, max_retries=MAX_RETRIES)(call_pickled)

    def _run(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[Done[R]]:
        ray = self.ray
        dumps, loads = ray.cloudpickle.dumps, ray.cloudpickle.loads
        fn_ref = ray.put(dumps(fn))  # shipped once, not with every task
        pending: dict[Any, int] = {}
        queued = iter(range(len(items)))
        for index in queued:
            pending[self.task.remote(fn_ref, index, dumps(items[index]))] = index
            if len(pending) >= 2 * self.workers:
                break
        try:
            while pending:
                [ref], _ = ray.wait(list(pending), num_returns=1)
                index = pending.pop(ref)
                try:
                    yield loads(ray.get(ref))
                except ray.exceptions.RayError as exc:  # the worker died MAX_RETRIES + 1 times
                    yield Done(index, error=f"{type(exc).__name__}: {first_line(exc)}")
                following = next(queued, None)
                if following is not None:
                    pending[self.task.remote(fn_ref, following, dumps(items[following]))] = following
        finally:  # the caller stopped early: the rest is not wanted
            for ref in pending:
                ray.cancel(ref)

    def vec_env(self, env_fns: list[Callable[[], Any]]) -> VecEnv:
        """A RayVecEnv: the environments spread over `workers` actors."""
        from navlearn.parallel.ray_vec_env import RayVecEnv

        return RayVecEnv(env_fns, self.workers)

    def close(self) -> None:
        """Stop the local cluster this executor started (a joined one is left running)."""
        if self.started and self.ray.is_initialized():
            self.ray.shutdown()
