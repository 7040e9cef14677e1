"""The A* expert dataset of the neural planner (numpy only; tensors are built on the fly).

Episodes: a start-goal pair on a generated map (both families), its window (`encoding`), the
window's coarse grid (uint8 S x S: all that is stored of the map) and the cost-aware A* expert
path on that grid. Samples: every cell of an expert path but the goal (state -> the expert's next
action 0..7, with the path as the auxiliary mask), plus recovery states: cells displaced 1 to
`recovery_offset` coarse cells off the path (traversable, not on the path, reachable), relabelled
by re-planning A* from there.

Maps: by default the paper's two families at one size (`map_size_m`, 0.05 m); with
`map_size_range_m` set, each map draws its family from `families`, its side lengths from that
range, its resolution from `resolution_range` (capped so no side exceeds `max_cells`) and its
SLAM artefact strength from `slam_range`, except that a share `classic_fraction` of the maps
stays at `map_size_m`, 0.05 m, clean (the paper's distribution). All of it is drawn from the
map's seed, so a map is the same wherever it is made.

Splits are by map: train, validation and test maps come from disjoint map-seed ranges, so no map is
in two splits, and datasets of seeds 0 to MAX_DATASET_SEED never share a map (map seed
`SPLIT_MAP_SEED_BASE[split] + seed 10^6 + index`). Each split is written in shards of `shard_size`
episodes (`<split>_<i>.npz`, atomically) with `meta.json` (config, counts, SHA-256 per shard; keys
sorted, so it never depends on the order shards finish in); generation runs over an executor
(`navlearn.parallel`: `workers` local processes by default, or a Ray cluster) and resumes: a shard
already on disk with a matching checksum is kept. Tasks send their shard's bytes back and this
process writes them, so the workers of a cluster need no shared folder.
"""

from __future__ import annotations

import hashlib
import io
import json
import re
import zipfile
import zlib
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from navlearn import inputs
from navlearn.atomic import write_bytes, write_text
from navlearn.config import check_finite, check_kinds, check_range, finite_number, save_yaml
from navlearn.errors import ConfigError, InputError, NavlearnError
from navlearn.maps import ALL_FAMILIES, FAMILIES, Costmap, GridMap, MapGenConfig, generate_map
from navlearn.parallel import Executor, LocalExecutor
from navlearn.paths import claim_folder
from navlearn.planning.astar import AStarConfig, AStarPlanner
from navlearn.planning.base import cells_to_actions
from navlearn.planning.neural.encoding import EncodingConfig, Window, coarse_costs, make_window
from navlearn.presets import load_preset

SPLITS = ("train", "val", "test")
SPLIT_MAP_SEED_BASE = {"train": 0, "val": 10_000_000, "test": 20_000_000}
"""Map seeds of a split start here: the ranges never overlap."""
MAPS_PER_SEED = 1_000_000
"""Map seeds of one dataset seed's split: its maps are `SPLIT_MAP_SEED_BASE[split] + seed
MAPS_PER_SEED + index`, index below this."""
MAX_DATASET_SEED = 9
"""Largest dataset seed: seed 10's training maps would be seed 0's validation maps."""
MAX_EPISODES = MAPS_PER_SEED
"""Most episodes per split (each takes at most one map of its seed's range)."""
MAX_SHARD_BYTES = 1 << 30
"""Bytes a shard may unpack to at any compression [bytes] (a `paper` shard of 64 episodes at
S = 192: ~5 MB); more only at an ordinary ratio (`inputs.check_zip_members`)."""


