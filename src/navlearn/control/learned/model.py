"""The paper's candidate-selection MLP (torch) and its model file.

Network: the raw observation (`features.build_observation`: 7 + P K values, P per candidate,
`features.per_candidate`: 511 for the paper's, 700 for `motion`) -> feature scaling ->
Linear + ReLU per hidden layer -> Linear to 63 logits z. The validity-aware adjustment
z~ = z + beta * (1 - m), beta < 0, with m the validity flags read from the raw observation, is
part of `forward`, so behaviour cloning, the PPO actor and deployment all use the same z~.

Feature scaling (saved with the model as the buffers `mean` and `std`): x' = (x - mean) / std
per feature, mean and std measured on the behaviour-cloning training split; std is floored at
`STD_FLOOR` so a feature that never varied there (e.g. d_min capped at the lidar range) is only
centred, never blown up.

Model file: a torch checkpoint {"format": FORMAT, "config": SelectorConfig fields,
"state_dict": weights and scaling, "card": JSON-able model card (config, data, command,
metrics)}, read with `weights_only=True`.
"""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray
from torch import nn

from navlearn.checkpoint import load_torch, save_torch
from navlearn.config import check_kinds, check_range
from navlearn.control.learned.features import observation_size, validity_of
from navlearn.errors import ConfigError, InputError, first_line

FORMAT = "navlearn-learned-dwa-v1"
STD_FLOOR = 1e-2
"""Smallest feature standard deviation used for scaling [feature units]."""


MAX_LAYERS, MAX_WIDTH, MAX_WEIGHTS = 16, 4096, 20_000_000
"""Bounds on the selector's hidden layers and on its weights in all (80 MB of float32; the shipped
selectors have ~90 000), checked before a network is built from a file."""


@dataclass(frozen=True)
class SelectorConfig:
    """The selector network."""

    n_candidates: int = 63
    """K, candidates of the DWA lattice [-]."""
    n_costs: int = 4
    """Observed critic costs per candidate (the paper's four: obstacle, goal, speed, path) [-]."""
    hidden: tuple[int, ...] = (128, 128)
    """Widths of the hidden layers [-]."""
    beta: float = -10.0
    """Logit offset of an invalid candidate (z~ = z + beta (1 - m)); must be < 0 [-]."""

    def __post_init__(self) -> None:
        check_kinds("SelectorConfig", self)
        check_range("SelectorConfig", "n_candidates", self.n_candidates, 1, 2500)
        check_range("SelectorConfig", "n_costs", self.n_costs, 0, 64)
        if not isinstance(self.hidden, (tuple, list)) or not 1 <= len(self.hidden) <= MAX_LAYERS:
            shown = f"{self.hidden!r:.80}"
            raise ConfigError(f"SelectorConfig.hidden must list 1 to {MAX_LAYERS} layer widths, got {shown}")
        for i, width in enumerate(self.hidden):
            check_range("SelectorConfig", f"hidden[{i}]", width, 1, MAX_WIDTH, integer=True)
        sizes = (self.obs_size, *self.hidden, self.n_candidates)
        weights = sum((a + 1) * b for a, b in zip(sizes[:-1], sizes[1:], strict=False))
        if weights > MAX_WEIGHTS:
            raise ConfigError(f"SelectorConfig: {weights} weights are over the limit of {MAX_WEIGHTS}")
        check_range("SelectorConfig", "beta", self.beta)
        if not self.beta < 0:
            raise ConfigError(f"SelectorConfig.beta must be < 0 (a penalty on invalid candidates), got {self.beta}")
        object.__setattr__(self, "hidden", tuple(int(h) for h in self.hidden))

    @property
    def obs_size(self) -> int:
        """7 + (n_costs + 4) K (511 for the paper's lattice and critics)."""
        return observation_size(self.n_candidates, self.n_costs)


