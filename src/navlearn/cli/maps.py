"""`navlearn maps generate|show`: procedural maps and map figures."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from navlearn.cli.common import add_costmap_options, costmap_from_args, file_of, non_negative_int, parse_pair, path_arg
from navlearn.errors import ConfigError, InputError
from navlearn.maps import ALL_FAMILIES


def add_parser(sub: Any) -> None:
    maps = sub.add_parser("maps", help="generate or draw maps")
    maps_sub = maps.add_subparsers(dest="maps_command", required=True, metavar="ACTION")
    gen = maps_sub.add_parser("generate", help="write a procedural indoor map (map_server yaml + pgm)")
    gen.add_argument("--family", choices=ALL_FAMILIES, default="open", help="map family (default open)")
    gen.add_argument("--seed", type=non_negative_int, default=0, help="map seed (default 0)")
    gen.add_argument("--size", default=None, help="'WIDTH,HEIGHT' [m] (default 12,9.6)")
    gen.add_argument("--resolution", type=float, default=0.05, help="cell size [m] (default 0.05)")
    gen.add_argument(
        "--slam",
        type=float,
        default=0.0,
        help="strength of SLAM-like artefacts 0..1: ragged and broken walls, lidar streaks, unexplored space "
        "inside and around the --size building (default 0)",
    )
    gen.add_argument(
        "--out",
        type=path_arg,
        required=True,
        help="output folder (FAMILY_SEED.yaml and .pgm; refused where they exist)",
    )
    show = maps_sub.add_parser("show", help="draw a map with its costmap")
    show.add_argument("map", help="map file or built-in map name")
    show.add_argument("--out", type=file_of(".png"), required=True, help="PNG to write")
    add_costmap_options(show)
    gen.set_defaults(handler=run_generate)
    show.set_defaults(handler=run_show)


_OPTION_OF_FIELD = {
    "width_m": "--size WIDTH",
    "height_m": "--size HEIGHT",
    "resolution": "--resolution",
    "slam": "--slam",
}
"""`maps generate`'s options for the MapGenConfig fields they set."""


def run_generate(args: argparse.Namespace) -> int:
    from navlearn.maps import MapGenConfig, generate_map, write_map_server

    overrides: dict[str, float] = {"resolution": args.resolution, "slam": args.slam}
    if args.size:
        overrides["width_m"], overrides["height_m"] = parse_pair(args.size, "--size")
    try:
        config = MapGenConfig.for_family(args.family, **overrides)
    except ConfigError as exc:  # name the options, not the config's fields
        message = str(exc)
        for field, option in _OPTION_OF_FIELD.items():
            message = message.replace(f"MapGenConfig.{field}", option)
        raise InputError(message) from None
    grid = generate_map(config, seed=args.seed)
    path = write_map_server(grid, Path(args.out) / f"{args.family}_{args.seed}.yaml", overwrite=False)
    print(f"wrote {path} and {path.with_suffix('.pgm')} ({grid.shape[1]}x{grid.shape[0]} cells at {grid.resolution} m)")
    return 0


def run_show(args: argparse.Namespace) -> int:
    from navlearn.maps import resolve_map
    from navlearn.viz import save_plan_figure

    grid = resolve_map(args.map)
    costmap = costmap_from_args(args, grid)
    out = save_plan_figure(
        args.out, costmap, title=f"{grid.name} ({grid.shape[1]}x{grid.shape[0]} cells, {grid.resolution} m)"
    )
    print(f"wrote {out}")
    return 0
