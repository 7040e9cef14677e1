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
from pathlib import Path

import pytest

START_TIMEOUT_S = 120.0


def _cluster_ports(n: int, count: int = 40) -> tuple[list[int], int, int]:
    """n single ports and a range of `count` worker ports on 127.0.0.1, all free now and all
    distinct: every socket stays bound until all are chosen, so no port is handed out twice."""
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
    """Binds a new socket to 127.0.0.1:port (0: any free one), keeps it in socks; its port."""
    s = socket.socket()
    socks.append(s)
    s.bind(("127.0.0.1", port))
    return int(s.getsockname()[1])


@pytest.fixture(scope="session")
def ray_installed() -> None:
    """Skips the test when ray is not installed (fails it under NAVLEARN_REQUIRE_RAY=1)."""
    if shutil.which("ray", path=os.path.dirname(sys.executable)) is None:
        if os.environ.get("NAVLEARN_REQUIRE_RAY") == "1":
            pytest.fail("ray is not installed (pip install -e '.[ray]'); NAVLEARN_REQUIRE_RAY=1 needs it")
        pytest.skip("ray is not installed (pip install -e '.[ray]')")


@pytest.fixture(scope="session")
def ray_cluster(ray_installed: None) -> Iterator[str]:
    """The address (127.0.0.1:PORT) of a running 2-CPU Ray cluster; this process is connected."""
    import ray

    (gcs, node, objects, client, agent, agent_grpc, runtime_env, metrics), low, high = _cluster_ports(8)
    temp = Path(tempfile.mkdtemp(prefix="ray", dir="/tmp"))  # short: Ray's socket paths are limited
    env = {**os.environ, "RAY_AUTH_TOKEN": secrets.token_hex(32)}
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
    head = subprocess.Popen(command, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    address = f"127.0.0.1:{gcs}"
    old_token = os.environ.get("RAY_AUTH_TOKEN")
    os.environ["RAY_AUTH_TOKEN"] = env["RAY_AUTH_TOKEN"]
    try:
        deadline = time.monotonic() + START_TIMEOUT_S
        while True:
            if head.poll() is not None:
                pytest.fail(f"ray start exited {head.returncode}: {(temp / 'head.log').read_text()[-2000:]}")
            try:
                socket.create_connection(("127.0.0.1", gcs), timeout=1).close()
                break
            except OSError:
                if time.monotonic() > deadline:
                    pytest.fail(f"the Ray head did not open {address} in {START_TIMEOUT_S} s")
                time.sleep(0.5)
        ray.init(address=address, log_to_driver=False)
        yield address
    finally:
        ray.shutdown()
        if old_token is None:
            os.environ.pop("RAY_AUTH_TOKEN", None)
        else:
            os.environ["RAY_AUTH_TOKEN"] = old_token
        head.terminate()  # by its PID: ray start --block then stops the processes it started
        try:
            head.wait(30)
        except subprocess.TimeoutExpired:
            head.kill()
            head.wait(30)
        log.close()
        shutil.rmtree(temp, ignore_errors=True)
