"""Global planners: the cost-aware A* expert (and, in `planning.neural`, the learned planner)."""

from navlearn.planning.astar import AStarConfig, AStarPlanner
from navlearn.planning.base import (
    DIRECTION_NAMES,
    DIRECTIONS,
    GlobalPlanner,
    PlanResult,
    PlanStatus,
    actions_to_cells,
    cells_to_actions,
    path_length_cells,
)

__all__ = [
    "DIRECTIONS",
    "DIRECTION_NAMES",
    "AStarConfig",
    "AStarPlanner",
    "GlobalPlanner",
    "PlanResult",
    "PlanStatus",
    "actions_to_cells",
    "cells_to_actions",
    "path_length_cells",
]
