"""The `navlearn` console script: the CLI (`navlearn.cli.main`, about a second of imports) is
imported inside the handler of Ctrl-C, so that an interrupt while it loads prints the one line
and exit status of an interrupt later on, not a traceback. SIGTERM (what `timeout`, SLURM and
`docker stop` send) stops a command as Ctrl-C does: its worker processes stopped, what it wrote
kept; it exits 143."""

from __future__ import annotations

import signal
import sys
import threading
from types import FrameType

EXIT_INTERRUPTED = 130
"""Exit status after Ctrl-C (128 + SIGINT, as a shell reports it)."""

EXIT_TERMINATED = 143
"""Exit status after SIGTERM (128 + SIGTERM)."""

TERMINATED = threading.Event()
"""Set once SIGTERM arrived: the interrupt that follows is its."""


def _terminate(signum: int, frame: FrameType | None) -> None:
    """SIGTERM's handler: a KeyboardInterrupt in the main thread, as Ctrl-C raises."""
    TERMINATED.set()
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    """Run the command line (`argv`, default the process's arguments; the console script's and
    `python -m navlearn.ros`'s entry); Ctrl-C (or SIGTERM) during its imports exits 130 (143) with
    one line."""
    signal.signal(signal.SIGTERM, _terminate)
    try:
        from navlearn.cli.main import main as run
    except KeyboardInterrupt:
        terminated = TERMINATED.is_set()
        print(f"navlearn: {'terminated' if terminated else 'interrupted'} (starting)", file=sys.stderr)
        return EXIT_TERMINATED if terminated else EXIT_INTERRUPTED
    return run(argv)
