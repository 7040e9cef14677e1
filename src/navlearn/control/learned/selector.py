"""The learned DWA at deployment: the DWA cycle with the classical selection step replaced by the
candidate-selection MLP, behind a safety shield.

Each cycle: `DWAPlanner.evaluate` (lattice, rollouts, critics, validity) -> the 511-dim
observation -> adjusted logits z~ = z + beta (1 - m) -> a = argmax z~ -> shield -> `finish`
(goal stop and recovery exactly as the DWA).

Shield (beyond the paper): the soft mask only lowers an invalid candidate's logit by |beta|, so
argmax z~ can still be invalid. If it is and a valid candidate exists, the shield takes the
valid candidate with the highest logit; if none is valid, DWA's recovery runs (rotate in place
toward the lookahead point). An invalid candidate is therefore never executed. The cycle's
`shielded` flag says when the shield overrode the network.

The network runs in numpy by default (float32, the feature scaling folded into the first layer):
a single 511-value forward pass costs a few microseconds, against tens for a torch call. A `.onnx`
file of `navlearn export onnx --kind local` runs in onnxruntime instead (`deploy.OnnxSelector`;
no faster for this small network, BENCHMARKS.md).
"""

from __future__ import annotations

import contextlib
import hashlib
import inspect
import os
import zipfile
from collections.abc import Hashable, Sequence
from dataclasses import replace
from importlib.resources import files
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, cast

import numpy as np
from numpy.typing import NDArray

from navlearn.atomic import atomic_path
from navlearn.cache import cache_dir, module_source
from navlearn.control.base import RobotState, Scan
from navlearn.control.dwa.planner import MOTION_CRITICS, OBSERVATION_VARIANTS, DWAConfig, DWACycle, DWAPlanner
from navlearn.control.kinematics import TURTLEBOT3_BURGER, RobotProfile
from navlearn.control.learned.features import N_CONTEXT, build_observation, observation_size, validity_of
from navlearn.errors import ConfigError, InputError

if TYPE_CHECKING:
    from navlearn.control.learned.model import SelectorMLP

SHIPPED = ("bc", "ppo", "crowd_bc", "crowd_ppo", "fast_bc", "fast_ppo")
"""Names of the models shipped in navlearn/data/models/learned_dwa_<name>.pt."""


def shipped_model_path(name: str) -> Path:
    """Path of a shipped model (`SHIPPED`)."""
    if name not in SHIPPED:
        raise ConfigError(f"unknown shipped learned-DWA model {name!r}; available: {', '.join(SHIPPED)}")
    return Path(str(files("navlearn") / "data" / "models" / f"learned_dwa_{name}.pt"))


class Selector(Protocol):
    """What the planner needs of a selector (`NumpySelector`, `deploy.OnnxSelector`)."""

    n_candidates: int
    obs_size: int

    def logits(self, obs: NDArray[np.floating]) -> NDArray[np.float32]: ...

    def adjusted(self, obs: NDArray[np.floating]) -> NDArray[np.float32]: ...

    def adjusted_rows(self, obs: NDArray[np.floating]) -> NDArray[np.float32]: ...


def check_observation(obs: NDArray[np.floating], size: int, rows: bool = False) -> NDArray[np.float32]:
    """One raw observation as float32 (size,), or with `rows` observations (N, size); InputError
    on a wrong shape or non-finite values."""
    x = np.asarray(obs, np.float32)
    if x.shape[-1:] != (size,) or x.ndim != 1 + rows:
        shape = f"(N, {size})" if rows else f"({size},)"
        raise InputError(f"the observation must have shape {shape}, got {x.shape}")
    if not np.isfinite(x).all():
        raise InputError("the observation holds NaN or infinite values")
    return x


def shield(adjusted: NDArray[np.floating], valid: NDArray[np.bool_]) -> tuple[int, bool]:
    """(index, acted): argmax of the adjusted logits, or the valid candidate with the highest logit
    when that argmax is invalid (acted True); -1 when no candidate is valid (recovery)."""
    index = int(np.argmax(adjusted))
    if valid[index]:
        return index, False
    if not valid.any():
        return -1, False
    return int(np.flatnonzero(valid)[np.argmax(adjusted[valid])]), True


