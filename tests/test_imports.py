"""The classical stack imports neither torch nor gymnasium (DESIGN.md); nothing imports ray unless asked."""

import subprocess
import sys

import pytest

CHECKS = {
    "torch_gymnasium": (
        "import sys, navlearn.maps, navlearn.planning, navlearn.control.dwa, navlearn.sim.episode, "
        "navlearn.evaluation.runner, navlearn.cli.main; "
        "bad = [m for m in ('torch', 'gymnasium') if m in sys.modules]; assert not bad, bad"
    ),
    "ray": (  # the local executor and every module a local job touches
        "import sys, navlearn.cli.main, navlearn.experiments.reproduce, navlearn.train.bc, navlearn.parallel; "
        "list(navlearn.parallel.make_executor('local', 2).map(abs, [-1, 2])); "
        "assert 'ray' not in sys.modules"
    ),
}


@pytest.mark.parametrize("check", list(CHECKS))
def test_modules_are_imported_only_when_asked(check: str) -> None:
    subprocess.run([sys.executable, "-c", CHECKS[check]], check=True, timeout=120)
