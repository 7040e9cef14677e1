"""Behaviour cloning of the learned DWA on the teacher's candidate choices.

Data: closed-loop runs of the teacher (`control.learned.teacher`: the DWA with a smoothness
critic; with zero smoothness weights, the plain DWA) in the simulator, on seeded
`random_scenario`s of both generated map families with unmapped obstacles, the TurtleBot3
Burger and the Jackal (BARN's robot) in turn. Each cycle with at
least one valid candidate (and not at the goal) gives a sample (observation (511,), the teacher's
index), plus the plain DWA's index on the same state (`dwa_label`, for reference). Splits are by
map: the scenario seed fixes the map, and the three splits draw from disjoint seed ranges
(SPLIT_SEED_BASE), all far from the evaluation suites' seeds (0 and up) and from the seeds the
teacher was tuned on (900000 and up):
- train: the model's weights and feature scaling;
- val: early stopping and model choice (the paper's validation "Accuracy" and "Loss");
- meta: held-out maps never used for any choice. "Meta Val. Acc." = the mean over meta episodes
  of each episode's accuracy against the teacher (every episode weighs the same, however long).

Training: AdamW, cross-entropy on the adjusted logits z~ = z + beta (1 - m) (the same adjustment
as deployment), early stopping on the validation loss with `patience` epochs. Per epoch:
metrics.csv (and TensorBoard when installed), last.pt (atomic; resumed with the same config,
only `epochs` may grow) and best.pt (the model file, with its model card). Deterministic under
a seed on the CPU.
"""

from __future__ import annotations

import copy
import csv
import hashlib
import json
import shutil
import sys
import zipfile
import zlib
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray
from torch import nn

from navlearn import inputs
from navlearn.atomic import atomic_path, write_text
from navlearn.checkpoint import save_torch
from navlearn.config import MAX_SEED, check_kinds, check_range, save_yaml
from navlearn.control.base import RobotState, Scan
from navlearn.control.dwa.planner import DWAConfig, DWAPlanner
from navlearn.control.kinematics import robot_profile
from navlearn.control.learned.features import build_observation, observation_size
from navlearn.control.learned.model import SelectorConfig, SelectorMLP, fit_scaling, load_model, save_model
from navlearn.control.learned.selector import LearnedDWAPlanner, NumpySelector
from navlearn.control.learned.teacher import TEACHER_SETTINGS, teacher_config, teacher_index
from navlearn.errors import ConfigError, InputError
from navlearn.maps import FAMILIES
from navlearn.navigation import NavigatorConfig, Step
from navlearn.parallel import Executor, LocalExecutor
from navlearn.paths import claim_folder
from navlearn.presets import load_preset
from navlearn.sim.crowds import walker_range, with_walker_count
from navlearn.sim.episode import EpisodeConfig, run_episode
from navlearn.sim.scenarios import random_scenario
from navlearn.train.common import (
    check_epochs,
    config_key,
    keep_rows,
    load_checkpoint,
    on_one_torch_thread,
    resume_key,
    tensorboard_writer,
)

SPLITS = ("train", "val", "meta")
MAX_DATA_BYTES = 1 << 30
"""Bytes a split's .npz may unpack to at any compression [bytes] (the `fast` preset's train
split: ~130 MB); more only at an ordinary ratio (`inputs.check_zip_members`)."""
CHECKPOINT_FORMAT = "navlearn-bc-checkpoint-v1"
"""A BC run's last.pt: state dicts, counters, the config and the RNG state (plain data only)."""
SPLIT_SEED_BASE = {"train": 1_000_000, "val": 2_000_000, "meta": 3_000_000}
"""Scenario (map) seed of episode i of a split: base + i."""
MAX_EPISODES = 1_000_000
"""Most teacher episodes per split: the splits' scenario seeds lie 10^6 apart (SPLIT_SEED_BASE)."""


