"""Fixtures for the ROS tests: a real roscore on a free loopback port, this process as a rospy
node, and the navlearn nodes as subprocesses, each stopped by its PID.

Where rospy or rosbags is missing these tests skip, except when NAVLEARN_REQUIRE_ROS=1 (as
`.ci/run` sets it): then a missing one fails them.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

REQUIRE_ROS = os.environ.get("NAVLEARN_REQUIRE_ROS") == "1"


def require(module: str) -> Any:
    """Import `module`; skip the test where it is missing, unless CI requires it."""
    if REQUIRE_ROS:
        return __import__(module)
    return pytest.importorskip(module)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def stop(proc: subprocess.Popen, timeout: float = 10.0) -> None:
    """SIGINT (rospy's shutdown) to the process by its PID, then SIGKILL if it lingers."""
    if proc.poll() is None:
        os.kill(proc.pid, signal.SIGINT)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait(timeout)


def wait_for(condition: Callable[[], bool], timeout: float, what: str, interval: float = 0.05) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(interval)


@pytest.fixture(scope="session")
def ros_env(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, str]]:
    """A roscore on 127.0.0.1 at a free port; yields the environment that points nodes at it."""
    require("rospy")
    home = tmp_path_factory.mktemp("ros_home")
    port = free_port()
    env = dict(os.environ)
    env.update(ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_IP="127.0.0.1", ROS_HOME=str(home), ROS_LOG_DIR=str(home))
    env.pop("ROS_HOSTNAME", None)
    log = open(home / "roscore.log", "w")  # noqa: SIM115 - open for the life of the roscore
    core = subprocess.Popen(["roscore", "-p", str(port)], env=env, stdout=log, stderr=subprocess.STDOUT)
    try:

        def up() -> bool:
            if core.poll() is not None:
                raise AssertionError(f"roscore exited: {(home / 'roscore.log').read_text()}")
            with socket.socket() as s:
                return s.connect_ex(("127.0.0.1", port)) == 0

        wait_for(up, 30, "roscore")
        os.environ.update({k: env[k] for k in ("ROS_MASTER_URI", "ROS_IP", "ROS_HOME", "ROS_LOG_DIR")})
        yield env
    finally:
        stop(core, 20)
        log.close()


@pytest.fixture(scope="session")
def rospy_node(ros_env: dict[str, str]) -> Any:
    """This test process as a rospy node (wall clock)."""
    import rospy

    rospy.init_node("navlearn_test", anonymous=True, disable_signals=True)
    yield rospy
    rospy.signal_shutdown("tests done")


@pytest.fixture
def launch(ros_env: dict[str, str], tmp_path: Path) -> Iterator[Callable[..., subprocess.Popen]]:
    """Start `python -m navlearn.ros ARGS...`; every process started is stopped afterwards."""
    procs: list[subprocess.Popen] = []

    def start(*args: str) -> subprocess.Popen:
        out = open(tmp_path / f"proc{len(procs)}.log", "w")  # noqa: SIM115 - closed with the process
        proc = subprocess.Popen(
            [sys.executable, "-m", "navlearn.ros", *args], env=ros_env, stdout=out, stderr=subprocess.STDOUT
        )
        proc.log_path = out.name
        procs.append(proc)
        return proc

    yield start
    for proc in reversed(procs):
        stop(proc)


class Recorder:
    """Subscribe to a topic and keep (monotonic time, message) of everything received."""

    def __init__(self, rospy: Any, topic: str, msg_type: Any) -> None:
        self.lock = threading.Lock()
        self.items: list[tuple[float, Any]] = []
        self.sub = rospy.Subscriber(topic, msg_type, self._on, queue_size=100)

    def _on(self, msg: Any) -> None:
        with self.lock:
            self.items.append((time.monotonic(), msg))

    def messages(self, since: float = 0.0) -> list[Any]:
        with self.lock:
            return [m for t, m in self.items if t >= since]

    def close(self) -> None:
        self.sub.unregister()