class NumpySelector:
    """The selector MLP's forward pass in numpy: raw observation (7 + P K,) -> z~ (K,),
    P values per candidate (`features.per_candidate`)."""

    def __init__(self, weights: list[NDArray[np.float32]], biases: list[NDArray[np.float32]], beta: float) -> None:
        self.weights = [np.ascontiguousarray(w, np.float32) for w in weights]
        self.biases = [np.asarray(b, np.float32) for b in biases]
        self.beta = float(beta)
        self.obs_size = self.weights[0].shape[0]
        self.n_candidates = self.weights[-1].shape[1]
        self.n_costs = (self.obs_size - N_CONTEXT) // self.n_candidates - 4

    @classmethod
    def from_model(cls, model: SelectorMLP) -> NumpySelector:
        """From a `model.SelectorMLP`; the scaling (x - mean) / std is folded into layer 1."""
        import torch

        linears = [m for m in model.net if isinstance(m, torch.nn.Linear)]
        mean = model.mean.detach().numpy().astype(np.float64)
        std = model.std.detach().numpy().astype(np.float64)
        weights = [lin.weight.detach().numpy().T.astype(np.float64) for lin in linears]
        biases = [lin.bias.detach().numpy().astype(np.float64) for lin in linears]
        weights[0] = weights[0] / std[:, None]
        biases[0] = biases[0] - mean @ weights[0]
        return cls([w.astype(np.float32) for w in weights], [b.astype(np.float32) for b in biases], model.config.beta)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> NumpySelector:
        """From a model file (see `model.load_model`), through a copy of its folded float32
        weights in navlearn's cache folder (`navlearn.cache`) named by the digest of the file, of
        `from_model`'s code and of the model module's source: only a file's first load imports
        torch (about 2 s per process). A cache file that cannot be read or written is no error:
        the weights are then made from the model file."""
        source = Path(path)
        cached = _cache_file(source) if source.is_file() else None
        if cached is not None:
            try:
                with np.load(cached) as stored:
                    n = int(stored["layers"])
                    weights, biases = [stored[f"w{i}"] for i in range(n)], [stored[f"b{i}"] for i in range(n)]
                    return cls(weights, biases, float(stored["beta"]))
            except (OSError, EOFError, KeyError, ValueError, zipfile.BadZipFile):  # missing or damaged: made again
                pass
        from navlearn.control.learned.model import load_model

        selector = cls.from_model(load_model(path)[0])
        if cached is not None:
            arrays: dict[str, Any] = {"layers": len(selector.weights), "beta": selector.beta}
            arrays |= {f"w{i}": w for i, w in enumerate(selector.weights)}
            arrays |= {f"b{i}": b for i, b in enumerate(selector.biases)}
            with contextlib.suppress(OSError), atomic_path(cached, suffix=".npz") as tmp:  # a full disk: no cache
                np.savez(tmp, **arrays)
        return selector

    def logits(self, obs: NDArray[np.floating]) -> NDArray[np.float32]:
        """Raw logits z (K,) of one raw observation; InputError on a wrong shape or non-finite values."""
        return self._forward(check_observation(obs, self.obs_size))

    def adjusted(self, obs: NDArray[np.floating]) -> NDArray[np.float32]:
        """z~ = z + beta (1 - m) (K,)."""
        m = validity_of(np.asarray(obs, np.float32), self.n_costs)
        return self.logits(obs) + np.float32(self.beta) * (1.0 - m)

    def adjusted_rows(self, obs: NDArray[np.floating]) -> NDArray[np.float32]:
        """z~ (N, K) of observations (N, 7 + P K) in one call, each row exactly `adjusted` of that
        row: one vector-matrix product per row (a matrix product would sum in another order)."""
        x = check_observation(obs, self.obs_size, rows=True)
        return self._forward(x[:, None, :])[:, 0] + np.float32(self.beta) * (1.0 - validity_of(x, self.n_costs))

    def _forward(self, x: NDArray[np.float32]) -> NDArray[np.float32]:
        """The layers on observations (..., 1 or none, D): one vector-matrix product per row."""
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            x = x @ w + b
            if i < last:
                np.maximum(x, 0.0, out=x)
        return x


def _cache_file(model_file: Path) -> Path | None:
    """The cache file of a model file's folded weights: named by the digest of the file, of
    `NumpySelector.from_model`'s code, of `model.py` (how a file becomes a network) and of
    `navlearn.checkpoint` (which files are refused), so a change of any is never served stale;
    None where that code's source is not installed."""
    try:
        readers = ("navlearn.control.learned.model", "navlearn.checkpoint")  # what a model file may hold, too
        code = (inspect.getsource(NumpySelector.from_model) + "".join(map(module_source, readers))).encode()
    except OSError:  # no source files (a zipped or compiled-only install): no cache
        return None
    digest = hashlib.sha256(model_file.read_bytes() + code).hexdigest()
    return cache_dir("selectors") / f"selector_{digest[:20]}.npz"


