"""A real Ray cluster for the tests: `ray start --head --block` on 127.0.0.1 with free ports and
its own token and temp folder, started once per session and stopped by its PID (SIGTERM, on
which `ray start --block` stops the GCS, the raylet and the workers it started). Skipped when
ray is not installed, unless NAVLEARN_REQUIRE_RAY=1 (CI), where that fails."""

from __future__ import annotations

import os
import secrets
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO

import pytest

START_TIMEOUT_S = 120.0
START_TRIES = 3


def _cluster_ports(n: int, count: int = 40) -> tuple[list[int], int, int]:
    """n single ports and a range of `count` worker ports, free now on every interface (Ray binds
    some beyond 127.0.0.1) and all distinct: every socket stays bound until all are chosen, so no
    port is handed out twice."""
    for _ in range(50):
        socks: list[socket.socket] = []
        try:
            low = _bind(socks, 0)
            if low + count >= 65535:
                continue
            for port in range(low + 1, low + count):
                _bind(socks, port)
            singles = [_bind(socks, 0) for _ in range(n)]
            return singles, low, low + count - 1
        except OSError:
            continue
        finally:
            for s in socks:
                s.close()
    raise RuntimeError("no free range of worker ports")


def _bind(socks: list[socket.socket], port: int) -> int:
    """Binds a new socket to port (0: any free one) on every interface, keeps it in socks; its port."""
    s = socket.socket()
    socks.append(s)
    s.bind(("0.0.0.0", port))
    return int(s.getsockname()[1])


@pytest.fixture(scope="session")
def ray_installed() -> None:
    """Skips the test when ray is not installed (fails it under NAVLEARN_REQUIRE_RAY=1)."""
    if shutil.which("ray", path=os.path.dirname(sys.executable)) is None:
        if os.environ.get("NAVLEARN_REQUIRE_RAY") == "1":
            pytest.fail("ray is not installed (pip install -e '.[ray]'); NAVLEARN_REQUIRE_RAY=1 needs it")
        pytest.skip("ray is not installed (pip install -e '.[ray]')")


@dataclass
class _Head:
    """A started `ray start --head --block` process, its temp folder, log and GCS address."""

    process: subprocess.Popen[bytes]
    temp: Path
    log: IO[str]
    address: str

    def stop(self) -> None:
        """By its PID: `ray start --block` then stops the processes it started."""
        self.process.terminate()
        try:
            self.process.wait(30)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait(30)
        self.log.close()
        shutil.rmtree(self.temp, ignore_errors=True)


def _start_head(env: dict[str, str]) -> _Head | str:
    """A head on free ports, once its GCS port accepts connections; else why not (its log's tail,
    e.g. a port that another process took between the choice and the bind)."""
    (gcs, node, objects, client, agent, agent_grpc, runtime_env, metrics), low, high = _cluster_ports(8)
    temp = Path(tempfile.mkdtemp(prefix="ray", dir="/tmp"))  # short: Ray's socket paths are limited
    command = [
        os.path.join(os.path.dirname(sys.executable), "ray"),
        "start",
        "--head",
        "--block",
        "--node-ip-address=127.0.0.1",
        f"--port={gcs}",
        f"--node-manager-port={node}",
        f"--object-manager-port={objects}",
        f"--ray-client-server-port={client}",
        f"--dashboard-agent-listen-port={agent}",
        f"--dashboard-agent-grpc-port={agent_grpc}",
        f"--runtime-env-agent-port={runtime_env}",
        f"--metrics-export-port={metrics}",
        f"--min-worker-port={low}",
        f"--max-worker-port={high}",
        "--include-dashboard=false",
        "--num-cpus=2",
        "--object-store-memory=200000000",
        f"--temp-dir={temp}",
        "--disable-usage-stats",
    ]
    log = open(temp / "head.log", "w")  # noqa: SIM115 (open for the cluster's life)
    process = subprocess.Popen(command, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    head = _Head(process, temp, log, f"127.0.0.1:{gcs}")
    deadline = time.monotonic() + START_TIMEOUT_S
    while True:
        if process.poll() is not None:
            why = f"ray start exited {process.returncode}: {(temp / 'head.log').read_text()[-2000:]}"
            head.stop()
            return why
        try:
            socket.create_connection(("127.0.0.1", gcs), timeout=1).close()
            return head
        except OSError:
            if time.monotonic() > deadline:
                why = f"the Ray head did not open {head.address} in {START_TIMEOUT_S} s: "
                why += (temp / "head.log").read_text()[-2000:]
                head.stop()
                return why
            time.sleep(0.5)


@pytest.fixture(scope="session")
def ray_head(ray_installed: None) -> Iterator[_Head]:
    """A running 2-CPU Ray head, its token in this process's environment. A start that fails is
    tried again on other ports, up to START_TRIES times."""
    env = {**os.environ, "RAY_AUTH_TOKEN": secrets.token_hex(32)}
    failures: list[str] = []
    while len(failures) < START_TRIES:
        head = _start_head(env)
        if isinstance(head, _Head):
            break
        failures.append(head)
    else:
        pytest.fail("\n\n".join(failures))
    old_token = os.environ.get("RAY_AUTH_TOKEN")
    os.environ["RAY_AUTH_TOKEN"] = env["RAY_AUTH_TOKEN"]
    try:
        yield head
    finally:
        if old_token is None:
            os.environ.pop("RAY_AUTH_TOKEN", None)
        else:
            os.environ["RAY_AUTH_TOKEN"] = old_token
        head.stop()


@pytest.fixture(scope="session")
def ray_cluster(ray_head: _Head) -> Iterator[str]:
    """The address (127.0.0.1:PORT) of the running Ray head; this process is connected."""
    import ray

    ray.init(address=ray_head.address, log_to_driver=False)
    try:
        yield ray_head.address
    finally:
        ray.shutdown()
