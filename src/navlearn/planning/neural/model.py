"""The neural planner's networks (torch).

Both take the 5-channel input x (B, 5, S, S) of `encoding` and return (action logits (B, 8),
path-mask logits (B, S, S)); the path head is the auxiliary output used only in training.

- `PaperNet`, the paper's design: a shared convolutional encoder over all 5 channels (three
  stride-2 stages), an action head (pooled features -> MLP -> 8 logits) and a path head (a
  transposed-convolution decoder back to S x S). Planning runs the whole network at every step.
- `FastNet`, for CPU deployment: the encoder sees only what is fixed during a query (occupancy,
  cost, unknown and two goal-offset planes (goal - cell) / S) and keeps full resolution (a small
  U-Net); it runs once per query. The action head is a small MLP over the 3 x 3 feature patch of a
  cell, stored as convolutions (3 x 3, then 1 x 1) and applied only at the cells asked for: in torch
  for training (`logits_at`), in a numba kernel during a rollout (`rollout_arrays`). The position
  channel only says which cell to read. With `heading`, the head's hidden layer also adds a learnt
  vector of the move that entered the cell (8 moves, or `NO_MOVE` at a rollout's first cell): the A*
  expert's turning penalty makes its next move depend on that move, which no map channel shows.
  Since nothing but the read-out depends on the current cell, training encodes each episode once and
  reads all its states (`navlearn.train.global_planner`), and the path head's target is the
  episode's whole expert path. Same training script, same loss formula.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray
from torch import Tensor, nn
from torch.nn import functional as F

from navlearn.checkpoint import load_torch, save_torch
from navlearn.config import check_kinds, check_range
from navlearn.errors import ConfigError, InputError, first_line, require_file
from navlearn.planning.neural import NO_MOVE
from navlearn.planning.neural.encoding import N_CHANNELS

VARIANTS = ("paper", "fast")
FORMAT = "navlearn-neural-global-v1"
"""Checkpoint format: {"format": FORMAT, "model_config": ModelConfig fields, "state_dict": the
network's tensors, "metrics": numbers} (+ the training state in a run's last.pt)."""


@dataclass(frozen=True)
class ModelConfig:
    """Network settings."""

    variant: str = "fast"
    """"paper" or "fast" (module docstring)."""
    size: int = 64
    """Input side S (a multiple of 8)."""
    width: int = 32
    """Channels of the first stage."""
    bottleneck: int = 4
    """Fast variant: extra 3 x 3 blocks at 1/8 resolution (cheap; they widen the receptive field
    to the whole window, which dead-end corridors need)."""
    heading: bool = False
    """Fast variant: the action head also sees the move that entered the cell (module docstring)."""

    def __post_init__(self) -> None:
        check_kinds("ModelConfig", self)
        if self.variant not in VARIANTS:
            raise ConfigError(f"ModelConfig.variant must be one of {VARIANTS}, got {self.variant!r}")
        check_range("ModelConfig", "size", self.size, 8, 1024)
        check_range("ModelConfig", "width", self.width, 4, 512)
        check_range("ModelConfig", "bottleneck", self.bottleneck, 0, 64)
        if self.size % 8:
            raise ConfigError(f"ModelConfig.size must be a multiple of 8, got {self.size}")
        if self.heading and self.variant != "fast":
            raise ConfigError("ModelConfig.heading needs the fast variant")


def _block(cin: int, cout: int, stride: int = 1) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, 1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class PaperNet(nn.Module):
    """Shared encoder, action head and auxiliary path head over the 5 input channels."""

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        w = config.width
        self.encoder = nn.Sequential(
            _block(N_CHANNELS, w), _block(w, 2 * w, 2), _block(2 * w, 4 * w, 2), _block(4 * w, 4 * w, 2)
        )
        self.action_head = nn.Sequential(
            nn.AdaptiveAvgPool2d(4), nn.Flatten(), nn.Linear(4 * w * 16, 256), nn.ReLU(inplace=True), nn.Linear(256, 8)
        )
        self.path_head = nn.Sequential(
            nn.ConvTranspose2d(4 * w, 2 * w, 2, 2),
            nn.ReLU(inplace=True),
            nn.ConvTranspose2d(2 * w, w, 2, 2),
            nn.ReLU(inplace=True),
            nn.ConvTranspose2d(w, w, 2, 2),
            nn.ReLU(inplace=True),
            nn.Conv2d(w, 1, 1),
        )

    def forward(self, x: Tensor) -> tuple[Tensor, Tensor]:
        features = self.encoder(x)
        return self.action_head(features), self.path_head(features)[:, 0]


def goal_offsets(goal_plane: Tensor) -> Tensor:
    """(B, 2, S, S) planes (goal_row - row, goal_col - col) / S from one-hot goal planes (B, S, S)."""
    b, s, _ = goal_plane.shape
    idx = torch.arange(s, device=goal_plane.device, dtype=torch.float32)
    plane = goal_plane.float()
    gr, gc = (plane.sum(dim=2) * idx).sum(dim=1), (plane.sum(dim=1) * idx).sum(dim=1)  # the one 1's row, col
    dr = (gr[:, None, None] - idx[None, :, None]).expand(b, s, s)
    dc = (gc[:, None, None] - idx[None, None, :]).expand(b, s, s)
    return torch.stack([dr, dc], dim=1) / s


class FastNet(nn.Module):
    """Per-query full-resolution encoder, an action field over all cells, per-step lookup."""

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        w = config.width
        self.down1 = nn.Sequential(_block(N_CHANNELS, w), _block(w, w))
        self.down2 = nn.Sequential(_block(w, 2 * w, 2), _block(2 * w, 2 * w))
        self.down3 = nn.Sequential(_block(2 * w, 4 * w, 2), _block(4 * w, 4 * w))
        self.down4 = nn.Sequential(
            _block(4 * w, 4 * w, 2), *(_block(4 * w, 4 * w) for _ in range(1 + config.bottleneck))
        )
        self.up3 = _block(8 * w, 2 * w)
        self.up2 = _block(4 * w, w)
        self.up1 = _block(2 * w, w)
        self.action_head = nn.Sequential(nn.Conv2d(w, 128, 3, padding=1), nn.ReLU(inplace=True), nn.Conv2d(128, 8, 1))
        self.path_head = nn.Conv2d(w, 1, 1)
        self.heading = nn.Embedding(NO_MOVE + 1, 128) if config.heading else None
        """With `ModelConfig.heading`: the entering move's vector added to the head's hidden layer
        (zero at the start, so a fine-tune from a model without it begins as that model)."""
        if self.heading is not None:
            nn.init.zeros_(self.heading.weight)

    def encode(self, static: Tensor, goal_plane: Tensor) -> Tensor:
        """Features (B, w, S, S) from static channels (B, 3, S, S) and goal planes (B, S, S)."""
        x = torch.cat([static, goal_offsets(goal_plane)], dim=1)
        d1 = self.down1(x)
        d2 = self.down2(d1)
        d3 = self.down3(d2)
        d4 = self.down4(d3)
        u3 = self.up3(torch.cat([F.interpolate(d4, size=d3.shape[-2:]), d3], dim=1))
        u2 = self.up2(torch.cat([F.interpolate(u3, size=d2.shape[-2:]), d2], dim=1))
        return self.up1(torch.cat([F.interpolate(u2, size=d1.shape[-2:]), d1], dim=1))

    def logits_at(
        self, features: Tensor, cells: Tensor, batch: Tensor | None = None, entered: Tensor | None = None
    ) -> Tensor:
        """Action logits (N, 8) at cells (N, 2) [row, col] of the features (B, w, S, S) of samples
        `batch` (N,) (default: cell i of sample i): the action head on each cell's 3 x 3 patch
        (zero padding at the border, as the convolution's), with `heading` plus the vector of the
        move that entered each cell (`entered` (N,), default `NO_MOVE`)."""
        b = torch.arange(features.shape[0], device=features.device) if batch is None else batch
        padded = F.pad(features, (1, 1, 1, 1))
        rows = cells[:, 0, None] + torch.arange(3, device=cells.device)  # (N, 3) padded rows
        cols = cells[:, 1, None] + torch.arange(3, device=cells.device)
        patches = padded[b[:, None, None], :, rows[:, :, None], cols[:, None, :]]  # (N, 3, 3, w)
        conv1, conv2 = self.action_head[0], self.action_head[2]
        assert isinstance(conv1, nn.Conv2d) and isinstance(conv2, nn.Conv2d)
        flat = patches.permute(0, 3, 1, 2).reshape(len(b), -1)  # (N, w * 9), the weights' order
        hidden = F.linear(flat, conv1.weight.reshape(conv1.out_channels, -1), conv1.bias)
        if self.heading is not None:
            moves = torch.full((len(b),), NO_MOVE, device=cells.device) if entered is None else entered
            hidden = hidden + self.heading(moves)
        return F.linear(F.relu(hidden), conv2.weight[:, :, 0, 0], conv2.bias)

    def heading_table(self) -> Tensor:
        """(H, NO_MOVE + 1): column m the hidden layer's addition after move m (zeros without
        `heading`)."""
        conv1 = self.action_head[0]
        assert isinstance(conv1, nn.Conv2d)
        if self.heading is None:
            return torch.zeros(conv1.out_channels, NO_MOVE + 1, device=conv1.weight.device)
        return self.heading.weight.t()

    @torch.no_grad()
    def rollout_arrays(
        self, static: NDArray[np.float32], goal_plane: NDArray[np.float32]
    ) -> tuple[NDArray[np.float32], ...]:
        """numpy inputs of `_kernels.fast_rollout` from one query's static channels (3, S, S) and
        goal plane (S, S): the features (w, S, S), then the action head as w1 (H, w * 9), b1 (H,), w2 (8, H), b2 (8,),
        e (H, 9): logits = w2 relu(w1 patch + b1 + e[:, m]) + b2 over a cell's 3 x 3 patch, m the
        move that entered it (`heading_table`)."""
        device = next(self.parameters()).device
        features = self.encode(torch.from_numpy(static[None]).to(device), torch.from_numpy(goal_plane[None]).to(device))
        conv1, conv2 = self.action_head[0], self.action_head[2]
        assert isinstance(conv1, nn.Conv2d) and isinstance(conv2, nn.Conv2d)

        def arr(t: Tensor | None, shape: tuple[int, ...]) -> NDArray[np.float32]:
            assert t is not None
            return np.ascontiguousarray(t.detach().float().cpu().numpy().reshape(shape))

        return (
            arr(features[0], tuple(features.shape[1:])),
            arr(conv1.weight, (conv1.out_channels, -1)),
            arr(conv1.bias, (-1,)),
            arr(conv2.weight, (conv2.out_channels, -1)),
            arr(conv2.bias, (-1,)),
            arr(self.heading_table(), (conv1.out_channels, NO_MOVE + 1)),
        )

    def forward(self, x: Tensor) -> tuple[Tensor, Tensor]:
        features = self.encode(x[:, :3], x[:, 4])
        s = x.shape[-1]
        flat = x[:, 3].reshape(x.shape[0], -1).argmax(dim=1)
        cells = torch.stack([flat // s, flat % s], dim=1)
        return self.logits_at(features, cells), self.path_head(features)[:, 0]


def build_model(config: ModelConfig) -> PaperNet | FastNet:
    """The network of a config."""
    return PaperNet(config) if config.variant == "paper" else FastNet(config)


def save_model(path: str | Path, model: nn.Module, model_config: ModelConfig, **extra: Any) -> Path:
    """Write a `FORMAT` checkpoint of `model` (plus `extra` plain-data entries) atomically."""
    entries = {"format": FORMAT, "model_config": asdict(model_config), "state_dict": model.state_dict()}
    return save_torch(path, {**entries, **extra})


def load_model(path: str | Path, device: str = "cpu") -> tuple[PaperNet | FastNet, ModelConfig]:
    """A trained network from a checkpoint written by `navlearn.train.global_planner` (a
    `FORMAT` file, loaded with weights_only=True: see `navlearn.checkpoint`)."""
    require_file(Path(path), "model", InputError)
    if Path(path).suffix.lower() == ".onnx":  # it would read as "not a torch file, or truncated"
        raise InputError(
            f"{path}: an ONNX export plans (NeuralPlanner.from_checkpoint, --global-model); this needs the .pt "
            "checkpoint it was exported from"
        )
    state = load_torch(path, "navlearn neural-planner checkpoint", FORMAT)
    try:
        config = ModelConfig(**state["model_config"])
        model = build_model(config)
        model.load_state_dict(state["state_dict"])
    except (KeyError, TypeError, AttributeError, RuntimeError, ConfigError) as exc:
        detail = first_line(exc)
        raise InputError(f"{path}: the weights do not match the model config ({detail})") from None
    if not all(torch.isfinite(v).all() for v in model.state_dict().values() if v.is_floating_point()):
        raise InputError(f"{path}: the checkpoint holds non-finite weights")
    return model.to(device).eval(), config
