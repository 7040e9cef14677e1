"""The `navlearn` console script: the CLI (`navlearn.cli.main`, about a second of imports) is
imported inside the handler of Ctrl-C, so that an interrupt while it loads prints the one line
and exit status of an interrupt later on, not a traceback."""

from __future__ import annotations

import sys

EXIT_INTERRUPTED = 130
"""Exit status after Ctrl-C (128 + SIGINT, as a shell reports it)."""


def main() -> int:
    """Run the command line; Ctrl-C during its imports exits 130 with one line."""
    try:
        from navlearn.cli.main import main as run
    except KeyboardInterrupt:
        print("navlearn: interrupted (starting)", file=sys.stderr)
        return EXIT_INTERRUPTED
    return run()
