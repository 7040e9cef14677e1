"""navlearn's cache folder: files derived from others (generated kernels, a model's numpy
weights), named by a digest of what they derive from, so a changed source is never served stale
and a missing file is made again."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def cache_dir(kind: str) -> Path:
    """A writable folder `kind` in navlearn's cache folder (`NAVLEARN_CACHE_DIR`, else
    `$XDG_CACHE_HOME/navlearn` or `~/.cache/navlearn`); a private temporary one where that cannot
    be written (its files are then made again in every process)."""
    base = os.environ.get("NAVLEARN_CACHE_DIR") or Path(
        os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache", "navlearn"
    )
    folder = Path(base) / kind
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / f".probe-{os.getpid()}"
        probe.touch()
        probe.unlink()
        return folder
    except OSError:
        return Path(tempfile.mkdtemp(prefix=f"navlearn-{kind}-"))
