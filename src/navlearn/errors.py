"""Exceptions for bad input. Expected navigation outcomes (no path, goal occupied) are data, not
exceptions: see `navlearn.planning.PlanStatus`."""


class NavlearnError(Exception):
    """Base class: the message says what was wrong and where."""


class ConfigError(NavlearnError, ValueError):
    """A configuration field is out of range or of the wrong type."""


class MapFormatError(NavlearnError, ValueError):
    """A map file is missing, unreadable or malformed."""


class InputError(NavlearnError, ValueError):
    """An argument has the wrong shape, type or value (e.g. a point that is not two numbers)."""