class SelectorMLP(nn.Module):
    """Observation (B, 7 + P K) -> adjusted logits z~ (B, K); see the module docstring."""

    mean: torch.Tensor
    std: torch.Tensor

    def __init__(
        self, config: SelectorConfig, mean: NDArray[np.floating] | None = None, std: NDArray[np.floating] | None = None
    ) -> None:
        super().__init__()
        self.config = config
        d = config.obs_size
        m = np.zeros(d, np.float32) if mean is None else np.asarray(mean, np.float32)
        s = np.ones(d, np.float32) if std is None else np.maximum(np.asarray(std, np.float32), STD_FLOOR)
        if m.shape != (d,) or s.shape != (d,) or not (np.isfinite(m).all() and np.isfinite(s).all()):
            raise InputError(f"feature mean and std must be finite ({d},) arrays, got {m.shape} and {s.shape}")
        self.register_buffer("mean", torch.from_numpy(m.copy()))
        self.register_buffer("std", torch.from_numpy(s.copy()))
        layers: list[nn.Module] = []
        width = d
        for h in config.hidden:
            layers += [nn.Linear(width, h), nn.ReLU()]
            width = h
        layers.append(nn.Linear(width, config.n_candidates))
        self.net = nn.Sequential(*layers)

    def logits(self, obs: torch.Tensor) -> torch.Tensor:
        """Raw logits z (B, K) of raw observations (B, 7 + P K)."""
        return self.net((obs - self.mean) / self.std)

    def adjust(self, logits: torch.Tensor, obs: torch.Tensor) -> torch.Tensor:
        """z~ = z + beta (1 - m), m from the raw observations."""
        return logits + self.config.beta * (1.0 - validity_of(obs, self.config.n_costs))

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.adjust(self.logits(obs), obs)


def fit_scaling(obs: NDArray[np.floating]) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """Per-feature (mean, std) of training observations (N, D), std floored at STD_FLOOR."""
    x = np.asarray(obs, np.float64)
    return x.mean(axis=0).astype(np.float32), np.maximum(x.std(axis=0), STD_FLOOR).astype(np.float32)


def save_model(path: str | os.PathLike[str], model: SelectorMLP, card: dict[str, Any]) -> Path:
    """Write the model file atomically (see the module docstring)."""
    payload = {"format": FORMAT, "config": asdict(model.config), "state_dict": model.state_dict(), "card": card}
    return save_torch(path, payload)  # `plain` makes the tuples lists, the tensors CPU copies


def load_model(path: str | os.PathLike[str]) -> tuple[SelectorMLP, dict[str, Any]]:
    """(model in eval mode, model card) of a model file; InputError if it is missing, corrupt or
    not a learned-DWA model."""
    path = Path(path)
    if path.is_dir():  # a run folder: say which file it holds
        held = f" (its model file: {path / 'best.pt'})" if (path / "best.pt").is_file() else ""
        raise InputError(f"{path} is a folder, not a learned-DWA model file{held}")
    if not path.is_file():
        raise InputError(f"{path}: no such learned-DWA model file")
    if path.suffix.lower() == ".onnx":  # it would read as "not a torch file, or truncated"
        raise InputError(
            f"{path}: an ONNX selector runs the local planner (simulate, evaluate local, the ROS node); "
            "this needs the .pt model file it was exported from"
        )
    payload = load_torch(path, "learned-DWA model", FORMAT)
    try:
        model = SelectorMLP(SelectorConfig(**payload["config"]))
        model.load_state_dict(payload["state_dict"])
    except ConfigError as exc:
        raise InputError(f"{path}: {exc}") from None
    except (KeyError, TypeError, RuntimeError) as exc:
        raise InputError(f"{path}: the weights do not match the model config ({first_line(exc)})") from None
    if not all(torch.isfinite(v).all() for v in model.state_dict().values()):
        raise InputError(f"{path}: the model holds non-finite weights")
    if not bool((model.std > 0).all()):
        raise InputError(f"{path}: the model's feature scales (std) must be > 0")
    card = payload.get("card", {})
    if not isinstance(card, dict):
        raise InputError(f"{path}: the model card must be a mapping, got {type(card).__name__}")
    return model.eval(), dict(card)
