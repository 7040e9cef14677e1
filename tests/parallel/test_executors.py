"""The executor abstraction without a cluster: order, failures, bad input."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from navlearn.errors import ConfigError
from navlearn.parallel import LocalExecutor, TasksFailed, make_executor


def _inverse(x: int) -> float:
    return 1 / x


@pytest.mark.parametrize("workers", [1, 2])
def test_local_executor_yields_every_index_once(workers: int) -> None:
    items = [1, 2, 4, 5, 8]
    got = dict(LocalExecutor(workers).map(_inverse, items))
    assert got == {i: 1 / x for i, x in enumerate(items)}


@pytest.mark.parametrize("workers", [1, 2])
def test_a_failed_task_is_named_and_the_others_are_kept(workers: int) -> None:
    items = [1, 0, 2]
    kept = {}
    with pytest.raises(TasksFailed, match=r"1 of 3 tasks failed .*item 0: ZeroDivisionError") as info:
        for index, value in LocalExecutor(workers).map(_inverse, items, name=lambda x: f"item {x}"):
            kept[index] = value
    assert kept == {0: 1.0, 2: 0.5}
    assert [f.name for f in info.value.failures] == ["item 0"]


def _ignores_ctrl_c(_: int) -> bool:
    import signal

    return signal.getsignal(signal.SIGINT) == signal.SIG_IGN


def test_local_workers_ignore_ctrl_c_and_this_process_keeps_its_handler() -> None:
    """Ctrl-C reaches every process of the terminal's group: this one stops the pool and prints
    one line; a worker that took it too printed its own traceback."""
    import signal

    before = signal.getsignal(signal.SIGINT)
    assert dict(LocalExecutor(2).map(_ignores_ctrl_c, [0, 1])) == {0: True, 1: True}
    assert signal.getsignal(signal.SIGINT) is before and before != signal.SIG_IGN


def test_bad_executor_options_are_refused() -> None:
    with pytest.raises(ConfigError, match="--executor must be one of"):
        make_executor("dask")
    with pytest.raises(ConfigError, match="--ray-address goes with --executor ray"):
        make_executor("local", address="127.0.0.1:6379")
    with pytest.raises(ConfigError, match="--workers must be 1..256 .local processes., got"):
        make_executor("local", 0)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (["--executor", "ray", "--ray-address", "127.0.0.1:1"], "no Ray cluster answers there"),
        (["--workers", "0"], "--workers must be 1..256"),
        (["--executor", "ray", "--workers", "0"], "--workers must be >= 1, got 0"),
    ],
)
def test_refused_executor_options_leave_no_output_folder(options, message, tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    """The folder was taken first: a later command of another kind was refused there."""
    from navlearn.cli.main import main

    for command in (
        ["evaluate", "local", "--suite", "static"],
        ["evaluate", "global", "--family", "open", "--n-maps", "1"],
    ):
        assert (
            main(
                [
                    *command,
                    "--runs" if command[1] == "local" else "--pairs",
                    "1",
                    *options,
                    "--out",
                    str(tmp_path / "x"),
                ]
            )
            == 2
        )
        assert message in capsys.readouterr().err and not (tmp_path / "x").exists()


def test_ray_asked_for_but_not_installed(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    with pytest.raises(ConfigError, match=r"--executor ray needs Ray: pip install 'navlearn\[ray\]'"):
        make_executor("ray")


def test_unreachable_ray_address_names_it() -> None:
    pytest.importorskip("ray")
    from navlearn.parallel.ray_cluster import check_address

    with pytest.raises(ConfigError, match=r"--ray-address 127\.0\.0\.1:1: no Ray cluster answers there"):
        check_address("127.0.0.1:1")
    with pytest.raises(ConfigError, match="expected HOST:PORT"):
        check_address("headnode")


def test_workers_end_once_the_command_that_started_them_is_killed(tmp_path: Path) -> None:
    """SIGKILL reaches no handler: the workers of a killed command ran on and kept writing."""
    import signal
    import subprocess
    import sys
    import time

    code = "import time\nfrom navlearn.parallel import LocalExecutor\nlist(LocalExecutor(2).map(time.sleep, [60, 60]))"
    parent = subprocess.Popen([sys.executable, "-c", code])
    try:
        deadline = time.monotonic() + 60
        workers: list[int] = []
        while len(workers) < 3 and time.monotonic() < deadline:  # two workers and spawn's resource tracker
            out = subprocess.run(["pgrep", "-P", str(parent.pid)], capture_output=True, text=True).stdout
            workers = [int(p) for p in out.split()]
            time.sleep(0.2)
        time.sleep(3.0)  # imported, at their task
        parent.send_signal(signal.SIGKILL)
        parent.wait(timeout=10)
        deadline = time.monotonic() + 20
        while any(Path(f"/proc/{p}").exists() and "Z" not in _state(p) for p in workers):
            assert time.monotonic() < deadline, "a worker outlived its killed parent"
            time.sleep(0.2)
    finally:
        parent.kill()


def _state(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0]
    except OSError:
        return "Z"


def _local_planner_target(name: str) -> str:
    from navlearn.registry import LOCAL_PLANNERS

    return str(LOCAL_PLANNERS.entry(name).target)


def test_what_this_process_registered_reaches_the_workers() -> None:
    from navlearn.registry import LOCAL_PLANNERS

    teacher = LOCAL_PLANNERS.entry("teacher")
    LOCAL_PLANNERS.register("dwa_registered_here", "navlearn.control.dwa.planner:dwa_planner")
    LOCAL_PLANNERS.register("teacher", "navlearn.control.dwa.planner:dwa_planner", replace=True)  # replaced here
    try:
        got = dict(LocalExecutor(2).map(_local_planner_target, ["dwa_registered_here", "teacher"]))
    finally:
        LOCAL_PLANNERS.unregister("dwa_registered_here")
        LOCAL_PLANNERS.register("teacher", teacher.target, teacher.description, replace=True)
    assert got == {0: "navlearn.control.dwa.planner:dwa_planner", 1: "navlearn.control.dwa.planner:dwa_planner"}