@dataclass(frozen=True)
class DataConfig:
    """Behaviour-cloning data."""

    episodes: dict[str, int] = field(default_factory=lambda: {"train": 150, "val": 30, "meta": 30})
    """Teacher episodes per split [-]."""
    n_obstacles: int = 2
    """Unmapped circular obstacles per scenario [-]."""
    min_length: float = 3.0
    """Shortest A* route of a scenario [m]."""
    max_length: float = 10.0
    """Longest A* route of a scenario [m]."""
    robots: tuple[str, ...] = ("turtlebot3_burger", "jackal")
    """Robot profiles, in turn over the episodes (the Jackal is BARN's robot) [-]."""
    dwa: DWAConfig = field(default_factory=DWAConfig)
    """The DWA whose candidates are observed and labelled (and which the learned DWA runs)."""
    teacher: dict[str, dict[str, float]] = field(default_factory=lambda: copy.deepcopy(TEACHER_SETTINGS))
    """The teacher's critic settings on top of the DWA's (`DWAConfig.critic_settings`): its
    smoothness weights (`navlearn.control.learned.teacher`)."""
    walkers: tuple[int, int] = (0, 0)
    """Pedestrians per episode, low..high (`navlearn.sim.crowds.with_walkers`; seeded by the
    episode's scenario seed) [-]."""
    react_to_robot: bool = True
    """Whether the pedestrians give way to the robot."""
    distracted: float = 0.0
    """Share of the pedestrians who never notice the robot, the others as `react_to_robot` says
    (`navlearn.sim.crowds.with_walkers`; `mixed` walkers: 0.3) [-]."""
    movers: str = "off"
    """What the DWA is told of the moving obstacles in the episodes (`NavigatorConfig.movers`:
    off, lidar, oracle)."""
    successes_only: bool = False
    """Keep only the teacher's episodes that reach the goal. The teacher can stand still for
    good where the goal lies behind it (rotating in place costs it smoothness and gains it
    nothing), and its timed-out episodes would teach that; a DAgger round keeps every episode."""

    def __post_init__(self) -> None:
        check_kinds("DataConfig", self)
        if not self.robots:
            raise ConfigError("DataConfig.robots needs at least one robot profile")
        for robot in self.robots:
            robot_profile(robot)
        if sorted(self.episodes) != sorted(SPLITS):
            raise ConfigError(f"DataConfig.episodes needs a count for each of {SPLITS}, got {self.episodes}")
        for split, count in self.episodes.items():  # bounded: each is a closed-loop episode, ~1 s
            check_range("DataConfig", f"episodes.{split}", count, 1, MAX_EPISODES, integer=True)
        object.__setattr__(self, "episodes", {split: int(count) for split, count in self.episodes.items()})
        check_range("DataConfig", "n_obstacles", self.n_obstacles, 0, 20)
        check_range("DataConfig", "min_length", self.min_length, 0.0, low_open=True)
        check_range("DataConfig", "max_length", self.max_length, self.min_length)
        object.__setattr__(self, "walkers", walker_range("DataConfig.walkers", self.walkers))
        check_range("DataConfig", "distracted", self.distracted, 0.0, 1.0)
        NavigatorConfig(movers=self.movers)  # names the allowed sources
        teacher_config(self.dwa, self.teacher)


@dataclass(frozen=True)
class BCConfig:
    """Behaviour-cloning settings."""

    data: DataConfig = field(default_factory=DataConfig)
    """The teacher's episodes."""
    model: SelectorConfig = field(default_factory=SelectorConfig)
    """The selector network (its n_costs follows the data's DWA)."""
    epochs: int = 60
    """Maximum epochs per round [-]."""
    batch_size: int = 256
    """Samples per batch [-]."""
    lr: float = 1e-3
    """AdamW learning rate."""
    weight_decay: float = 1e-4
    """AdamW weight decay [-]."""
    patience: int = 8
    """Epochs without a better validation loss before a round stops [-]."""
    dagger_rounds: int = 0
    """Rounds of DAgger after plain BC: the round's best model drives the training maps, the
    teacher labels every state it visits, the samples join the training set [-]. Off in the
    quick preset: on 40 validation episodes two rounds gave 36 successes against 38 without,
    and RMS jerk 0.92x / 0.66x the DWA's against 0.85x / 0.67x."""
    seed: int = 0
    """Seed of the initialisation and the batches [-]."""

    def __post_init__(self) -> None:
        check_kinds("BCConfig", self)
        check_range("BCConfig", "epochs", self.epochs, 1, 10_000)
        check_range("BCConfig", "batch_size", self.batch_size, 1, 65_536)
        check_range("BCConfig", "lr", self.lr, 0.0, 1.0, low_open=True)
        check_range("BCConfig", "weight_decay", self.weight_decay, 0.0)
        check_range("BCConfig", "patience", self.patience, 1, 10_000)
        check_range("BCConfig", "dagger_rounds", self.dagger_rounds, 0, 100)
        check_range("BCConfig", "seed", self.seed, 0, MAX_SEED)


