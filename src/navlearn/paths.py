"""Safe output file names: text from a data file (a scenario's name, a map's) never steers a
write outside the folder the user named."""

from __future__ import annotations

import os
import re
import tempfile
from pathlib import Path

from navlearn import inputs
from navlearn.atomic import write_text
from navlearn.errors import InputError

MAX_NAME = 120
"""Longest name kept [characters] (file systems allow 255 bytes)."""
_UNSAFE = re.compile(r"[^A-Za-z0-9_.=+-]+|\.{2,}")


def safe_name(text: str) -> str:
    """`text` as one file-name component: runs of anything but ASCII letters, digits and
    `_ . = + -`, and runs of dots, become one "_"; leading dots are dropped (no hidden files); at
    most MAX_NAME characters; "_" when nothing is left."""
    name = re.sub("_+", "_", _UNSAFE.sub("_", str(text))).lstrip(".")[:MAX_NAME]
    return name or "_"


def output_file(folder: str | Path, name: str, suffix: str = "") -> Path:
    """folder / (safe_name(name) + suffix): a path directly inside `folder`."""
    return Path(folder) / f"{safe_name(name)}{suffix}"


def check_writable_folder(folder: str | os.PathLike[str]) -> Path:
    """Make `folder` (and its parents) and write a probe file in it, before a long job writes
    there at its end; the OSError names `folder`."""
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise type(exc)(exc.errno, f"{exc.strerror} (cannot write in the folder)", str(folder)) from None
    return folder


def check_output(path: str | os.PathLike[str], overwrite: bool) -> Path:
    """`path` as a Path for a file about to be written; InputError naming it if a folder is
    there, or anything is there and not `overwrite`."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{path} is a folder; name the output file")
    if not overwrite and (path.exists() or path.is_symlink()):
        raise InputError(f"{path} already exists; remove it or choose another output path")
    return path


RUN_MARKER = ".navlearn-run"
"""File in an output folder naming the command whose run it holds (`claim_folder`)."""
RUN_SIGNS = (
    ("train ppo", ("last.zip", "validation.csv")),
    ("train bc", ("data_train.npz", "data_meta.npz")),
    ("data global", ("meta.json",)),
    ("evaluate local", ("runs.jsonl",)),
    ("evaluate global", ("pairs.jsonl",)),
    ("train global", ("last.pt", "best.pt")),
    ("reproduce", ("global_data", "local_eval")),
    ("demo", ("report.html",)),
)
"""The files that tell a folder's run where it has no `RUN_MARKER` (made before it), in order."""


def check_folder(folder: str | os.PathLike[str], command: str) -> Path:
    """`folder` as a Path, unless it holds another command's run than `command` ("train bc",
    "evaluate local", ...): its `RUN_MARKER`, else its files (`RUN_SIGNS`), whose files this one
    would overwrite (`train ppo --out` of the BC run it fine-tunes replaced that run's best.pt):
    then InputError."""
    folder = Path(folder)
    marker = folder / RUN_MARKER
    try:
        held = inputs.read_text(marker, 200).strip() if marker.is_file() else ""
    except (OSError, UnicodeDecodeError):  # another file of that name: the run's files tell
        held = ""
    if not held and folder.is_dir():
        held = next((kind for kind, names in RUN_SIGNS if any((folder / n).exists() for n in names)), "")
    if held and held != command:
        raise InputError(
            f"{folder} holds a `navlearn {held}` run, whose files `navlearn {command}` would overwrite; "
            "use a new folder"
        )
    return folder


def claim_folder(folder: str | os.PathLike[str], command: str) -> Path:
    """Make `folder` the output folder of `command` (`check_folder` first): made and marked."""
    folder = check_folder(folder, command)
    folder.mkdir(parents=True, exist_ok=True)
    if not (folder / RUN_MARKER).is_file():
        write_text(folder / RUN_MARKER, command + "\n")
    return folder