@dataclass(frozen=True)
class DatasetConfig:
    """Expert dataset settings."""

    episodes: dict[str, int] | None = None
    """Episodes per split, e.g. {"train": 800, "val": 92, "test": 92}."""
    size: int = 64
    """Input side S [coarse cells]."""
    map_size_m: tuple[float, float] = (12.0, 9.6)
    """Generated map width, height [m]."""
    episodes_per_map: int = 4
    """Start-goal pairs drawn on each generated map."""
    min_length_m: float = 2.0
    """Shortest expert route kept [m]."""
    max_length_m: float = 12.0
    """Longest expert route kept [m]."""
    recovery_per_episode: int = 8
    """Displaced recovery states per episode."""
    recovery_offset: int = 3
    """Largest displacement of a recovery state [coarse cells]."""
    robot_radius: float = 0.105
    """Inflation radius of the costmaps [m]."""
    cost_weight: float = 3.0
    """Expert A* cost weight."""
    turn_weight: float = 0.5
    """Expert A* turn weight [cells per 45 degrees]."""
    shard_size: int = 64
    """Episodes per shard file."""
    seed: int = 0
    """Master seed."""
    families: tuple[str, ...] = FAMILIES
    """Map families, taken in turn by map index."""
    map_size_range_m: tuple[float, float] | None = None
    """Draw each map's width and height from this range [m] (None: `map_size_m`)."""
    resolution_range: tuple[float, float] = (0.05, 0.05)
    """Draw each map's cell size from this range [m] (with `map_size_range_m`)."""
    slam_range: tuple[float, float] = (0.0, 0.0)
    """Draw each map's SLAM artefact strength from this range (with `map_size_range_m`)."""
    max_cells: int = 1500
    """Largest map side [cells] (with `map_size_range_m`; coarser cells beyond it)."""
    classic_fraction: float = 0.0
    """Share of maps kept at `map_size_m`, 0.05 m, no artefacts (with `map_size_range_m`)."""

    def __post_init__(self) -> None:
        check_kinds("DatasetConfig", self)
        episodes = self.episodes or {"train": 80, "val": 10, "test": 10}
        if not isinstance(episodes, dict) or set(episodes) != set(SPLITS):
            raise ConfigError(f"DatasetConfig.episodes must give {SPLITS} counts >= 0, got {episodes!r:.80}")
        for split, count in episodes.items():
            check_range("DatasetConfig", f"episodes.{split}", count, 0, MAX_EPISODES, integer=True)
        object.__setattr__(self, "episodes", {k: int(episodes[k]) for k in SPLITS})
        if not any(episodes.values()):  # its tasks would write no shard and no meta.json
            raise ConfigError("DatasetConfig.episodes: every split has 0 episodes; a dataset needs at least one")
        if len(self.map_size_m) != 2:
            raise ConfigError(f"DatasetConfig.map_size_m must be (width, height) [m], got {self.map_size_m!r:.60}")
        for side in self.map_size_m:
            check_range("DatasetConfig", "map_size_m", side, 0.0, 10_000.0, low_open=True)
        check_range("DatasetConfig", "size", self.size, 8, 1024)
        check_range("DatasetConfig", "seed", self.seed, 0)
        if self.seed > MAX_DATASET_SEED:
            raise ConfigError(
                f"DatasetConfig.seed must be 0 to {MAX_DATASET_SEED}, got {self.seed}: seed s + 10 would train on "
                "seed s's validation and test maps (each seed's maps are its own 10^6 of the split's 10^7)"
            )
        check_range("DatasetConfig", "episodes_per_map", self.episodes_per_map, 1, 1000)
        check_range("DatasetConfig", "recovery_per_episode", self.recovery_per_episode, 0, 1000)
        check_range("DatasetConfig", "recovery_offset", self.recovery_offset, 1, 50)
        check_range("DatasetConfig", "shard_size", self.shard_size, 1, 100_000)
        check_range("DatasetConfig", "min_length_m", self.min_length_m, 0.0)
        check_range("DatasetConfig", "max_length_m", self.max_length_m, self.min_length_m, low_open=True)
        check_range("DatasetConfig", "robot_radius", self.robot_radius, 0.0)
        check_finite("DatasetConfig", self)
        self.expert()  # the A* weights' own checks
        object.__setattr__(self, "families", tuple(self.families))
        bad = [f for f in self.families if f not in ALL_FAMILIES]
        if not self.families or bad:
            raise ConfigError(f"DatasetConfig.families must be among {ALL_FAMILIES}, got {self.families}")
        for name in ("map_size_range_m", "resolution_range", "slam_range"):
            value = getattr(self, name)
            if value is not None:
                value = tuple(float(v) for v in value)
                if len(value) != 2 or not 0 < value[0] <= value[1] and name != "slam_range":
                    raise ConfigError(f"DatasetConfig.{name} must be (low, high) with 0 < low <= high, got {value}")
                object.__setattr__(self, name, value)
        check_range("DatasetConfig", "slam_range", self.slam_range[0], 0.0, self.slam_range[1])
        check_range("DatasetConfig", "slam_range", self.slam_range[1], 0.0, 1.0)
        check_range("DatasetConfig", "resolution_range", self.resolution_range[1], 0.0, 1.0)
        check_range("DatasetConfig", "max_cells", self.max_cells, 16, 100_000)
        check_range("DatasetConfig", "classic_fraction", self.classic_fraction, 0.0, 1.0)

    def expert(self) -> AStarConfig:
        """The expert's A* settings."""
        return AStarConfig(cost_weight=self.cost_weight, turn_weight=self.turn_weight)