def preset(name: str, config: str | Path | None = None) -> BCConfig:
    """A shipped preset (`navlearn/data/presets/bc/`: tiny, quick, paper) or a YAML file, with
    the YAML file `config` laid over it."""
    return load_preset(BCConfig, "bc", name, config)


def collect_split(
    data: DataConfig,
    split: str,
    progress: bool = False,
    driver: NumpySelector | None = None,
    noise_seed: int = 0,
    executor: Executor | None = None,
    keep: tuple[Path, str] | None = None,
) -> dict[str, NDArray[Any]]:
    """Closed-loop episodes of a split, labelled by the teacher: obs (N, 511) float32, label,
    dwa_label, episode (N,) int64, in episode order. The teacher drives, or `driver` (a model,
    behind the shield: DAgger) when given; `noise_seed` offsets the lidar-noise seeds. The
    episodes are tasks of `executor` (default: this process). With `keep` (a folder, the key of
    what makes the episodes): each episode is written there as it ends, and an episode already
    there with the same key is not collected again (an interrupted collection resumes)."""
    from tqdm import tqdm

    episodes = range(data.episodes[split])
    parts = _kept_episodes(*keep, episodes) if keep else {}
    todo = [i for i in episodes if i not in parts]
    task = partial(teacher_episode, data, split, driver, noise_seed)
    bar = tqdm(total=len(episodes), initial=len(parts), desc=f"{split} episodes", disable=not progress, leave=False)
    try:
        for k, arrays in (executor or LocalExecutor()).map(task, todo, name=lambda i: f"{split} episode {i}"):
            parts[todo[k]] = arrays
            if keep:
                _save_arrays(keep[0] / f"{todo[k]:06d}.npz", arrays, keep[1])
            bar.update()
    finally:
        bar.close()
    return {k: np.concatenate([parts[i][k] for i in episodes]) for k in ("obs", "label", "dwa_label", "episode")}


def _kept_episodes(folder: Path, key: str, episodes: range) -> dict[int, dict[str, NDArray[Any]]]:
    """The episodes of `episodes` that `collect_split` kept in `folder` with the key `key` (a
    damaged or stale one is collected again)."""
    kept = {}
    for i in episodes:
        path = folder / f"{i:06d}.npz"
        if _made_with(path, key):
            try:
                kept[i] = _read_arrays(path, f"kept episode {i}")
            except InputError:
                continue
    return kept


