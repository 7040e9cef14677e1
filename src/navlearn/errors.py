"""Exceptions for bad input. Expected navigation outcomes (no path, goal occupied) are data, not
exceptions: see `navlearn.planning.PlanStatus`."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


class NavlearnError(Exception):
    """Base class: the message says what was wrong and where."""


def first_line(exc: BaseException) -> str:
    """The first non-blank line of an exception's message (libraries' errors span several), or
    its type's name when the message is empty."""
    return next((line.strip() for line in str(exc).splitlines() if line.strip()), type(exc).__name__)


def interrupted(exc: BaseException) -> bool:
    """Whether `exc` is a KeyboardInterrupt or was raised while handling one: a Ctrl-C inside a
    numba kernel surfaces as SystemErrors around it, one per compiled frame."""
    seen: set[int] = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__  # type: ignore[assignment]
    return False


class ConfigError(NavlearnError, ValueError):
    """A configuration field is out of range or of the wrong type."""


class MapFormatError(NavlearnError, ValueError):
    """A map file is missing, unreadable or malformed."""


class InputError(NavlearnError, ValueError):
    """An argument has the wrong shape, type or value (e.g. a point that is not two numbers)."""


class WorkerError(NavlearnError, RuntimeError):
    """A worker that holds state which cannot be replayed (a Ray environment actor) was lost; the
    run resumes from its last checkpoint."""


class PluginError(NavlearnError, TypeError):
    """A registered part (a user's planner) breaks the interface navlearn calls it through: a
    factory of another signature, a factory's result without the planner's methods, a `compute`
    or `plan` that returns something else than a Command or a PlanResult."""


@contextmanager
def naming_file(path: str | Path) -> Iterator[None]:
    """Re-raises a NavlearnError from inside with the file's path in front, unless it names it."""
    try:
        yield
    except NavlearnError as exc:
        if str(path) in str(exc):
            raise
        try:
            named = type(exc)(f"{path}: {exc}")
        except TypeError:  # an error class built from other arguments: raised as it is
            raise exc from None
        raise named from None


def require_file(path: Path, what: str, error: type[NavlearnError]) -> None:
    """Raises `error` unless `path` is a file: "WHAT file not found: PATH", or, for a folder,
    "PATH is a folder, not a WHAT file", or, when the file system refuses to look (a name too
    long, a folder that may not be entered), why."""
    try:
        folder, found = path.is_dir(), path.is_file()
    except OSError as exc:
        raise error(f"cannot look for the {what} file {str(path)[:200]} ({exc.strerror})") from None
    if folder:
        hint = f" (its model file: {path / 'best.pt'})" if (path / "best.pt").is_file() else ""
        raise error(f"{path} is a folder, not a {what} file{hint}")
    if not found:
        if path.exists():  # a FIFO or a device
            raise error(f"{path} is not a regular file, so not a {what} file")
        raise error(f"{what} file not found: {path}")