def map_for(config: DatasetConfig, map_seed: int, map_index: int) -> GridMap:
    """The generated map of a dataset's map (family by index, the rest drawn from its seed)."""
    family = config.families[map_index % len(config.families)]
    if config.map_size_range_m is None:
        width, height = config.map_size_m
        return generate_map(MapGenConfig.for_family(family, width_m=width, height_m=height), map_seed)
    rng = np.random.default_rng([map_seed, 7])
    if rng.random() < config.classic_fraction:
        family = FAMILIES[map_index % len(FAMILIES)]
        width, height = config.map_size_m
        return generate_map(MapGenConfig.for_family(family, width_m=width, height_m=height), map_seed)
    lo, hi = config.map_size_range_m
    width, height = np.exp(rng.uniform(np.log(lo), np.log(hi), 2))
    resolution = float(rng.uniform(*config.resolution_range))
    resolution = max(resolution, max(width, height) / config.max_cells)
    slam = float(rng.uniform(*config.slam_range))
    base = MapGenConfig.for_family(family)
    min_side = max(base.min_room_m, 4 * resolution)
    cfg = MapGenConfig.for_family(
        family,
        width_m=float(max(width, min_side)),
        height_m=float(max(height, min_side)),
        resolution=resolution,
        wall_thickness_m=max(base.wall_thickness_m, resolution),
        door_width_m=max(base.door_width_m, 3 * resolution),
        slam=slam,
    )
    return generate_map(cfg, map_seed)


def _shard_episodes(config: DatasetConfig, split: str, index: int) -> dict[str, NDArray[Any]]:
    """Generate shard `index` of a split: its episodes, deterministic in (seed, split, index)."""
    assert config.episodes is not None
    total = config.episodes[split]
    first = index * config.shard_size
    count = min(config.shard_size, total - first)
    rng = np.random.default_rng([config.seed, SPLITS.index(split), index])
    planner = AStarPlanner(config.expert())
    enc = EncodingConfig(size=config.size)
    rows: dict[str, list[Any]] = {
        k: [] for k in ("family", "map_seed", "start", "goal", "window", "coarse", "path", "rec_cell", "rec_path")
    }
    episode = first
    cached: tuple[int, Costmap | None] = (-1, None)
    while len(rows["family"]) < count:
        map_index = episode // config.episodes_per_map
        family_id = map_index % len(config.families)
        if map_index >= MAPS_PER_SEED:  # episodes skipped past the seed's range: the next seed's maps
            raise NavlearnError(f"dataset {split} shard {index}: map {map_index} leaves seed {config.seed}'s maps")
        map_seed = SPLIT_MAP_SEED_BASE[split] + config.seed * MAPS_PER_SEED + map_index
        if cached[0] != map_seed:  # consecutive episodes share their map
            cached = (
                map_seed,
                Costmap.from_grid(map_for(config, map_seed, map_index), robot_radius=config.robot_radius),
            )
        costmap = cached[1]
        assert costmap is not None
        sample = _episode(costmap, planner, enc, config, rng)
        episode += 1
        if sample is None:
            continue
        start, goal, window, coarse, path, rec = sample
        rows["family"].append(family_id)
        rows["map_seed"].append(map_seed)
        rows["start"].append(start)
        rows["goal"].append(goal)
        rows["window"].append((window.r0, window.c0, window.k))
        rows["coarse"].append(coarse)
        rows["path"].append(path)
        rows["rec_cell"].append([c for c, _ in rec])
        rows["rec_path"].append([p for _, p in rec])
    return _pack(rows)


