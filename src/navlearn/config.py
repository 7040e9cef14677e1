"""Frozen-dataclass configuration helpers: range checks at construction and loading from YAML."""

from __future__ import annotations

import dataclasses
import math
import numbers
import re
import types
import typing
from collections.abc import Hashable
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import yaml

from navlearn import inputs
from navlearn.errors import ConfigError, NavlearnError, first_line, naming_file

T = TypeVar("T")
MAX_SEED = 2**32 - 1
"""The largest seed: numpy's legacy seeding, SB3's and gymnasium's take 32-bit seeds."""


def check_range(
    owner: str,
    name: str,
    value: float,
    low: float | None = None,
    high: float | None = None,
    *,
    low_open: bool = False,
    integer: bool = False,
) -> None:
    """Raise ConfigError unless value is a finite number (numpy's too, not a bool) with low <=
    value <= high (low < value when low_open), and with `integer` a whole one (2.0 passes). inf is
    refused even without a bound: no navlearn setting means anything at infinity, and inf in
    arithmetic gives NaN (inf x 0) or a false result."""
    if not isinstance(value, numbers.Real) or isinstance(value, bool) or value != value:
        raise ConfigError(f"{owner}.{name} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ConfigError(f"{owner}.{name} must be finite, got {value}")
    if low is not None and (value <= low if low_open else value < low):
        bound = f"> {low}" if low_open else f">= {low}"
        raise ConfigError(f"{owner}.{name} must be {bound}, got {value}")
    if high is not None and value > high:
        raise ConfigError(f"{owner}.{name} must be <= {high}, got {value}")
    if integer and value != int(value):
        raise ConfigError(f"{owner}.{name} must be an integer, got {value}")


def finite_number(value: object) -> bool:
    """Whether `value` is a finite Python or numpy number, not a bool (cheap: the navigation loop
    asks it of every command, where `fits` would cost more)."""
    return (
        isinstance(value, float | int | np.floating | np.integer)
        and not isinstance(value, bool)
        and math.isfinite(value)
    )


def check_finite(owner: str, config: Any) -> None:
    """check_range (finite, any value) on every number of a config dataclass, in tuples too:
    for the fields without a range of their own."""
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        for v in value if isinstance(value, (tuple, list)) else (value,):
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                check_range(owner, f.name, v)


def check_kinds(owner: str, config: Any, kinds: tuple[type, ...] = (int, bool)) -> None:
    """ConfigError unless every field of a config dataclass whose type is one of `kinds` (of
    `KIND_NAMES`) holds a value of it (`fits`): by default counts and switches, as `from_dict`
    checks YAML, for configs built in Python (a count of 2.5 failed deep in a numba kernel, or
    was rounded)."""
    cls = type(config)
    if cls not in _HINTS:
        _HINTS[cls] = typing.get_type_hints(cls)
    for name, hint in _HINTS[cls].items():
        if hint in kinds:
            _check_kind(f"{owner}.{name}", hint, value := getattr(config, name), kinds)
            if isinstance(value, np.generic):  # held as Python's, as JSON and YAML need
                object.__setattr__(config, name, value.item())


KIND_NAMES = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}
"""How a field's type is named in its error."""
_HINTS: dict[type, dict[str, Any]] = {}
"""Config dataclasses' field types, resolved once each (`check_kinds`)."""


def from_dict(cls: type[T], values: dict[str, Any], base: T | None = None) -> T:
    """Build a config dataclass from a mapping, rejecting unknown keys by name; a field that is
    itself a config dataclass is built from its own mapping (recursively), and a list where the
    field is a tuple becomes a tuple (YAML has no tuples). Fields the mapping leaves out keep
    `base`'s (an instance of `cls`), or the defaults."""
    if not isinstance(values, dict):
        raise ConfigError(f"{cls.__name__}: expected a mapping, got {type(values).__name__}")
    known = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(values) - known, key=str)  # YAML keys may be numbers too
    if unknown:
        raise ConfigError(f"{cls.__name__}: unknown field(s) {unknown}; known: {sorted(known)}")
    if base is None:  # a base holds every field
        missing = [
            f.name
            for f in dataclasses.fields(cls)  # type: ignore[arg-type]
            if f.init
            and f.default is dataclasses.MISSING
            and f.default_factory is dataclasses.MISSING
            and f.name not in values
        ]
        if missing:
            raise ConfigError(f"{cls.__name__}: missing field(s) {missing}")
    hints = typing.get_type_hints(cls)
    typed = {name: _typed(f"{cls.__name__}.{name}", hints[name], value) for name, value in values.items()}
    return cls(**typed) if base is None else dataclasses.replace(base, **typed)  # type: ignore[type-var]


def _typed(field: str, hint: Any, value: Any) -> Any:
    """A YAML value as the field type `hint` wants it: a nested config, or a tuple; ConfigError
    naming `field` ("Owner.name") for a nested config given something else than a mapping, a
    switch given something else than true or false, an integer field given a fraction or text
    (YAML 1.1 reads `no` as false but `'no'` as text, and `2.5` cannot count anything), a text
    field given anything but text, or a list field given text."""
    options = typing.get_args(hint) if typing.get_origin(hint) in (typing.Union, types.UnionType) else (hint,)
    if value is None and type(None) in options:
        return None
    kinds = [o for o in options if o is not type(None)]
    kind = kinds[0] if len(kinds) == 1 else None
    if isinstance(kind, type) and dataclasses.is_dataclass(kind):
        if isinstance(value, dict):
            return from_dict(kind, value)
        if not isinstance(value, kind):
            raise ConfigError(f"{field} must be a mapping of {kind.__name__}'s fields, got {value!r}")
        return value
    if isinstance(value, list) and any(typing.get_origin(o) is tuple for o in options):
        value = tuple(value)
    if typing.get_origin(kind) is tuple:
        if isinstance(value, str):  # text would be split into its letters: ('o', 'p', 'e', 'n')
            raise ConfigError(f"{field} must be a list, got {value!r:.60}")
        if isinstance(value, tuple):  # else the config's own check
            args = typing.get_args(kind)
            items = args[:1] * len(value) if len(args) == 2 and args[1] is Ellipsis else args
            for i, (item_kind, item) in enumerate(zip(items, value, strict=False)):
                _check_kind(f"{field}[{i}]", item_kind, item)
    else:
        _check_kind(field, kind, value, (bool, int, str))
    return value


