"""Torch files that run no code on load: tensors, numbers, strings, lists and dicts only.

Every navlearn model file and training checkpoint is written by `save_torch` (state dicts as
plain dicts, a "format" string with its version) and read by `load_torch`, which uses
``torch.load(weights_only=True)``: torch's restricted unpickler refuses any other object, so a
crafted file cannot execute code. Errors are one line and name the file, never torch's text.
"""

from __future__ import annotations

import io
import os
import warnings
from collections import OrderedDict
from pathlib import Path
from typing import Any

from navlearn import inputs
from navlearn.atomic import atomic_path
from navlearn.errors import InputError


def plain(value: Any) -> Any:
    """`value` with every (Ordered)dict as a dict, every tuple as a list, tensors detached on the CPU."""
    import torch

    if isinstance(value, (dict, OrderedDict)):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, torch.Tensor):
        return value.detach().cpu().clone()
    return value


def save_torch(path: str | os.PathLike[str], payload: dict[str, Any]) -> Path:
    """Write `payload` (made `plain`) with torch.save, atomically; returns the path. The file is
    serialised in memory first (navlearn's are a few MB): torch's own writer reported a full
    disk as a RuntimeError ("unexpected pos"), a write of the bytes reports it as the OSError it
    is (`atomic_path` names `path` in it)."""
    import torch

    buffer = io.BytesIO()
    torch.save(plain(payload), buffer)
    with atomic_path(path) as tmp:
        tmp.write_bytes(buffer.getbuffer())
    return Path(path)


MAX_TORCH_FILE_BYTES = 4 << 30
"""Most bytes a torch file's records may hold [bytes] (navlearn's models are 0.1-2 MB, its
training checkpoints a few MB)."""


def load_torch(path: str | os.PathLike[str], what: str, format: str | None = None) -> dict[str, Any]:
    """The dict in the torch file `path` (a `what`, e.g. "neural-planner checkpoint"), loaded
    with weights_only=True; InputError if it is missing, not a torch file, holds anything but
    plain data, is not a dict, or (with `format`) has another "format"."""
    import pickle
    import zipfile

    import torch

    path = Path(path)
    if path.is_dir():
        raise InputError(f"{path} is a folder, not a {what} file")
    if not path.exists():
        raise InputError(f"{path}: no such {what} file")
    try:  # before torch unpacks anything: a few MB of deflated zeros can declare gigabytes
        inputs.check_zip_members(path, MAX_TORCH_FILE_BYTES, stored_only=True)
    except OSError as exc:
        raise InputError(f"{path}: refused the {what}: {exc.strerror}") from None
    unreadable = InputError(f"{path}: cannot read the {what} (not a torch file, or truncated)")
    if not zipfile.is_zipfile(path):  # torch.save writes zip archives; older formats are refused
        raise unreadable
    try:  # torch's reader skips the members' CRC-32: a flipped byte in a weight loaded silently
        with zipfile.ZipFile(path) as archive:
            damaged = archive.testzip()
    except (OSError, zipfile.BadZipFile, EOFError, ValueError):
        raise unreadable from None
    if damaged is not None:
        raise InputError(f"{path}: the {what} is damaged: its member {damaged} fails its CRC-32 check")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # torch's remarks on damaged files: the errors below speak
            payload = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError:  # weights_only refused an object: code, a class, a foreign pickle
        raise InputError(
            f"{path}: refused the {what}: it holds objects other than tensors, numbers, strings, lists and dicts"
        ) from None
    except Exception:  # a truncated or damaged archive
        raise unreadable from None
    if not isinstance(payload, dict):
        raise InputError(f"{path}: not a {what} file (expected a dict, got {type(payload).__name__})")
    if format is not None and payload.get("format") != format:
        raise InputError(f"{path}: not a {what} file (expected format {format!r}, got {payload.get('format')!r})")
    return payload