Recovery = list[tuple[NDArray[np.int64], NDArray[np.int64]]]


def _episode(
    costmap: Costmap, planner: AStarPlanner, enc: EncodingConfig, config: DatasetConfig, rng: np.random.Generator
) -> tuple[NDArray[np.int64], NDArray[np.int64], Window, NDArray[np.uint8], NDArray[np.int64], Recovery] | None:
    """One episode or None: start/goal with a route in range, coarse expert path, recovery."""
    free = np.argwhere(costmap.data < 253)
    for _ in range(50):
        start, goal = free[rng.integers(len(free), size=2)]
        fine = planner.plan_cells(costmap, start, goal)
        if not (fine.ok and config.min_length_m <= fine.length_m <= config.max_length_m):
            continue
        window = make_window(costmap.shape, start, goal, costmap.resolution, enc)
        coarse = coarse_costs(costmap, window)
        coarse_map = Costmap(coarse, costmap.resolution * window.k)
        s, g = window.to_coarse([start, goal])
        result = planner.plan_cells(coarse_map, s, g)
        if not result.ok or len(result.cells) < 2:
            continue
        return start, goal, window, coarse, result.cells, _recovery(coarse_map, planner, result.cells, g, config, rng)
    return None


def _recovery(
    coarse_map: Costmap,
    planner: AStarPlanner,
    path: NDArray[np.int64],
    goal: NDArray[np.int64],
    config: DatasetConfig,
    rng: np.random.Generator,
) -> Recovery:
    """Displaced states off the expert path with the expert's re-planned path from each."""
    on_path = {tuple(c) for c in path.tolist()}
    out: Recovery = []
    for _ in range(config.recovery_per_episode * 4):
        if len(out) == config.recovery_per_episode:
            break
        base = path[rng.integers(len(path) - 1)]
        cell = base + rng.integers(-config.recovery_offset, config.recovery_offset + 1, size=2)
        if tuple(cell.tolist()) in on_path or not (
            0 <= cell[0] < coarse_map.shape[0] and 0 <= cell[1] < coarse_map.shape[1]
        ):
            continue
        result = planner.plan_cells(coarse_map, cell, goal)
        if result.ok and len(result.cells) >= 2:
            out.append((cell, result.cells))
    return out