def teacher_episode(
    data: DataConfig, split: str, driver: NumpySelector | None, noise_seed: int, i: int
) -> dict[str, NDArray[Any]]:
    """Episode `i` of a split (scenario seed SPLIT_SEED_BASE[split] + i, with `data.walkers`
    pedestrians), labelled by the teacher: its obs (n, observation size) float32, label, dwa_label
    and episode (n,) int64 arrays (n = 0 for a failed teacher episode under `successes_only`)."""
    teacher = teacher_config(data.dwa, data.teacher)
    weights = teacher.weights
    obs: list[NDArray[np.float32]] = []
    labels: list[tuple[int, int]] = []
    seed = SPLIT_SEED_BASE[split] + i
    robot = data.robots[(i // len(FAMILIES)) % len(data.robots)]
    profile = robot_profile(robot)
    scenario = random_scenario(
        FAMILIES[i % len(FAMILIES)],
        seed,
        min_length=data.min_length,
        max_length=data.max_length,
        n_obstacles=data.n_obstacles,
        robot=robot,
    )
    scenario = with_walker_count(scenario, data.walkers, seed, data.react_to_robot, data.distracted)
    goal = np.asarray(scenario.goal, dtype=np.float64)

    def on_cycle(state: RobotState, scan: Scan, step: Step) -> None:
        cycle = step.cycle
        assert cycle is not None
        index = teacher_index(cycle, weights)
        if index >= 0:
            obs.append(build_observation(cycle, state, goal, scan))
            labels.append((index, int(np.argmin(np.where(cycle.valid, cycle.total, np.inf)))))

    planner = DWAPlanner(profile, teacher) if driver is None else LearnedDWAPlanner(driver, profile, data.dwa)
    # no stall recovery: the teacher's own choices make the data, as for the shipped models
    loop = EpisodeConfig(navigation=NavigatorConfig(movers=data.movers, progress_timeout=0.0))
    record = run_episode(scenario, planner, seed + noise_seed, config=loop, on_cycle=on_cycle)
    if data.successes_only and driver is None and record.outcome != "success":
        obs, labels = [], []
    pairs = np.array(labels, np.int64).reshape(-1, 2)
    n_obs = observation_size(teacher.n_candidates, len(teacher.observed))
    return {
        "obs": np.array(obs, np.float32).reshape(-1, n_obs),
        "label": pairs[:, 0],
        "dwa_label": pairs[:, 1],
        "episode": np.full(len(pairs), i, np.int64),
    }


def load_or_collect(
    data: DataConfig, out: Path, progress: bool = True, executor: Executor | None = None
) -> dict[str, dict[str, NDArray[Any]]]:
    """The three splits, read from out/data_<split>.npz when made with the same DataConfig,
    else collected (`_collect_kept`: an interrupted collection resumes at its next episode) and
    written atomically."""
    key = json.dumps(config_key(data), sort_keys=True)
    splits = {}
    for split in SPLITS:
        path = out / f"data_{split}.npz"
        if _made_with(path, key):  # else missing, stale or damaged (a truncated copy): collected again
            try:
                splits[split] = load_data(out, split)
                shutil.rmtree(_episodes_folder(path), ignore_errors=True)  # left if killed as it went
                continue
            except InputError:
                pass  # damaged past its key (a flipped byte in its arrays): collected again
        splits[split] = _collect_kept(path, key, partial(collect_split, data, split, progress, executor=executor))
    return splits


def _episodes_folder(path: Path) -> Path:
    """The hidden folder beside a split's data file where its episodes are kept as they end."""
    return path.with_name(f".{path.stem}.episodes")


def _collect_kept(
    path: Path, key: str, collect: Callable[..., dict[str, NDArray[Any]]], episode_key: str = ""
) -> dict[str, NDArray[Any]]:
    """`collect(keep=...)`'s arrays, written to `path` with `key`; the episodes are kept one by
    one (with `episode_key`, default `key`) in `_episodes_folder(path)` until then
    (`collect_split`), which then goes."""
    episodes = _episodes_folder(path)
    episodes.mkdir(parents=True, exist_ok=True)
    arrays = collect(keep=(episodes, episode_key or key))
    _save_arrays(path, arrays, key)
    shutil.rmtree(episodes, ignore_errors=True)
    return arrays


def load_data(folder: str | Path, split: str) -> dict[str, NDArray[Any]]:
    """The arrays of folder/data_<split>.npz (from a BC run folder), checked (`_check_data`);
    InputError if missing, damaged or inconsistent."""
    return _read_arrays(Path(folder) / f"data_{split}.npz", f"BC {split} data")


def _read_arrays(path: Path, what: str) -> dict[str, NDArray[Any]]:
    """`load_data` of one file (`what` names it in the error)."""
    try:
        inputs.check_zip_members(path, MAX_DATA_BYTES)
        with np.load(path) as f:
            arrays = {k: f[k] for k in ("obs", "label", "dwa_label", "episode")}
    except (ValueError, zipfile.BadZipFile, EOFError, zlib.error):  # numpy's ValueError suggests unpickling
        raise InputError(f"{path}: not an .npz archive of arrays (damaged, or another format)") from None
    except (OSError, KeyError) as exc:
        raise InputError(
            f"{path}: cannot read the {what} ({exc}); run `navlearn train bc` first, or point --data at its run folder"
        ) from None
    if problem := _check_data(arrays):
        raise InputError(f"{path}: not navlearn BC data ({problem})")
    return arrays


def _check_data(arrays: dict[str, NDArray[Any]]) -> str:
    """What is wrong with a split's arrays ("" if nothing): obs (N, D) finite float32; label,
    dwa_label (candidate indices >= 0; their bound is the model's, `offline_metrics`) and episode
    (N,) integers."""
    obs = arrays["obs"]
    if obs.ndim != 2 or obs.dtype != np.float32:
        return f"obs must be a (N, D) float32 array, got {obs.dtype} of shape {obs.shape}"
    if not np.isfinite(obs).all():
        return "obs holds NaN or inf"
    for name in ("label", "dwa_label", "episode"):
        a = arrays[name]
        if a.shape != (len(obs),) or not np.issubdtype(a.dtype, np.integer):
            return f"{name} must be {len(obs)} integers (one per observation), got {a.dtype} of shape {a.shape}"
        if name != "episode" and len(a) and a.min() < 0:
            return f"{name} must be candidate indices >= 0, got {a.min()}"
    return ""


def offline_metrics(model: SelectorMLP, arrays: dict[str, NDArray[Any]]) -> dict[str, float]:
    """On one split: loss (mean cross-entropy of z~ against the teacher), accuracy (share of
    argmax z~ equal to the teacher's index), dwa_accuracy (against the plain DWA's index) and
    episode_accuracy (mean over episodes of the per-episode accuracy: "Meta Val. Acc." on meta)."""
    k = model.config.n_candidates
    if len(arrays["label"]) and max(arrays["label"].max(), arrays["dwa_label"].max()) >= k:
        raise InputError(f"the labels must be candidate indices 0..{k - 1} of the model's lattice")
    model.eval()
    with torch.no_grad():
        logits = model(torch.from_numpy(arrays["obs"]))
        labels = torch.from_numpy(arrays["label"])
        loss = float(nn.functional.cross_entropy(logits, labels)) if len(labels) else float("nan")
        pred = logits.argmax(dim=1).numpy()
    hit = pred == arrays["label"]
    episodes = arrays["episode"]
    per_episode = [hit[episodes == e].mean() for e in np.unique(episodes)]
    return {
        "loss": loss,
        "accuracy": float(hit.mean()) if len(hit) else float("nan"),
        "dwa_accuracy": float((pred == arrays["dwa_label"]).mean()) if len(hit) else float("nan"),
        "episode_accuracy": float(np.mean(per_episode)) if per_episode else float("nan"),
        "samples": int(len(hit)),
        "episodes": len(per_episode),
    }


def _dagger_key(config: BCConfig, rnd: int) -> str:
    """What round `rnd`'s DAgger samples depend on: the round and the whole config (the driver
    is the model the earlier rounds trained)."""
    return json.dumps({"dagger_round": rnd, "config": asdict(config)}, sort_keys=True)


def _made_with(path: Path, key: str) -> bool:
    """Whether the data file `path` holds the key `key` (False if it is missing or unreadable)."""
    try:
        inputs.check_zip_members(path, MAX_DATA_BYTES)
        with np.load(path) as f:
            return str(f["config"]) == key
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError, zlib.error):
        return False


def dagger_data(
    config: BCConfig, out: Path, rnd: int, driver: NumpySelector, progress: bool, executor: Executor | None = None
) -> dict[str, Any]:
    """Round `rnd`'s DAgger samples on the training maps, read from out/data_dagger<rnd>.npz when
    this config's run made it (a resumed run), else collected with `driver` and written
    atomically (a file of another run, of another seed say, is replaced)."""
    path = out / f"data_dagger{rnd}.npz"
    key = _dagger_key(config, rnd)
    if _made_with(path, key):
        shutil.rmtree(_episodes_folder(path), ignore_errors=True)
        return load_data(out, f"dagger{rnd}")
    collect = partial(collect_split, config.data, "train", progress, driver, rnd * 100_000, executor)
    return _collect_kept(path, key, collect, f"{key} {_weights_digest(driver)}")


def _weights_digest(driver: NumpySelector) -> str:
    """A digest of a driver's weights: kept DAgger episodes are reused only under the same model
    (a resume may retrain the earlier round: more epochs change its best model)."""
    digest = hashlib.sha256()
    for array in (*driver.weights, *driver.biases):
        digest.update(np.ascontiguousarray(array).tobytes())
    return digest.hexdigest()[:16]


def _resumed_dagger_data(config: BCConfig, out: Path, rnd: int) -> dict[str, Any]:
    """Round `rnd`'s DAgger samples of the run last.pt resumes; InputError if the file is not
    this config's run's."""
    if not _made_with(out / f"data_dagger{rnd}.npz", _dagger_key(config, rnd)):
        raise InputError(
            f"{out / f'data_dagger{rnd}.npz'}: not the DAgger data of the run {out / 'last.pt'} resumes "
            "(missing, damaged, or of another run); use a new folder"
        )
    return load_data(out, f"dagger{rnd}")


def _save_arrays(path: Path, arrays: dict[str, NDArray[Any]], key: str) -> None:
    """Write a split's arrays and the key of what made them, atomically."""
    with atomic_path(path, suffix=".npz") as tmp:
        np.savez_compressed(
            tmp,
            config=np.array(key),
            obs=arrays["obs"],
            label=arrays["label"],
            dwa_label=arrays["dwa_label"],
            episode=arrays["episode"],
        )


@on_one_torch_thread
def train(
    config: BCConfig, out: str | Path, progress: bool = True, command: str = "", executor: Executor | None = None
) -> dict[str, Any]:
    """Collect (or reuse) the data (the teacher's episodes as tasks of `executor`, default this
    process), train (plain BC, then `dagger_rounds` DAgger rounds), write metrics.csv, last.pt and
    best.pt in `out`; returns the summary (also summary.json): the best epoch and Table VI's
    metrics of the final best.pt."""
    from tqdm import tqdm

    out = claim_folder(out, "train bc")
    torch.manual_seed(config.seed)
    config_dict = resume_key(config)
    last = out / "last.pt"
    state = load_checkpoint(last, config_dict, CHECKPOINT_FORMAT) if last.is_file() else None
    if state is not None and state["round"] > 0 and state.get("epochs", config.epochs) != config.epochs:
        raise ConfigError(
            f"{last} is in DAgger round {state['round']}, its earlier rounds trained with {state['epochs']} "
            "epochs each: epochs may change only during round 0; use a new folder"
        )  # the refusals before any data is collected again (a refused run overwrote the folder's data)
    if state is not None and state["round"] == 0:
        check_epochs(last, state["epoch"] + 1, config.epochs)
    dagger = [_resumed_dagger_data(config, out, r) for r in range(1, state["round"] + 1)] if state else []
    splits = load_or_collect(config.data, out, progress, executor)
    train_arrays, val_arrays = splits["train"], splits["val"]
    if len(train_arrays["label"]) == 0 or len(val_arrays["label"]) == 0:
        raise InputError("the teacher episodes gave no samples; use more episodes")
    mean, std = fit_scaling(train_arrays["obs"])
    model = SelectorMLP(replace(config.model, n_costs=len(config.data.dwa.observed)), mean, std)
    optimiser = torch.optim.AdamW(model.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    fresh: dict[str, Any] = {"val_loss": float("inf"), "epoch": -1}
    rnd, epoch, best, stale = 0, 0, dict(fresh), 0
    if state is not None:
        model.load_state_dict(state["model"])
        optimiser.load_state_dict(state["optimiser"])
        rnd, epoch, best, stale = state["round"], state["epoch"] + 1, state["best"], state["stale"]
        torch.set_rng_state(state["torch_rng"])
        if progress:
            print(f"resuming {last} at round {rnd}, epoch {epoch}", file=sys.stderr)
    save_yaml(config, out / "config.yaml")
    writer = tensorboard_writer(out)
    metrics_path = out / "metrics.csv"
    fields = ["round", "epoch", "train_samples", "train_loss", "val_loss", "val_accuracy", "val_dwa_accuracy"]
    if last.is_file():  # a row written after the checkpoint goes
        keep_rows(metrics_path, fields, lambda row: (int(row[0]), int(row[1])) < (rnd, epoch))
    else:
        with open(metrics_path, "w", newline="") as fh:
            csv.writer(fh).writerow(fields)
    parts = [train_arrays, *dagger]

    def save_checkpoint(rnd: int, epoch: int) -> None:
        """last.pt after `epoch` of round `rnd` (-1: at the round's start)."""
        state: dict[str, Any] = {"format": CHECKPOINT_FORMAT, "model": model.state_dict()}
        state.update(optimiser=optimiser.state_dict(), round=rnd, epoch=epoch, best=best, stale=stale)
        save_torch(last, {**state, "config": config_dict, "epochs": config.epochs, "torch_rng": torch.get_rng_state()})

    while rnd <= config.dagger_rounds:
        x = torch.from_numpy(np.concatenate([p["obs"] for p in parts]))
        y = torch.from_numpy(np.concatenate([p["label"] for p in parts]))
        bar = tqdm(range(epoch, config.epochs), desc=f"bc round {rnd}", unit="epoch", disable=not progress)
        for epoch in bar:
            if stale >= config.patience:
                break
            model.train()
            order = torch.randperm(len(y))
            total = 0.0
            for s in range(0, len(y), config.batch_size):
                idx = order[s : s + config.batch_size]
                loss = nn.functional.cross_entropy(model(x[idx]), y[idx])
                optimiser.zero_grad(set_to_none=True)
                loss.backward()
                optimiser.step()
                total += float(loss.detach()) * len(idx)
            val = offline_metrics(model, val_arrays)
            row = {
                "round": rnd,
                "epoch": epoch,
                "train_samples": len(y),
                "train_loss": total / len(y),
                "val_loss": val["loss"],
                "val_accuracy": val["accuracy"],
                "val_dwa_accuracy": val["dwa_accuracy"],
            }
            with open(metrics_path, "a", newline="") as fh:
                csv.writer(fh).writerow([row[f] for f in fields])
            if writer is not None:
                for name in fields[3:]:
                    writer.add_scalar(f"bc/{name}", row[name], rnd * config.epochs + epoch)
            bar.set_postfix(val_loss=f"{val['loss']:.3f}", val_acc=f"{val['accuracy']:.3f}")
            if val["loss"] < best["val_loss"]:
                best, stale = row, 0
                save_model(out / "best.pt", model, _card(config, splits, parts, row, command))
            else:
                stale += 1
            save_checkpoint(rnd, epoch)
        rnd, epoch, stale = rnd + 1, 0, 0
        if rnd <= config.dagger_rounds:  # best.pt is the last round's best until this round's first epoch
            best_model = load_model(out / "best.pt")[0]
            model.load_state_dict(best_model.state_dict())
            parts.append(dagger_data(config, out, rnd, NumpySelector.from_model(best_model), progress, executor))
            best = dict(fresh)  # each round keeps its own best; the last round's is the model
            save_checkpoint(rnd, -1)  # the round begun: resumed from these weights, not from best.pt
    if writer is not None:
        writer.close()
    best_model, card = load_model(out / "best.pt")
    table = {split: offline_metrics(best_model, splits[split]) for split in ("val", "meta")}
    summary = {"best_round": best["round"], "best_epoch": best["epoch"], "val": table["val"], "meta": table["meta"]}
    # the command and config that finished the run (a resume may have raised epochs after best.pt)
    card |= {"command": command, "config": json.loads(json.dumps(asdict(config))), "metrics": summary}
    save_model(out / "best.pt", best_model, card)
    write_text(out / "summary.json", json.dumps(summary, indent=2))
    return summary


def _card(
    config: BCConfig,
    splits: dict[str, dict[str, NDArray[Any]]],
    parts: list[dict[str, NDArray[Any]]],
    row: dict[str, Any],
    command: str,
) -> dict[str, Any]:
    """The model card of a BC model."""
    return {
        "method": "behaviour cloning on the teacher's candidate choices (navlearn.train.bc)",
        "command": command,
        "config": json.loads(json.dumps(asdict(config))),
        "data": {
            split: {
                "episodes": int(len(np.unique(a["episode"]))),
                "samples": int(len(a["label"])),
                "scenario_seeds": [SPLIT_SEED_BASE[split], SPLIT_SEED_BASE[split] + config.data.episodes[split] - 1],
            }
            for split, a in splits.items()
        }
        | {"dagger_samples": [int(len(p["label"])) for p in parts[1:]]},
        "metrics": {k: row[k] for k in ("round", "epoch", "val_loss", "val_accuracy")},
    }
