"""Named presets: YAML files shipped in the package (`navlearn/data/presets/KIND/NAME.yaml`), each
the fields of one config dataclass that differ from its defaults (kinds: dataset, bc, ppo,
reproduce). A user's YAML file can stand where a preset name is expected, and a `--config FILE`
lays its fields over the preset (nested mappings merged), so a command's whole configuration is
files the user can read and write."""

from __future__ import annotations

from contextlib import nullcontext
from importlib.resources import files
from pathlib import Path
from typing import Any, TypeVar

from navlearn.config import from_dict, read_yaml
from navlearn.errors import ConfigError, naming_file

T = TypeVar("T")


def preset_names(kind: str) -> list[str]:
    """The shipped presets of a kind, sorted."""
    folder = files("navlearn") / "data" / "presets" / kind
    if not folder.is_dir():
        raise ConfigError(f"no presets of kind {kind!r}")
    return sorted(p.name.removesuffix(".yaml") for p in folder.iterdir() if p.name.endswith(".yaml"))


def preset_fields(kind: str, name: str) -> dict[str, Any]:
    """The fields of a shipped preset `name`, or of the YAML file `name` (a path ending in .yaml/.yml)."""
    if Path(name).suffix in (".yaml", ".yml"):
        return _mapping(read_yaml(name), name)
    names = preset_names(kind)
    if name not in names:
        raise ConfigError(f"unknown {kind} preset {name!r}; presets: {', '.join(names)} (or a YAML file)")
    path = files("navlearn") / "data" / "presets" / kind / f"{name}.yaml"
    return _mapping(read_yaml(str(path)), name)


def load_preset(cls: type[T], kind: str, name: str, config: str | Path | None = None) -> T:
    """The config `cls` of preset `name` (see `preset_fields`), with the fields of the YAML file
    `config` laid over it."""
    fields = preset_fields(kind, name)
    if config is not None:
        fields = merge(fields, _mapping(read_yaml(config), str(config)))
    files_given = [str(f) for f in (name, config) if f is not None and Path(f).suffix in (".yaml", ".yml")]
    with naming_file(" over ".join(reversed(files_given))) if files_given else nullcontext():  # the user's files
        return from_dict(cls, fields)


def merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """`base` with `over` laid over it; mappings in both are merged key by key."""
    out = dict(base)
    for key, value in over.items():
        out[key] = merge(out[key], value) if isinstance(out.get(key), dict) and isinstance(value, dict) else value
    return out


def _mapping(values: Any, source: str) -> dict[str, Any]:
    if values is None:
        return {}
    if not isinstance(values, dict):
        raise ConfigError(f"{source}: expected a mapping of config fields, got {type(values).__name__}")
    return values