def _pack(rows: dict[str, list[Any]]) -> dict[str, NDArray[Any]]:
    """Ragged episode lists -> flat arrays with offsets."""
    paths = rows["path"]
    rec_cells = [c for ep in rows["rec_cell"] for c in ep]
    rec_paths = [p for ep in rows["rec_path"] for p in ep]
    return {
        "family": np.array(rows["family"], np.int8),
        "map_seed": np.array(rows["map_seed"], np.int64),
        "start": np.array(rows["start"], np.int64).reshape(-1, 2),
        "goal": np.array(rows["goal"], np.int64).reshape(-1, 2),
        "window": np.array(rows["window"], np.int64).reshape(-1, 3),
        "coarse": np.array(rows["coarse"], np.uint8),
        "path_offsets": np.concatenate([[0], np.cumsum([len(p) for p in paths])]).astype(np.int64),
        "path_cells": np.concatenate(paths).astype(np.int16) if paths else np.zeros((0, 2), np.int16),
        "rec_episode_offsets": np.concatenate([[0], np.cumsum([len(e) for e in rows["rec_cell"]])]).astype(np.int64),
        "rec_cells": np.array(rec_cells, np.int16).reshape(-1, 2),
        "rec_path_offsets": np.concatenate([[0], np.cumsum([len(p) for p in rec_paths])]).astype(np.int64),
        "rec_path_cells": np.concatenate(rec_paths).astype(np.int16) if rec_paths else np.zeros((0, 2), np.int16),
    }


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _shard_bytes(args: tuple[DatasetConfig, str, int]) -> tuple[str, int, bytes]:
    """Shard (config, split, index) as (file name, episodes, .npz bytes): made by a task, written
    by the caller, so workers need no shared folder."""
    config, split, index = args
    arrays: dict[str, Any] = _shard_episodes(config, split, index)
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    return shard_name(split, index), len(arrays["family"]), buffer.getvalue()


SHARD_NAME = re.compile(r"(train|val|test)_\d{4}\.npz")


REBUILD = "delete it and run `navlearn data global` on the folder again (it makes the shards anew)"
"""How a damaged meta.json is mended (`data global` refused the folder while it was there; without
the checksums it held, no shard on disk can be trusted, so all are made again)."""


def read_meta(folder: str | Path) -> dict[str, Any]:
    """A dataset's meta.json, checked: a mapping with a config (size and cost_weight numbers),
    shards (shard file name -> SHA-256) and counts; InputError naming what is wrong."""
    meta_path = Path(folder) / "meta.json"
    if not meta_path.is_file():
        raise InputError(f"{folder}: no meta.json; not a navlearn expert dataset (make it with `navlearn data global`)")
    try:  # a line per shard: up to 15,625 shards (MAX_EPISODES in shards of 64)
        meta = json.loads(inputs.read_text(meta_path, 64 << 20))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise InputError(f"{meta_path}: not readable JSON ({exc}); {REBUILD}") from None
    problem = None
    if not isinstance(meta, dict) or not all(isinstance(meta.get(k), dict) for k in ("config", "shards", "counts")):
        problem = "expected a mapping with config, shards and counts"
    elif not all(finite_number(meta["config"].get(k)) for k in ("size", "cost_weight")):
        problem = "config needs finite numbers size and cost_weight"
    elif not 8 <= meta["config"]["size"] <= 1024:  # DatasetConfig's range
        problem = "config size must be 8..1024"
    elif not all(SHARD_NAME.fullmatch(str(k)) and isinstance(v, str) for k, v in meta["shards"].items()):
        problem = "shards must map names like train_0000.npz to SHA-256 digests"
    if problem:
        raise InputError(f"{meta_path}: not a navlearn dataset's metadata ({problem}); {REBUILD}")
    return meta


def generate_dataset(
    config: DatasetConfig,
    out: str | Path,
    workers: int = 1,
    progress: bool = True,
    executor: Executor | None = None,
) -> tuple[dict[str, Any], int]:
    """Write (or complete) the dataset in `out` over `executor` (default: `workers` local
    processes); returns the metadata written to meta.json and how many shards this call wrote
    (0 when every shard was already on disk with its checksum)."""
    from tqdm import tqdm

    out = Path(out)
    claim_folder(out, "data global")
    meta_path = out / "meta.json"
    config_dict = asdict(config)
    old = read_meta(out) if meta_path.is_file() else {}
    if old:  # fields added since the folder was made count with their defaults
        defaults = json.loads(json.dumps(asdict(DatasetConfig())))
        old["config"] = {**{k: v for k, v in defaults.items() if k not in old.get("config", {})}, **old["config"]}
    if old and old.get("config") != json.loads(json.dumps(config_dict)):
        raise ConfigError(f"{out} holds a dataset made with another config; use a new folder")
    save_yaml(config, out / "config.yaml")
    shards_done: dict[str, str] = old.get("shards", {})
    assert config.episodes is not None
    jobs = []
    for split in SPLITS:
        for index in range(shard_count(config.episodes[split], config.shard_size)):
            name = shard_name(split, index)
            path = out / name
            if name in shards_done and path.is_file() and _sha256(path) == shards_done[name]:
                continue
            jobs.append((config, split, index))
    counts: dict[str, int] = old.get("counts", {})
    bar = tqdm(total=len(jobs), desc="expert shards", unit="shard", disable=not progress)
    executor = executor or LocalExecutor(workers)
    try:
        for _, (name, n, data) in executor.map(_shard_bytes, jobs, name=lambda job: f"shard {job[1]}_{job[2]:04d}"):
            write_bytes(out / name, data)
            shards_done[name] = hashlib.sha256(data).hexdigest()
            counts[name] = n
            meta = {"config": config_dict, "shards": shards_done, "counts": counts}
            write_text(meta_path, json.dumps(meta, indent=1, sort_keys=True))
            bar.update()
    finally:
        bar.close()
    return json.loads(meta_path.read_text()), len(jobs)