def _check_kind(field: str, kind: Any, value: Any, kinds: tuple[type, ...] = (bool, int)) -> None:
    """ConfigError unless a field of one of `kinds` (default: a switch or a count) holds a value of
    its kind (`fits`), named as `KIND_NAMES` names it."""
    if kind in kinds and not fits(kind, value):
        raise ConfigError(f"{field} must be {KIND_NAMES[kind]}, got {value!r}")


def fits(hint: Any, value: Any) -> bool:
    """Whether a plain (YAML or JSON) value has the type `hint`: an integer counts as a float, a
    bool as neither (numpy's numbers and bools as Python's); a union (Optional) by its members, a
    generic (dict[str, Any]) by its origin, any other type by isinstance."""
    options = typing.get_args(hint) if typing.get_origin(hint) in (typing.Union, types.UnionType) else (hint,)
    for kind in options:
        kind = typing.get_origin(kind) or kind
        if kind in (int, float):
            number = numbers.Integral if kind is int else numbers.Real
            if isinstance(value, number) and not isinstance(value, bool):
                return True
        elif kind is bool:
            if isinstance(value, (bool, np.bool_)):
                return True
        elif isinstance(kind, type) and isinstance(value, kind):
            return True
    return False


def to_dict(config: Any) -> dict[str, Any]:
    """A config dataclass as plain data (nested configs as mappings, tuples as lists), for YAML and JSON."""
    return _plain(dataclasses.asdict(config))


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    return value


def save_yaml(config: Any, path: str | Path) -> Path:
    """Write a config dataclass as YAML (atomically), e.g. the resolved config beside a run's outputs."""
    from navlearn.atomic import write_text

    return write_text(Path(path), dump_yaml(to_dict(config)))


def dump_yaml(document: Any) -> str:
    """`document` as YAML that `read_yaml` reads back the same: a string such as "1e5" quoted."""
    return yaml.dump(document, Dumper=_Dumper, sort_keys=False)


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader reading exponents as YAML 1.2 does: `2e-1` and `1e9` are numbers (YAML
    1.1, PyYAML's, wants a dot, `2.0e-1`, and reads `2e-1` as text), and refusing a mapping that
    names a key twice (YAML 1.2 forbids it; PyYAML keeps the last value, Nav2's yaml-cpp the first)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: set[Any] = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":  # `<<: *base`: its keys may be overridden here
                continue
            key = self.construct_object(key_node, deep=deep)
            if not isinstance(key, Hashable):  # the base class refuses it
                continue
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"the key {key!r:.60} appears twice in one mapping", key_node.start_mark
                )
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


class _Dumper(yaml.SafeDumper):
    """PyYAML's safe dumper quoting the strings `_Loader` would read as numbers."""


EXPONENT = re.compile(r"^[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)[eE][-+]?[0-9]+$")
"""A number with an exponent, as YAML 1.2 has it."""
for _yaml_class in (_Loader, _Dumper):
    _yaml_class.add_implicit_resolver("tag:yaml.org,2002:float", EXPONENT, list("-+0123456789."))


def read_yaml(path: str | Path, error: type[NavlearnError] = ConfigError) -> Any:
    """The YAML document in `path` (safe_load; a regular file of at most `inputs.MAX_TEXT_BYTES`);
    `error` in one line naming the file, and the line and column of a syntax error."""
    try:
        document = yaml.load(inputs.read_text(path), Loader=_Loader)  # noqa: S506 (a SafeLoader)
    except FileNotFoundError:
        raise error(f"{path}: no such file") from None
    except UnicodeDecodeError:
        raise error(f"{path}: not a UTF-8 text file") from None
    except OSError as exc:
        raise error(f"{path}: cannot read it ({exc.strerror or exc})") from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
        raise error(f"{path}: not valid YAML ({where}{exc.problem or exc.context})") from None
    except (yaml.YAMLError, ValueError, RecursionError) as exc:
        detail = first_line(exc)
        raise error(f"{path}: not valid YAML ({detail})") from None
    if _expanded_size(document) > MAX_YAML_VALUES:
        raise error(f"{path}: expands to over {MAX_YAML_VALUES} values (aliases repeating aliases?)")
    return document


MAX_YAML_VALUES = 1_000_000
"""Most values a YAML file may expand to, each alias counted at each use (a 700-byte file of
nested aliases expands to 10^9: "billion laughs")."""


def _expanded_size(document: Any) -> int:
    """Values in `document` with every shared node counted at each reference, up to just past
    MAX_YAML_VALUES (no recursion: nesting is unbounded)."""
    count, stack = 0, [document]
    while stack and count <= MAX_YAML_VALUES:
        value = stack.pop()
        count += 1
        if isinstance(value, dict):
            stack.extend(value.values())
        elif isinstance(value, list):
            stack.extend(value)
    return count


def load_yaml(cls: type[T], path: str | Path, base: T | None = None) -> T:
    """Load a config dataclass from a YAML file, fields it leaves out keeping `base`'s (or the
    defaults); a bad field's error names the file."""
    data = read_yaml(path) or {}
    with naming_file(path):
        return from_dict(cls, data, base)
