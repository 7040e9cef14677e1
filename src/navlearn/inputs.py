"""Reading the files a user hands navlearn: regular files only (a FIFO would block the reader
forever, a device would never end), and no more bytes than a bound (a config of gigabytes, or
/dev/zero behind a symlink, would fill the memory before any check ran).

`open_regular` opens without blocking, checks what was opened, and only then reads; its errors
are OSErrors naming the path, which the CLI prints in one line.
"""

from __future__ import annotations

import errno
import os
import stat
import zipfile
from pathlib import Path
from typing import BinaryIO

MAX_TEXT_BYTES = 1 << 20
"""Most bytes of a YAML or JSON file read in one piece [bytes] (1 MiB: configs, scenarios, map
YAMLs and run records are kilobytes; pure-Python YAML needs about 12 s and 450 MB for 1 MiB)."""

_KINDS = ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISSOCK, "a socket"))


def open_regular(path: str | os.PathLike[str]) -> BinaryIO:
    """`path` opened for binary reading if it is a regular file (symlinks followed); an OSError
    naming `path` and what it is otherwise (a folder, a FIFO, a device)."""
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)  # a FIFO opens at once instead of waiting for a writer
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            kind = next((name for test, name in _KINDS if test(mode)), "a device")
            raise OSError(errno.EINVAL, f"{kind}, not a regular file", str(path))
        os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_bytes(path: str | os.PathLike[str], limit: int) -> bytes:
    """The bytes of the regular file `path`; an OSError (EFBIG) naming it if it holds more than
    `limit` [bytes]."""
    chunks, total = [], 0
    with open_regular(path) as fh:  # in pieces: read(n) would reserve n bytes at once
        while total <= limit and (chunk := fh.read(min(1 << 20, limit + 1 - total))):
            chunks.append(chunk)
            total += len(chunk)
    if total > limit:
        raise OSError(errno.EFBIG, f"larger than {_size(limit)}, the most read here", str(path))
    return b"".join(chunks)


def read_text(path: str | os.PathLike[str], limit: int = MAX_TEXT_BYTES) -> str:
    """`read_bytes` decoded as UTF-8 (UnicodeDecodeError if it is not)."""
    return read_bytes(path, limit).decode("utf-8")


def record_lines(path: str | os.PathLike[str]) -> list[str]:
    """The lines of a record file navlearn appends to (runs.jsonl, pairs.jsonl), a regular file
    read whole; bytes that are not UTF-8 are replaced, so such a line fails its reader's parse and
    is dropped, not the whole file."""
    with open_regular(path) as fh:
        return fh.read().decode("utf-8", "replace").splitlines()


MAX_ZIP_RATIO = 50
"""Most a zip archive may unpack to per byte of its own, beyond `check_zip_members`' limit (real
data deflates 2-20x; a few MB of deflated zeros declare gigabytes, ~1000x)."""


def check_zip_members(path: str | Path, limit: int, stored_only: bool = False) -> None:
    """An OSError (EFBIG) naming `path` if the zip archive's members would unpack to more than
    `limit` bytes in all (their declared sizes) and to more than MAX_ZIP_RATIO times the
    archive's size: a bomb, not a large archive; or, with `stored_only`, if any member is
    compressed (torch.save stores its records, so the file's own size bounds what loading it
    allocates). A file that is not a zip archive is left to the reader's own error."""
    try:
        with open_regular(path) as fh, zipfile.ZipFile(fh) as archive:
            members, size = archive.infolist(), os.fstat(fh.fileno()).st_size
    except (zipfile.BadZipFile, ValueError):  # not a zip, or one with undecodable member names
        return
    if stored_only and any(m.compress_type != zipfile.ZIP_STORED for m in members):
        raise OSError(errno.EINVAL, "a compressed record (torch.save writes none)", str(path))
    declared = sum(m.file_size for m in members)
    if declared > max(limit, MAX_ZIP_RATIO * size):
        raise OSError(
            errno.EFBIG, f"its members unpack to over {_size(limit)}, {declared // size}x its size", str(path)
        )


def _size(n: int) -> str:
    return f"{n / 2**30:g} GiB" if n >= 2**30 else f"{n / 2**20:g} MiB"