@dataclass
class ExpertSplit:
    """The samples of one split, loaded from its shards: `samples` (M, 3) rows of (episode, kind,
    index) with kind 0 = the index-th cell of the expert path, 1 = the index-th recovery state."""

    arrays: dict[str, NDArray[Any]]
    samples: NDArray[np.int64]

    def __len__(self) -> int:
        return len(self.samples)

    @property
    def episodes(self) -> int:
        """Number of episodes."""
        return len(self.arrays["family"])

    def episode_path(self, episode: int) -> NDArray[np.int64]:
        """The expert coarse path (N, 2) of an episode."""
        o = self.arrays["path_offsets"]
        return self.arrays["path_cells"][o[episode] : o[episode + 1]].astype(np.int64)

    def sample(self, i: int) -> tuple[NDArray[np.uint8], NDArray[np.int64], NDArray[np.int64], int, NDArray[np.int64]]:
        """(coarse grid (S, S), current cell, goal cell, expert action, expert path from there)."""
        episode, kind, index = (int(v) for v in self.samples[i])
        a = self.arrays
        if kind == 0:
            path = self.episode_path(episode)[index:]
        else:
            j = a["rec_episode_offsets"][episode] + index
            o = a["rec_path_offsets"]
            path = a["rec_path_cells"][o[j] : o[j + 1]].astype(np.int64)
        goal = self.episode_path(episode)[-1]
        return a["coarse"][episode], path[0], goal, int(cells_to_actions(path[:2])[0]), path


def shard_name(split: str, index: int) -> str:
    """The file name of a split's shard `index` ("train_0003.npz")."""
    return f"{split}_{index:04d}.npz"


