"""Maps, costmaps, map file formats and the procedural map generator."""

from navlearn.maps.costmap import INSCRIBED, LETHAL, NO_INFORMATION, Costmap, CostmapConfig
from navlearn.maps.generate import ALL_FAMILIES, FAMILIES, MapGenConfig, generate_map
from navlearn.maps.grid import FREE, OCCUPIED, UNKNOWN, GridMap, GridSpec
from navlearn.maps.io import (
    BUILTIN_MAPS,
    MovingAIProblem,
    builtin_map_path,
    load_map,
    map_path,
    read_barn_grid,
    read_barn_path,
    read_map_server,
    read_movingai_map,
    read_movingai_scenarios,
    resolve_map,
    write_map_server,
    write_movingai_map,
)

__all__ = [
    "BUILTIN_MAPS",
    "ALL_FAMILIES",
    "FAMILIES",
    "MapGenConfig",
    "builtin_map_path",
    "generate_map",
    "map_path",
    "resolve_map",
    "FREE",
    "INSCRIBED",
    "LETHAL",
    "NO_INFORMATION",
    "OCCUPIED",
    "UNKNOWN",
    "Costmap",
    "CostmapConfig",
    "GridMap",
    "GridSpec",
    "MovingAIProblem",
    "load_map",
    "read_barn_grid",
    "read_barn_path",
    "read_map_server",
    "read_movingai_map",
    "read_movingai_scenarios",
    "write_map_server",
    "write_movingai_map",
]
