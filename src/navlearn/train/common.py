"""Pieces the training scripts share: CLI overrides, resuming, TensorBoard, torch's threads."""

from __future__ import annotations

import csv
import functools
import io
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any, ParamSpec, TypeVar

from navlearn.atomic import write_text
from navlearn.checkpoint import load_torch
from navlearn.errors import ConfigError, InputError

T = TypeVar("T")
R = TypeVar("R")
P = ParamSpec("P")


def on_one_torch_thread(fn: Callable[P, R]) -> Callable[P, R]:
    """`fn` with torch on one thread (the learned DWA's small networks; the shipped models were
    trained so, and a float sum's order follows the thread count), the caller's count restored
    after, so that a training call leaves the rest of a user's program as it was."""

    @functools.wraps(fn)
    def run(*args: P.args, **kwargs: P.kwargs) -> R:
        import torch

        before = torch.get_num_threads()
        torch.set_num_threads(1)
        try:
            return fn(*args, **kwargs)
        finally:
            torch.set_num_threads(before)

    return run


def config_key(config: Any) -> Any:
    """A config dataclass as plain JSON data for the resume checks, each text value that names a
    YAML file (a robot or realism profile) followed by its contents' SHA-256 ("path#sha256:..."):
    the path alone was compared, so a run resumed after its robot file changed reused data and
    weights made with the old one."""
    import json
    from dataclasses import asdict

    from navlearn.evaluation.runner import file_digest

    def keyed(value: Any) -> Any:
        if isinstance(value, dict):
            return {k: keyed(v) for k, v in value.items()}
        if isinstance(value, list):
            return [keyed(v) for v in value]
        if isinstance(value, str) and value.endswith((".yaml", ".yml")) and Path(value).is_file():
            return f"{value}#sha256:{file_digest(value)}"
        return value

    return keyed(json.loads(json.dumps(asdict(config))))


def resume_key(config: Any) -> Any:
    """What a resumed run must share with its checkpoint: `config_key` of the config, all but
    `epochs` (a run may be extended)."""
    return {k: v for k, v in config_key(config).items() if k != "epochs"}


def check_epochs(last: Path, trained: int, epochs: int) -> None:
    """ConfigError unless `epochs` reaches the `trained` epochs the checkpoint `last` holds: a run
    resumed with fewer would be reported as this one, its config.yaml and card saying otherwise."""
    if trained > epochs:
        raise ConfigError(
            f"{last} has trained {trained} epochs, more than --epochs {epochs}; give --epochs {trained} or more, "
            "or use a new folder"
        )


def with_overrides(config: T, **fields: Any) -> T:
    """A copy of a config dataclass with the non-None fields replaced (CLI overrides)."""
    return replace(config, **{k: v for k, v in fields.items() if v is not None})  # type: ignore[type-var]


def load_checkpoint(path: Path, config: dict[str, Any], format: str) -> dict[str, Any]:
    """The torch checkpoint at `path` (a run's last.pt, of `format`), loaded with weights_only=True
    (`navlearn.checkpoint`) and checked to hold the same `config`."""
    try:
        state = load_torch(path, "checkpoint", format)
    except InputError as exc:  # a truncated, foreign or crafted file
        reason = str(exc).removeprefix(f"{path}: ")
        what = reason if reason.startswith("cannot read") else f"cannot read the checkpoint ({reason})"
        raise InputError(f"{path}: {what}; delete it to start over") from None
    if state.get("config") != config:
        changed = ", ".join(differences(state.get("config"), config)[:5])
        raise ConfigError(
            f"{path} was trained with another config (it differs in {changed}; only epochs may change); "
            "use a new folder"
        )
    return state


def differences(old: Any, new: Any, prefix: str = "") -> list[str]:
    """The dotted names of the fields where two configs (as plain dicts) differ."""
    if isinstance(old, dict) and isinstance(new, dict):
        keys = sorted(set(old) | set(new), key=str)
        return [d for k in keys for d in differences(old.get(k), new.get(k), f"{prefix}{k}.")]
    return [] if old == new else [prefix.rstrip(".") or "the config"]


def keep_rows(path: Path, fields: list[str], keep: Callable[[list[str]], bool]) -> None:
    """A run's metrics CSV (header `fields`) rewritten with only its rows that `keep` (the rows of
    the epochs its checkpoint holds: a run killed between the two wrote one more), atomically."""
    rows = []
    if path.is_file():
        try:
            with open(path, newline="") as fh:
                rows = [r for r in list(csv.reader(fh))[1:] if len(r) == len(fields) and _kept(keep, r)]
        except (csv.Error, UnicodeDecodeError) as exc:
            raise InputError(f"{path}: damaged ({exc}); delete it to start its rows anew") from None
    text = io.StringIO()
    csv.writer(text).writerows([fields, *rows])
    write_text(path, text.getvalue())


def _kept(keep: Callable[[list[str]], bool], row: list[str]) -> bool:
    """`keep(row)`, False for a row whose counts are no integers (a torn line)."""
    try:
        return keep(row)
    except ValueError:
        return False


def tensorboard_writer(out: Path) -> Any:
    """A SummaryWriter logging to out/tb when tensorboard is installed, else None."""
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:
        return None
    return SummaryWriter(str(out / "tb"))