def shard_count(episodes: int, shard_size: int) -> int:
    """Shards of a split of `episodes` episodes, `shard_size` a shard (the last one may be short)."""
    return -(-episodes // shard_size)


def _expected_shards(config: dict[str, Any], split: str) -> list[str] | None:
    """The shard names a dataset of meta.json's `config` has in `split` (`generate_dataset`), or
    None where the config does not say (a folder of an earlier version)."""
    episodes, shard_size = (config.get("episodes") or {}).get(split), config.get("shard_size")
    if not (isinstance(episodes, int) and isinstance(shard_size, int) and shard_size > 0):
        return None
    return [shard_name(split, index) for index in range(shard_count(episodes, shard_size))]


def load_split(folder: str | Path, split: str) -> ExpertSplit:
    """All shards of a split, checked against meta.json's checksums."""
    folder = Path(folder)
    meta = read_meta(folder)
    names = sorted(n for n in meta["shards"] if n.startswith(f"{split}_"))
    if (expected := _expected_shards(meta["config"], split)) is not None and names != expected:
        if missing := sorted(set(expected) - set(names)):
            raise InputError(
                f"{folder}: the dataset is incomplete: {len(missing)} of its {len(expected)} {split} shards are not "
                f"in meta.json (the first: {missing[0]}); run `navlearn data global` with its config on this folder "
                "to finish it"
            )
        extra = sorted(set(names) - set(expected))[0]
        raise InputError(f"{folder}: meta.json lists {extra}, a shard its config does not make; {REBUILD}")
    parts = []
    for name in names:
        path = folder / name
        if not path.is_file() or _sha256(path) != meta["shards"][name]:
            raise NavlearnError(f"{path}: missing or corrupt (checksum differs from meta.json); regenerate it")
        try:
            inputs.check_zip_members(path, MAX_SHARD_BYTES)
        except OSError as exc:
            raise InputError(f"{path}: {exc.strerror}; regenerate it") from None
        try:
            with np.load(path, allow_pickle=False) as data:
                parts.append({k: data[k] for k in data.files})
        except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
            raise InputError(f"{path}: not a readable .npz archive ({type(exc).__name__}); regenerate it") from None
        _check_offsets(parts[-1], path)
    if not parts:
        raise NavlearnError(f"{folder}: no {split} shards")
    try:
        arrays = _concat(parts)
        samples = []
        n_ep = len(arrays["family"])
        for e in range(n_ep):
            length = int(arrays["path_offsets"][e + 1] - arrays["path_offsets"][e])
            samples += [(e, 0, i) for i in range(length - 1)]
            n_rec = int(arrays["rec_episode_offsets"][e + 1] - arrays["rec_episode_offsets"][e])
            samples += [(e, 1, i) for i in range(n_rec)]
    except (KeyError, IndexError, ValueError, TypeError) as exc:
        raise InputError(f"{folder}: the {split} shards do not hold a navlearn expert dataset ({exc!r})") from None
    return ExpertSplit(arrays, np.array(samples, np.int64).reshape(-1, 3))


_OFFSETS = (
    ("path_offsets", "path_cells"),
    ("rec_episode_offsets", "rec_cells"),
    ("rec_path_offsets", "rec_path_cells"),
)
"""Each offsets array of a shard and the array it indexes (row i spans offsets[i]:offsets[i + 1])."""


def _check_offsets(part: dict[str, NDArray[Any]], path: Path) -> None:
    """InputError unless each offsets array of a shard runs from 0 up to the length of the array it
    indexes, never down (a crafted one would make `load_split` list 10^10 samples)."""
    for key, base_key in _OFFSETS:
        offsets, base = part.get(key), part.get(base_key)
        if offsets is None or base is None:
            raise InputError(f"{path}: no {key} or {base_key}; not a navlearn expert dataset shard")
        ok = offsets.ndim == 1 and len(offsets) >= 1 and offsets.dtype.kind in "iu"
        if not (ok and offsets[0] == 0 and offsets[-1] == len(base) and (np.diff(offsets) >= 0).all()):
            raise InputError(f"{path}: {key} must rise from 0 to the {len(base)} rows of {base_key}; regenerate it")


def _concat(parts: list[dict[str, NDArray[Any]]]) -> dict[str, NDArray[Any]]:
    """Shards -> one set of arrays, offsets shifted."""
    out: dict[str, NDArray[Any]] = {}
    plain = ("family", "map_seed", "start", "goal", "window", "coarse", "path_cells", "rec_cells", "rec_path_cells")
    for key in plain:
        out[key] = np.concatenate([p[key] for p in parts])
    for key, base_key in _OFFSETS:
        shifted, total = [np.zeros(1, np.int64)], 0
        for p in parts:
            shifted.append(p[key][1:] + total)
            total += len(p[base_key])
        out[key] = np.concatenate(shifted)
    return out


def preset(name: str, config: str | Path | None = None, **overrides: Any) -> DatasetConfig:
    """A shipped preset (`navlearn/data/presets/dataset/`: tiny, quick, paper, real, mix) or a YAML
    file, with the YAML file `config` laid over it and `overrides` replaced."""
    return replace(load_preset(DatasetConfig, "dataset", name, config), **overrides)