class LearnedDWAPlanner(DWAPlanner):
    """The learned DWA (module docstring); the same `LocalPlanner` interface as `DWAPlanner`."""

    def __init__(
        self, selector: Selector, profile: RobotProfile = TURTLEBOT3_BURGER, config: DWAConfig | None = None
    ) -> None:
        super().__init__(profile, config)
        k = self.config.n_candidates
        if selector.n_candidates != k:
            raise ConfigError(f"the selector scores {selector.n_candidates} candidates but the DWA lattice has {k}")
        size = observation_size(k, len(self.observed))
        if selector.obs_size != size:
            costs = [c.feature for c in self.config.table if c.feature is not None]
            raise ConfigError(
                f"the selector reads observations of {selector.obs_size} values, but this DWA's are {size} "
                f"({k} candidates, observed costs {costs}); {variant_sizes(k)}"
            )
        self.selector = selector

    @classmethod
    def from_file(
        cls, path: str | os.PathLike[str], profile: RobotProfile = TURTLEBOT3_BURGER, config: DWAConfig | None = None
    ) -> LearnedDWAPlanner:
        """A planner driven by the model file at `path`: a `.onnx` file of `navlearn export onnx
        --kind local` in onnxruntime, any other a torch model file, run in numpy."""
        if Path(path).suffix.lower() == ".onnx":
            from navlearn.control.learned.deploy import OnnxSelector

            return cls(OnnxSelector(path), profile, config)
        return cls(NumpySelector.load(path), profile, config)

    def fresh(self) -> LearnedDWAPlanner:
        """A planner of these settings with no plan yet, sharing this one's network (stateless)."""
        return LearnedDWAPlanner(self.selector, self.profile, self.config)

    @property
    def choice_key(self) -> Hashable:
        """Planners of one selector choose together."""
        return id(self.selector)

    @staticmethod
    def choose(
        planners: Sequence[DWAPlanner], cycles: Sequence[DWACycle], states: Sequence[RobotState], scans: Sequence[Scan]
    ) -> list[tuple[int, bool]]:
        """The learned choice of each cycle, for planners of one selector: observe, adjusted
        logits of all the observations in one call, argmax, shield."""
        goals = [p.goal for p in planners]
        obs = np.array([build_observation(*row) for row in zip(cycles, states, goals, scans, strict=True)])
        adjusted = cast(LearnedDWAPlanner, planners[0]).selector.adjusted_rows(obs)
        return [shield(a, c.valid) for a, c in zip(adjusted, cycles, strict=True)]


def bc_planner(profile: RobotProfile, config: DWAConfig | None = None, model: str | None = None) -> LearnedDWAPlanner:
    """The registry's `bc`: the learned DWA with the shipped BC model (or `model`)."""
    return LearnedDWAPlanner.from_file(model or shipped_model_path("bc"), profile, config)


def ppo_planner(profile: RobotProfile, config: DWAConfig | None = None, model: str | None = None) -> LearnedDWAPlanner:
    """The registry's `ppo`: the learned DWA with the shipped PPO-refined model (or `model`)."""
    return LearnedDWAPlanner.from_file(model or shipped_model_path("ppo"), profile, config)


def crowd_bc_planner(
    profile: RobotProfile, config: DWAConfig | None = None, model: str | None = None
) -> LearnedDWAPlanner:
    """The registry's `bc_crowd`: the learned DWA among people, the shipped `crowd` BC model (or
    `model`) on the `motion` observation (the motion critics laid over `config`'s settings)."""
    return LearnedDWAPlanner.from_file(model or shipped_model_path("crowd_bc"), profile, motion_config(config))


def crowd_ppo_planner(
    profile: RobotProfile, config: DWAConfig | None = None, model: str | None = None
) -> LearnedDWAPlanner:
    """The registry's `ppo_crowd`: as `bc_crowd` with the shipped `crowd` PPO-refined model."""
    return LearnedDWAPlanner.from_file(model or shipped_model_path("crowd_ppo"), profile, motion_config(config))


def fast_bc_planner(
    profile: RobotProfile, config: DWAConfig | None = None, model: str | None = None
) -> LearnedDWAPlanner:
    """The registry's `bc_fast`: the learned DWA with the shipped `fast` BC model (or `model`),
    trained on the TurtleBot3, BARN's Jackal and the Jackal at 2 m/s."""
    return LearnedDWAPlanner.from_file(model or shipped_model_path("fast_bc"), profile, config)


def fast_ppo_planner(
    profile: RobotProfile, config: DWAConfig | None = None, model: str | None = None
) -> LearnedDWAPlanner:
    """The registry's `ppo_fast`: as `bc_fast` with the shipped `fast` PPO-refined model (PPO under
    the `realistic` profile)."""
    return LearnedDWAPlanner.from_file(model or shipped_model_path("fast_ppo"), profile, config)


def variant_sizes(n_candidates: int) -> str:
    """The observation sizes of the `OBSERVATION_VARIANTS` on a lattice of `n_candidates`, as a
    hint for a model that does not fit its DWA."""
    sizes = {
        name: observation_size(n_candidates, len(DWAConfig(critics=critics).observed))
        for name, critics in OBSERVATION_VARIANTS.items()
    }
    return "observations by variant: " + ", ".join(f"{n} {s}" for n, s in sizes.items()) + " (`--dwa-config NAME`)"


def motion_config(config: DWAConfig | None) -> DWAConfig:
    """`config` (default DWAConfig()) with the `motion` observation's critic table."""
    return replace(config or DWAConfig(), critics=MOTION_CRITICS)


def learned_planner(
    profile: RobotProfile, config: DWAConfig | None = None, model: str | None = None
) -> LearnedDWAPlanner:
    """The registry's `learned`: the learned DWA of the model file `model` (.pt or .onnx)."""
    if not model:
        raise ConfigError("the learned local planner needs a model file (--model PATH)")
    return LearnedDWAPlanner.from_file(model, profile, config)
