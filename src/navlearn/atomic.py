"""Atomic file writes: write a temporary file beside the target, rename it onto the target on
success, remove it on failure. An interrupted run leaves either the old file or the new one,
never half of one; a temporary file that a killed process (SIGKILL: no cleanup ran) left beside
the target goes at the target's next write, once it is STALE_TEMP_S old."""

from __future__ import annotations

import errno
import glob
import os
import shutil
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

STALE_TEMP_S = 3600.0
"""Age after which a temporary file of a target is taken as left by a killed writer [s] (navlearn's
writes take seconds; a younger one may be another process's write in progress)."""


@contextmanager
def atomic_path(target: str | os.PathLike[str], suffix: str = ".tmp") -> Iterator[Path]:
    """A temporary path beside `target` (ending in `suffix`, for writers that pick the format
    from the extension), renamed onto `target` when the block succeeds. An OSError of the
    temporary file (a full disk: no file named, or the temporary one) is raised naming `target`,
    the file the user knows."""
    target = Path(target)
    if target.is_dir():  # else the rename's error would name the temporary file
        raise IsADirectoryError(errno.EISDIR, "a folder is in the way of the file to write", str(target))
    target.parent.mkdir(parents=True, exist_ok=True)
    _remove_stale_temporaries(target, suffix)
    try:
        fd, name = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=suffix)
    except OSError as exc:
        raise _naming(exc, target) from None
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        if tmp.exists():  # mkstemp makes it owner-only; give it the permissions open() would
            os.chmod(tmp, 0o666 & ~_umask())
        tmp.replace(target)
    except OSError as exc:
        if exc.errno is None or exc.filename not in (None, name):  # not the temporary file's: as it is
            raise
        raise _naming(exc, target) from None
    finally:
        tmp.unlink(missing_ok=True)


def _naming(exc: OSError, target: Path) -> OSError:
    """`exc` naming `target` (its message would name the temporary file, or none)."""
    return type(exc)(exc.errno, exc.strerror, str(target))


def _remove_stale_temporaries(target: Path, suffix: str) -> None:
    """Remove the temporary files of `target` (`atomic_path`'s names) older than STALE_TEMP_S."""
    now = time.time()
    for stale in target.parent.glob(f".{glob.escape(target.name)}.*{glob.escape(suffix)}"):
        try:
            if now - stale.stat().st_mtime > STALE_TEMP_S:
                stale.unlink()
        except OSError:  # gone meanwhile, or not ours to remove
            continue


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(target: str | os.PathLike[str], text: str) -> Path:
    """Write `text` to `target` atomically."""
    with atomic_path(target) as tmp:
        tmp.write_text(text)
    return Path(target)


def write_bytes(target: str | os.PathLike[str], data: bytes) -> Path:
    """Write `data` to `target` atomically."""
    with atomic_path(target) as tmp:
        tmp.write_bytes(data)
    return Path(target)


def append_line(target: str | os.PathLike[str], line: str) -> None:
    """Append `line` and a newline to `target` (made if missing) in one `write` on an O_APPEND
    descriptor, so that the lines of processes appending at once do not mix, and on disk when
    this returns: a record of a long job that an interrupt keeps (a kill leaves at most a torn
    last line, which the readers skip)."""
    data = (line + "\n").encode()
    fd = os.open(target, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
    try:
        if os.write(fd, data) != len(data):
            raise OSError(errno.ENOSPC, "a line was written in part (is the disk full?)", str(target))
        os.fsync(fd)
    finally:
        os.close(fd)


@contextmanager
def atomic_directory(target: str | os.PathLike[str]) -> Iterator[Path]:
    """A path of the same name as `target` inside a temporary folder beside it, for a writer that
    makes a folder (a ROS 2 bag names its files after it), renamed onto `target` when the block
    succeeds; removed when it fails. `target` must not exist (FileExistsError)."""
    target = Path(target)
    if target.exists():
        raise FileExistsError(errno.EEXIST, "already exists", str(target))
    target.parent.mkdir(parents=True, exist_ok=True)
    try:
        parent = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}."))
    except OSError as exc:  # as in atomic_path: name the target
        raise type(exc)(exc.errno, exc.strerror, str(target)) from None
    try:
        yield parent / target.name
        (parent / target.name).rename(target)
    finally:
        shutil.rmtree(parent, ignore_errors=True)
