"""The classical stack imports neither torch nor gymnasium (DESIGN.md)."""

import subprocess
import sys


def test_classical_stack_does_not_import_torch_or_gymnasium():
    code = (
        "import sys, navlearn.maps, navlearn.planning, navlearn.control.dwa, navlearn.sim.episode, "
        "navlearn.evaluation.runner, navlearn.cli.main; "
        "bad = [m for m in ('torch', 'gymnasium') if m in sys.modules]; assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)
