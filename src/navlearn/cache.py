"""navlearn's cache folder: files derived from others (generated kernels, a model's numpy
weights), named by a digest of what they derive from, so a changed source is never served stale
and a missing file is made again."""

from __future__ import annotations

import atexit
import importlib.util
import os
import shutil
import tempfile
from pathlib import Path

_private: dict[str, Path] = {}
"""This process's temporary folder of each kind, where the cache folder cannot be written."""


def cache_dir(kind: str) -> Path:
    """A writable folder `kind` in navlearn's cache folder (`NAVLEARN_CACHE_DIR`, else
    `$XDG_CACHE_HOME/navlearn` or `~/.cache/navlearn`); a private temporary one where that cannot
    be written, one per kind and process, removed when the process exits (its files are then made
    again in every process)."""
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
        if kind not in _private:
            _private[kind] = Path(tempfile.mkdtemp(prefix=f"navlearn-{kind}-"))
            atexit.register(shutil.rmtree, _private[kind], ignore_errors=True)
        return _private[kind]


def module_source(name: str) -> str:
    """The source text of module `name`, found without importing it, for the digest that names
    a cache file; the name itself where no source file is installed."""
    spec = importlib.util.find_spec(name)
    if spec is None or not spec.has_location or not spec.origin or not spec.origin.endswith(".py"):
        return name
    return Path(spec.origin).read_text()


def numba_cache_fallback(package: Path = Path(__file__).parent) -> None:
    """Points numba's disk cache (NUMBA_CACHE_DIR) at `cache_dir("numba")` where numba itself
    would find no writable folder: navlearn's folder read-only and the user's cache folder
    ($XDG_CACHE_HOME or ~/.cache) unwritable, as for a service account without a home on a
    read-only install; there every `cache=True` kernel would fail at import ("no locator
    available"). Leaves a NUMBA_CACHE_DIR the user set. Call before numba is imported; `package`
    is the folder whose sources numba would cache beside them."""
    if "NUMBA_CACHE_DIR" in os.environ or os.access(package, os.W_OK):
        return
    user = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache", "numba")
    try:  # numba's own test of a folder: made, then a temporary file written in it
        user.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=user).close()
    except OSError:
        os.environ["NUMBA_CACHE_DIR"] = str(cache_dir("numba"))
