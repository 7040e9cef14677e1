"""The neural global planner (the paper's Section III-C): input encoding, A* expert dataset,
CNN, training and rollout planning. Only the model, training and planner modules import torch."""

from navlearn.errors import ConfigError

DEFAULT_BACKTRACK = 32
"""Steps a rollout may take back out of dead ends, by default (`planner` module docstring)."""
DEFAULT_TRIES = 4
"""Symmetries of the window a failed rollout is tried under, by default (`planner` module docstring)."""
NO_MOVE = 8
"""The entering-move code of a cell no move entered (a rollout's start), beside the 8 moves of
`planning.base.DIRECTIONS`: the `heading` input of `model.FastNet` and of the rollout kernels."""
DEFAULT_MAX_SIZE = 1024
"""Largest window side [coarse cells] the neural planner tries by default (192 before issue 15's
eighth round; chosen on large validation-seed maps, BENCHMARKS.md): a larger side is tried where
no smaller one keeps start and goal connected, and, under escalation, after a failed rollout on
a smaller one."""
MAX_WINDOW = 1024
"""Largest window side [coarse cells] the neural planner accepts (`EncodingConfig.size`'s bound)."""


def check_window_side(name: str, value: object) -> None:
    """ConfigError naming `name` unless `value` is an integer window side 1..MAX_WINDOW [coarse
    cells] (the planner's `max_size`, the ROS node's `global_max_window`)."""
    if not (type(value) is int and 1 <= value <= MAX_WINDOW):
        raise ConfigError(f"{name} must be an integer 1..{MAX_WINDOW} [coarse cells], got {value!r}")
