"""Train the neural global planner from the A* expert dataset.

As in the paper: AdamW (lr 3e-4, weight decay 1e-4), batch 64, loss = cross-entropy on the
expert's next action + lambda_path x BCE-with-logits on the expert path mask (the path from the
current cell to the goal), mixed precision on CUDA, augmentation by the 8 symmetries of the
square with the action labels remapped. The fast variant, whose encoder does not see the current
cell, trains by episode instead: a batch is `episodes_per_batch` episodes, each encoded once,
the cross-entropy averaged over all their states (expert path and recovery states) and the path
mask being the episode's whole expert path (`ExpertEpisodes`); and, beyond the paper, it is also
taught at `dense_cells` cells per episode off the path, with lambda_dense x -log P(an optimal
move) from the expert's cost-to-go (`cost_to_go`), so the compounding errors of a rollout that
leaves the path meet trained states; with `rollout_states`, also at the cells the model's own
rollout visited at the start of the epoch, entered by its own moves (DAgger-style: the states a
drifting rollout visits, labelled by the expert). Validation loss is the paper's loss (no dense term) for
both variants. Every epoch: train and validation loss, validation action accuracy, and the
rollout success rate on validation episodes (masked greedy rollout from the episode's start);
metrics.csv; an atomic checkpoint (last.pt), and best.pt chosen by rollout success rate (the
paper's finding: one-step accuracy alone does not pick the best planner); TensorBoard scalars in
out/tb when tensorboard is installed. An interrupted run resumes from last.pt (with the same
config and dataset; only `epochs` may grow) to the same result as a run never interrupted: the
checkpoint holds every random state the epochs draw from (torch's, the shuffling's and the
datasets'). Deterministic under a seed on the CPU.
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn
from torch.utils.data import DataLoader, Dataset

from navlearn.atomic import write_text
from navlearn.checkpoint import load_torch
from navlearn.config import MAX_SEED, check_kinds, check_range, save_yaml
from navlearn.errors import ConfigError
from navlearn.paths import claim_folder
from navlearn.planning.base import PlanStatus, cells_to_actions
from navlearn.planning.neural.augment import ACTION_MAPS, remap_move_masks, transform_array, transform_cells
from navlearn.planning.neural.cost_to_go import optimal_moves
from navlearn.planning.neural.dataset import ExpertSplit, load_split, read_meta
from navlearn.planning.neural.encoding import encode, one_hot, static_channels
from navlearn.planning.neural.model import FORMAT, NO_MOVE, FastNet, ModelConfig, build_model, load_model, save_model
from navlearn.planning.neural.planner import rollout
from navlearn.train.common import check_epochs, keep_rows, load_checkpoint, resume_key, tensorboard_writer


@dataclass(frozen=True)
class TrainConfig:
    """Training settings."""

    model: ModelConfig = field(default_factory=ModelConfig)
    """The network (`navlearn.planning.neural.model.ModelConfig`)."""
    epochs: int = 10
    """Passes over the training split [-]."""
    batch_size: int = 64
    """Samples per batch (paper variant)."""
    episodes_per_batch: int = 8
    """Episodes per batch (fast variant)."""
    lr: float = 3e-4
    """AdamW learning rate."""
    cosine: bool = False
    """Decay the learning rate to 0 over `epochs` on a cosine (the paper: constant)."""
    weight_decay: float = 1e-4
    """AdamW weight decay [-]."""
    lambda_path: float = 0.5
    """Weight of the auxiliary path-mask loss."""
    dense_cells: int = 256
    """Fast variant: cells per episode also taught their optimal moves (`cost_to_go`; 0: off)."""
    lambda_dense: float = 1.0
    """Weight of that dense loss."""
    rollout_states: int = 0
    """Fast variant: at each epoch's start the model rolls out every training episode (the
    paper's rollout), and up to this many of the cells it visited per episode join the dense
    cells, entered by its own moves (0: off)."""
    augment: bool = True
    """Random symmetry of the square per sample."""
    rollout_episodes: int = 50
    """Validation episodes rolled out each epoch."""
    max_steps_per_epoch: int | None = None
    """Cap on batches per epoch (None: the whole split)."""
    init: str | None = None
    """A checkpoint of the same network (or of the same without `heading`) whose weights start the
    run (fine-tuning; None: random)."""
    seed: int = 0
    """Seed of the initialisation, batches and augmentation [-]."""

    def __post_init__(self) -> None:
        check_kinds("TrainConfig", self)
        check_range("TrainConfig", "epochs", self.epochs, 1, 10_000)
        check_range("TrainConfig", "seed", self.seed, 0, MAX_SEED)
        check_range("TrainConfig", "batch_size", self.batch_size, 1, 65_536)
        check_range("TrainConfig", "episodes_per_batch", self.episodes_per_batch, 1, 65_536)
        check_range("TrainConfig", "lr", self.lr, 0.0, 1.0, low_open=True)
        check_range("TrainConfig", "lambda_path", self.lambda_path, 0.0)
        check_range("TrainConfig", "dense_cells", self.dense_cells, 0, 1_000_000)
        check_range("TrainConfig", "lambda_dense", self.lambda_dense, 0.0)
        check_range("TrainConfig", "rollout_states", self.rollout_states, 0, 1_000_000)
        if self.rollout_states and self.model.variant != "fast":
            raise ConfigError("TrainConfig.rollout_states needs the fast variant")
        check_range("TrainConfig", "weight_decay", self.weight_decay, 0.0)
        check_range("TrainConfig", "rollout_episodes", self.rollout_episodes, 1, 1_000_000)
        if self.max_steps_per_epoch is not None:
            check_range("TrainConfig", "max_steps_per_epoch", self.max_steps_per_epoch, 1, 10_000_000)


class ExpertTensors(Dataset[tuple[torch.Tensor, int, torch.Tensor]]):
    """Samples of a split as (input (5, S, S), action, path mask (S, S)), built on the fly."""

    def __init__(self, split: ExpertSplit, augment: bool, seed: int) -> None:
        self.split = split
        self.augment = augment
        self.rng = np.random.default_rng(seed)

    def __len__(self) -> int:
        return len(self.split)

    def __getitem__(self, i: int) -> tuple[torch.Tensor, int, torch.Tensor]:
        coarse, current, goal, action, path = self.split.sample(i)
        x: np.ndarray = encode(static_channels(coarse), current, goal)
        mask: np.ndarray = np.zeros(coarse.shape, np.float32)
        mask[path[:, 0], path[:, 1]] = 1.0
        if self.augment:
            t = int(self.rng.integers(8))
            x, mask, action = transform_array(x, t), transform_array(mask, t), int(ACTION_MAPS[t, action])
        return torch.from_numpy(np.ascontiguousarray(x)), action, torch.from_numpy(np.ascontiguousarray(mask))


Episode = tuple[torch.Tensor, ...]


class ExpertEpisodes(Dataset[Episode]):
    """Episodes of a split as (static channels (3, S, S), goal plane (S, S), expert path mask
    (S, S), state cells (n, 2), expert actions (n,), the moves that entered the states (n,),
    dense cells (m, 2), their optimal-move bit masks (m,), the moves that entered them (m,)):
    the states are the expert path's cells but the goal, each entered by the expert's previous
    move (the first by `NO_MOVE`), and the recovery states (`NO_MOVE`: the expert plans afresh
    from them);
    the dense cells are up to `dense_cells` cells drawn among those with a route to the goal,
    labelled by `cost_to_go.optimal_moves` (computed once per episode, then cached), entered by a
    random move with `headings` (the labels hold for any: the cost-to-go has no turning term),
    else `NO_MOVE`, and up to `rollout_states` of the cells in `visited` (`visit_rollouts`) with
    the moves that entered them."""

    def __init__(
        self,
        split: ExpertSplit,
        augment: bool,
        seed: int,
        dense_cells: int = 0,
        cost_weight: float = 3.0,
        headings: bool = False,
        rollout_states: int = 0,
    ):
        self.split = split
        self.augment = augment
        self.rng = np.random.default_rng(seed)
        self.dense_cells = dense_cells
        self.cost_weight = cost_weight
        self.headings = headings
        self.rollout_states = rollout_states
        self.by_episode = [np.flatnonzero(split.samples[:, 0] == e) for e in range(split.episodes)]
        self._moves: dict[int, np.ndarray] = {}
        self.visited: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        """Per episode: the cells (n, 2) a rollout of the model visited and the moves (n,) that
        entered them (`visit_rollouts`)."""

    def __len__(self) -> int:
        return self.split.episodes

    def _optimal(self, e: int, coarse: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """The episode's optimal-move masks (S, S) (`cost_to_go.optimal_moves`, cached)."""
        if e not in self._moves:
            self._moves[e] = optimal_moves(coarse, goal, self.cost_weight)
        return self._moves[e]

    def _dense(self, e: int, coarse: np.ndarray, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        grid = self._optimal(e, coarse, goal)
        cells = np.argwhere(grid > 0)
        masks = grid[cells[:, 0], cells[:, 1]]
        if len(cells) > self.dense_cells:
            pick = self.rng.choice(len(cells), self.dense_cells, replace=False)
            cells, masks = cells[pick], masks[pick]
        return cells, masks

    def __getitem__(self, e: int) -> Episode:
        coarse = self.split.arrays["coarse"][e]
        path = self.split.episode_path(e)
        size = coarse.shape[0]
        rows = self.by_episode[e]
        states = [self.split.sample(int(i)) for i in rows]
        cells = np.array([st[1] for st in states], np.int64).reshape(-1, 2)
        actions = np.array([st[3] for st in states], np.int64)
        entered = self._entered(path, self.split.samples[rows])
        dense, moves = self._dense(e, coarse, path[-1]) if self.dense_cells else (np.zeros((0, 2), np.int64),) * 2
        moves = moves.astype(np.uint8).reshape(-1)
        dense_entered = (
            self.rng.integers(0, NO_MOVE + 1, len(moves)) if self.headings else np.full(len(moves), NO_MOVE)
        ).astype(np.int64)
        if self.rollout_states and e in self.visited:
            seen, seen_entered = self._visited_states(e, coarse, path[-1])
            dense = np.concatenate([dense.reshape(-1, 2), seen])
            moves = np.concatenate([moves, self._optimal(e, coarse, path[-1])[seen[:, 0], seen[:, 1]]])
            dense_entered = np.concatenate([dense_entered, seen_entered])
        static: np.ndarray = static_channels(coarse)
        goal: np.ndarray = one_hot(path[-1], size)
        mask: np.ndarray = np.zeros(coarse.shape, np.float32)
        mask[path[:, 0], path[:, 1]] = 1.0
        if self.augment:
            t = int(self.rng.integers(8))
            static, goal, mask = transform_array(static, t), transform_array(goal, t), transform_array(mask, t)
            cells, actions = transform_cells(cells, size, t), ACTION_MAPS[t, actions]
            entered, dense_entered = _remap_entered(entered, t), _remap_entered(dense_entered, t)
            dense, moves = transform_cells(dense, size, t), remap_move_masks(moves, t)
        arrays = (static, goal, mask, cells, actions, entered, dense.astype(np.int64), moves, dense_entered)
        return tuple(torch.from_numpy(np.ascontiguousarray(v)) for v in arrays)

    def _visited_states(self, e: int, coarse: np.ndarray, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Up to `rollout_states` of the episode's visited cells that have an optimal move, and
        the moves that entered them."""
        cells, entered = self.visited[e]
        grid = self._optimal(e, coarse, goal)
        keep = np.flatnonzero(grid[cells[:, 0], cells[:, 1]] > 0)
        if len(keep) > self.rollout_states:
            keep = self.rng.choice(keep, self.rollout_states, replace=False)
        return cells[keep], entered[keep]

    @staticmethod
    def _entered(path: np.ndarray, samples: np.ndarray) -> np.ndarray:
        """The move into each state (samples' rows (episode, kind, index)): the expert's move from
        path[index - 1] for path states after the first, else `NO_MOVE`."""
        entered = np.full(len(samples), NO_MOVE, np.int64)
        later = (samples[:, 1] == 0) & (samples[:, 2] > 0)
        index = samples[later, 2]
        if len(index):
            entered[later] = cells_to_actions(path)[index - 1]
        return entered


def _remap_entered(entered: np.ndarray, t: int) -> np.ndarray:
    """Entering moves after symmetry t (`NO_MOVE` stays)."""
    return np.where(entered == NO_MOVE, NO_MOVE, ACTION_MAPS[t, np.minimum(entered, NO_MOVE - 1)])


def collate_episodes(items: list[Episode]) -> tuple[torch.Tensor, ...]:
    """Episodes -> (static, goal, mask) stacked; (cells, actions, entering moves, episode index)
    and (dense cells, move masks, entering moves, episode index) concatenated."""
    static, goal, mask, cells, actions, entered, dense, moves, dense_entered = zip(*items, strict=True)

    def index(parts: tuple[torch.Tensor, ...]) -> torch.Tensor:
        return torch.cat([torch.full((len(p),), i, dtype=torch.int64) for i, p in enumerate(parts)])

    return (
        torch.stack(static),
        torch.stack(goal),
        torch.stack(mask),
        torch.cat(cells),
        torch.cat(actions),
        torch.cat(entered),
        index(actions),
        torch.cat(dense),
        torch.cat(moves),
        torch.cat(dense_entered),
        index(moves),
    )


def batch_loss(
    model: nn.Module, batch: tuple[torch.Tensor, ...], lambda_path: float, device: str, lambda_dense: float = 0.0
) -> tuple[torch.Tensor, int, int]:
    """(mean loss, states, correct actions) of a sample batch (x, a, m) or an episode batch. The
    episode loss adds lambda_dense x the mean negative log-probability of choosing any optimal
    move at the dense cells."""
    batch = tuple(t.to(device) for t in batch)
    if len(batch) == 3:
        x, a, m = batch
        logits, path = model(x)
        dense_loss = torch.zeros((), device=device)
    else:
        assert isinstance(model, FastNet)
        static, goal, m, cells, a, entered, index, dense, moves, dense_entered, dense_index = batch
        features = model.encode(static, goal)
        logits = model.logits_at(features, cells, index, entered)
        path = model.path_head(features)[:, 0]
        dense_loss = torch.zeros((), device=device)
        if lambda_dense > 0 and len(dense):
            log_p = torch.log_softmax(model.logits_at(features, dense, dense_index, dense_entered).float(), dim=1)
            optimal = ((moves[:, None].long() >> torch.arange(8, device=device)) & 1).bool()
            dense_loss = -torch.logsumexp(log_p.masked_fill(~optimal, -torch.inf), dim=1).mean()
    loss = (
        nn.functional.cross_entropy(logits, a)
        + lambda_path * nn.functional.binary_cross_entropy_with_logits(path, m)
        + lambda_dense * dense_loss
    )
    return loss, len(a), int((logits.argmax(dim=1) == a).sum())


def _loader(
    split: ExpertSplit, config: TrainConfig, train: bool, cost_weight: float, generator: torch.Generator | None = None
) -> DataLoader[Any]:
    """Batches of a split in the form of the model's variant."""
    seed = config.seed if train else 0
    aug = config.augment and train
    if config.model.variant == "fast":
        dense = config.dense_cells if train else 0
        visits = config.rollout_states if train else 0
        episodes = ExpertEpisodes(split, aug, seed, dense, cost_weight, config.model.heading, visits)
        return DataLoader(
            episodes, config.episodes_per_batch, shuffle=train, generator=generator, collate_fn=collate_episodes
        )
    return DataLoader(ExpertTensors(split, aug, seed), config.batch_size, shuffle=train, generator=generator)


def _device() -> str:
    return "cuda" if torch.cuda.is_available() else "cpu"


def _evaluate(model: nn.Module, loader: DataLoader[Any], lambda_path: float, device: str) -> tuple[float, float]:
    """(loss averaged over batches, action accuracy over states) of a loader."""
    model.eval()
    total, correct, n, batches = 0.0, 0, 0, 0
    with torch.no_grad():
        for batch in loader:
            loss, count, right = batch_loss(model, batch, lambda_path, device)
            total, correct, n, batches = total + float(loss), correct + right, n + count, batches + 1
    return total / max(batches, 1), correct / max(n, 1)


@torch.no_grad()
def visit_rollouts(model: FastNet, episodes: ExpertEpisodes, device: str) -> None:
    """Roll the model out (the paper's rollout) on every episode of `episodes` from its expert
    path's start and keep, per episode, the cells visited before the goal and the moves that
    entered them (`ExpertEpisodes.visited`)."""
    model.eval()
    split = episodes.split
    for e in range(split.episodes):
        path = split.episode_path(e)
        static = static_channels(split.arrays["coarse"][e])
        cells = rollout(model, static, path[0], path[-1], 4 * static.shape[-1], device).cells
        entered = np.concatenate([[NO_MOVE], cells_to_actions(cells)])
        reached = (cells[-1] == path[-1]).all()
        n = len(cells) - 1 if reached else len(cells)
        episodes.visited[e] = (cells[:n].copy(), entered[:n].astype(np.int64))


def rollout_success(model: nn.Module, split: ExpertSplit, episodes: int, device: str) -> float:
    """Share of the first `episodes` episodes whose masked rollout from the start reaches the goal."""
    model.eval()
    n_ep = min(episodes, split.episodes)
    ok = 0
    for e in range(n_ep):
        path = split.episode_path(e)
        static = static_channels(split.arrays["coarse"][e])
        ok += rollout(model, static, path[0], path[-1], 4 * static.shape[-1], device).status is PlanStatus.OK  # type: ignore[arg-type]
    return ok / max(n_ep, 1)


def train(config: TrainConfig, data: str | Path, out: str | Path, progress: bool = True) -> dict[str, Any]:
    """Train on the dataset in `data`, writing metrics.csv, last.pt and best.pt in `out`;
    returns the best checkpoint's metrics."""
    from tqdm import tqdm

    out = Path(out)
    device = _device()
    torch.manual_seed(config.seed)
    train_split, val_split = load_split(data, "train"), load_split(data, "val")
    size = train_split.arrays["coarse"].shape[-1]
    if size != config.model.size:
        raise ConfigError(f"the dataset has S = {size} but ModelConfig.size = {config.model.size}")
    model = build_model(config.model).to(device)
    if config.init is not None:
        start_model, start_config = load_model(config.init, device)
        if start_config != config.model and replace(start_config, heading=True) != config.model:
            raise ConfigError(
                f"--init {config.init} holds {start_config}, not the {config.model} being trained (its size S is the "
                "dataset's; give the model's --variant, --width and --bottleneck)"
            )
        # a model without `heading` starts one with it: the heading table stays zero (the same logits)
        model.load_state_dict(start_model.state_dict(), strict=start_config.heading == config.model.heading)
    optimiser = torch.optim.AdamW(model.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    scaler = torch.amp.GradScaler("cuda", enabled=device == "cuda")
    config_dict = resume_key(config)
    meta = read_meta(data)
    dataset = _dataset_digest(meta)
    generator = torch.Generator().manual_seed(config.seed)
    train_loader = _loader(train_split, config, True, float(meta["config"]["cost_weight"]), generator)
    val_loader = _loader(val_split, config, False, float(meta["config"]["cost_weight"]))
    claim_folder(out, "train global")  # once the data and --init are checked: a refused run leaves no folder
    start_epoch, best = 0, {"rollout_success": -1.0}
    last = out / "last.pt"
    metrics_path = out / "metrics.csv"
    fields = ["epoch", "train_loss", "val_loss", "val_action_accuracy", "rollout_success"]
    if last.is_file():
        state = load_checkpoint(last, config_dict, FORMAT)
        if "dataset" not in state:
            raise ConfigError(f"{last} is from an older navlearn, whose runs resume differently; use a new folder")
        if state["dataset"] != dataset:
            raise ConfigError(f"{last} was trained on another dataset than {data}; use a new folder")
        check_epochs(last, state["epoch"] + 1, config.epochs)
        if config.cosine and state.get("epochs", config.epochs) != config.epochs:  # (runs before it was kept)
            raise ConfigError(
                f"{last} decays its learning rate over {state['epochs']} epochs (--cosine): resuming it with --epochs "
                f"{config.epochs} would make a model its config does not describe; give --epochs {state['epochs']}, "
                "or use a new folder"
            )
        if state.get("threads", torch.get_num_threads()) != torch.get_num_threads():
            raise ConfigError(
                f"{last} was trained on {state['threads']} torch threads, this process has {torch.get_num_threads()}: "
                f"the results depend on it; resume with OMP_NUM_THREADS={state['threads']}, or use a new folder"
            )
        if progress:
            print(f"resuming {last} at epoch {state['epoch'] + 1} of {config.epochs}", file=sys.stderr)
        model.load_state_dict(state["state_dict"])
        optimiser.load_state_dict(state["optimiser"])
        start_epoch, best = state["epoch"] + 1, state["best"]
        torch.set_rng_state(state["torch_rng"])
        generator.set_state(state["loader_rng"])
        for loader, key in ((train_loader, "train_data_rng"), (val_loader, "val_data_rng")):
            loader.dataset.rng.bit_generator.state = state[key]  # type: ignore[attr-defined]
        keep_rows(metrics_path, fields, lambda row: int(row[0]) < start_epoch)  # one written after last.pt goes
    else:
        with open(metrics_path, "w", newline="") as fh:
            csv.writer(fh).writerow(fields)
    save_yaml(config, out / "config.yaml")
    steps_per_epoch = min(len(train_loader), config.max_steps_per_epoch or len(train_loader))
    total_steps = max(1, steps_per_epoch * config.epochs)
    writer = tensorboard_writer(out)
    for epoch in range(start_epoch, config.epochs):
        if config.rollout_states:
            assert isinstance(model, FastNet) and isinstance(train_loader.dataset, ExpertEpisodes)
            visit_rollouts(model, train_loader.dataset, device)
        model.train()
        total, n = 0.0, 0
        bar = tqdm(train_loader, desc=f"epoch {epoch}", unit="batch", disable=not progress, leave=False)
        for step, batch in enumerate(bar):
            if config.max_steps_per_epoch is not None and step >= config.max_steps_per_epoch:
                break
            if config.cosine:
                for group in optimiser.param_groups:
                    group["lr"] = (
                        config.lr
                        * 0.5
                        * (1 + math.cos(math.pi * min(1.0, (epoch * steps_per_epoch + step) / total_steps)))
                    )
            with torch.autocast(device_type="cuda", enabled=device == "cuda"):
                loss, count, _ = batch_loss(model, batch, config.lambda_path, device, config.lambda_dense)
            optimiser.zero_grad(set_to_none=True)
            scaler.scale(loss).backward()
            scaler.step(optimiser)
            scaler.update()
            total += float(loss.detach()) * count
            n += count
        val_loss, val_acc = _evaluate(model, val_loader, config.lambda_path, device)
        success = rollout_success(model, val_split, config.rollout_episodes, device)
        row = {
            "epoch": epoch,
            "train_loss": total / max(n, 1),
            "val_loss": val_loss,
            "val_action_accuracy": val_acc,
            "rollout_success": success,
        }
        with open(metrics_path, "a", newline="") as fh:
            csv.writer(fh).writerow([row[f] for f in fields])
        if writer is not None:
            for name in fields[1:]:
                writer.add_scalar(f"global/{name}", row[name], epoch)
        if success > best["rollout_success"]:
            best = row
            save_model(out / "best.pt", model, config.model, metrics=row)
        save_model(
            last,
            model,
            config.model,
            metrics=row,
            optimiser=optimiser.state_dict(),
            epoch=epoch,
            best=best,
            config=config_dict,
            dataset=dataset,
            epochs=config.epochs,
            threads=torch.get_num_threads(),
            torch_rng=torch.get_rng_state(),
            loader_rng=generator.get_state(),
            train_data_rng=train_loader.dataset.rng.bit_generator.state,  # type: ignore[attr-defined]
            val_data_rng=val_loader.dataset.rng.bit_generator.state,  # type: ignore[attr-defined]
        )
    if writer is not None:
        writer.close()
    final = load_torch(last, "checkpoint", FORMAT)["metrics"]
    write_text(out / "table_i.md", table_i(best, final, config.rollout_episodes))
    return best


def _dataset_digest(meta: dict[str, Any]) -> str:
    """A dataset's identity: the SHA-256 of its config and shard checksums (meta.json's)."""
    return hashlib.sha256(json.dumps([meta["config"], meta["shards"]], sort_keys=True).encode()).hexdigest()


def table_i(best: dict[str, Any], final: dict[str, Any], rollout_episodes: int) -> str:
    """The paper's Table I (Markdown): validation loss, action accuracy and rollout success rate
    of the best (by rollout success) and the final checkpoint."""
    lines = [
        f"Table I: validation metrics (rollout success on the first {rollout_episodes} validation episodes)",
        "",
        "| Checkpoint | Epoch | Val. loss | Val. action accuracy (%) | Rollout success (%) |",
        "|---|---|---|---|---|",
    ]
    for name, row in (("best", best), ("final", final)):
        lines.append(
            f"| {name} | {row['epoch']} | {row['val_loss']:.4f} | {100 * row['val_action_accuracy']:.2f} "
            f"| {100 * row['rollout_success']:.2f} |"
        )
    return "\n".join(lines) + "\n"
