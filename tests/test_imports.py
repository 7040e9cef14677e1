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


def test_nothing_imports_ray_unless_asked():
    """The local executor and every module a local job touches leave ray unimported."""
    code = (
        "import sys, navlearn.cli.main, navlearn.experiments.reproduce, navlearn.train.bc, navlearn.parallel; "
        "list(navlearn.parallel.make_executor('local', 2).map(abs, [-1, 2])); "
        "assert 'ray' not in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)
