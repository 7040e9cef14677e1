"""ONNX export of the fast variant and its onnxruntime inference path.

The exported graph takes the static channels (1, 3, S, S) and the goal plane (1, S, S) (any S, as
the network is fully convolutional) and returns the encoder's features (1, w, S, S) and the action
head's weights (w1 (H, w * 9), b1, w2 (8, H), b2, and the entering moves' table e (H, 9), zero
without `ModelConfig.heading`; files exported before it have no e and read as zero), so one `.onnx`
file is all a rollout needs: onnxruntime runs the encoder and the numba kernel runs the rollout, as
with torch (`planner.rollout`). The model config travels in the file's metadata. On the 2-core CPU
the encoder is several times faster in onnxruntime than in torch (BENCHMARKS.md). The exporter is
torch's (torch.export-based, needs onnxscript).
"""

from __future__ import annotations

import functools
import json
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray
from torch import Tensor, nn
from torch.export import Dim

from navlearn.errors import ConfigError, NavlearnError, require_file
from navlearn.onnx_session import cpu_session, export_module, run_failure, run_options
from navlearn.paths import check_output
from navlearn.planning.base import QueryCancelled
from navlearn.planning.neural.model import NO_MOVE, FastNet, ModelConfig, load_model

INPUTS = ("static", "goal")
OUTPUTS = ("features", "w1", "b1", "w2", "b2", "e")


class _Exported(nn.Module):
    """FastNet's encoder plus its action head's weights as outputs."""

    def __init__(self, model: FastNet) -> None:
        super().__init__()
        self.model = model

    def forward(self, static: Tensor, goal: Tensor) -> tuple[Tensor, ...]:
        conv1, conv2 = self.model.action_head[0], self.model.action_head[2]
        assert isinstance(conv1, nn.Conv2d) and isinstance(conv2, nn.Conv2d)
        assert conv1.bias is not None and conv2.bias is not None
        return (
            self.model.encode(static, goal),
            conv1.weight.reshape(conv1.out_channels, -1),
            conv1.bias,
            conv2.weight.reshape(conv2.out_channels, -1),
            conv2.bias,
            self.model.heading_table(),
        )


def export_onnx(
    checkpoint: str | Path, out: str | Path, overwrite: bool = True, starting: Callable[[], None] | None = None
) -> Path:
    """Write the fast-variant checkpoint as ONNX (atomically; onto an existing file only with
    `overwrite`; `starting` is called once the checkpoint is read and checked and the output can
    be made, before the ~10 s export); returns the path."""
    model, config = load_model(checkpoint)
    if not isinstance(model, FastNet):
        raise ConfigError(f"{checkpoint}: ONNX export covers the fast variant only (this is {config.variant!r})")
    s = config.size
    static, goal = torch.zeros(1, 3, s, s), torch.zeros(1, s, s)
    side = Dim("side", min=8, max=4096)  # any window side: the planner may enlarge S
    goal[0, s // 2, s // 2] = 1.0
    return export_module(
        _Exported(model),
        (static, goal),
        (list(INPUTS), list(OUTPUTS)),
        {"static": {2: side, 3: side}, "goal": {1: side, 2: side}},
        {"navlearn_model_config": json.dumps(asdict(config))},
        check_output(out, overwrite),
        starting,
    )


class OnnxFastNet:
    """The fast variant behind onnxruntime: `rollout_arrays` as `FastNet.rollout_arrays`."""

    def __init__(self, path: str | Path, threads: int = 1) -> None:
        path = Path(path)
        require_file(path, "model", NavlearnError)
        self.path, self.threads = path, threads
        try:
            self.session = cpu_session(path, threads)
            meta = self.session.get_modelmeta().custom_metadata_map
            if "navlearn_selector_config" in meta:
                raise NavlearnError(f"{path} is a learned-DWA (local planner) model, not a neural global planner's")
            try:
                self.config = ModelConfig(**json.loads(meta["navlearn_model_config"]))
            except ConfigError as exc:  # its config's own words, with the file's name
                raise NavlearnError(f"{path}: {exc}") from None
            names = {o.name for o in self.session.get_outputs()}
            if not set(OUTPUTS[:-1]) <= names:
                raise NavlearnError(f"{path}: not a navlearn ONNX model (its outputs are {sorted(names)})")
            inputs = sorted(i.name for i in self.session.get_inputs())  # refused here, not at the first plan
            if inputs != sorted(INPUTS):
                raise NavlearnError(f"{path}: not a navlearn ONNX model (its inputs are {inputs}, expected {INPUTS})")
            if self.config.variant != "fast":
                raise NavlearnError(f"{path}: its config says the {self.config.variant} variant; only fast exports")
            if self.config.heading and "e" not in names:  # it would plan with the heading table at zero
                raise NavlearnError(f"{path}: a heading model without its heading table (output 'e'): export it again")
            self._outputs = [name for name in OUTPUTS if name in names]
            self._run = run_options()
        except NavlearnError:
            raise
        except Exception as exc:  # not an ONNX file, or not one of ours
            raise NavlearnError(f"{path}: not a navlearn ONNX model ({type(exc).__name__}: {exc})") from None

    def __reduce__(self) -> tuple[type[OnnxFastNet], tuple[str, int]]:
        """Pickled as its file: another process (a worker) loads the model from the same path."""
        return OnnxFastNet, (str(self.path), self.threads)

    def arm(self) -> Callable[[], None]:
        """Let the passes that follow run (after a `terminate`); returns what stops them, and
        only them (a later `arm`'s passes run on)."""
        run = self._run = run_options()
        return functools.partial(setattr, run, "terminate", True)

    def terminate(self) -> None:
        """Stop the pass running in another thread, and any until `arm`: they raise QueryCancelled."""
        self._run.terminate = True

    def rollout_arrays(self, static: NDArray[np.float32], goal_plane: NDArray[np.float32]) -> tuple[Any, ...]:
        """(features (w, S, S), w1, b1, w2, b2, e) for `_kernels.fast_rollout`; NavlearnError
        naming the output when a graph answers with other shapes or non-finite values (the kernel
        reads them unchecked); QueryCancelled once `terminate` was called."""
        run = self._run
        feeds = {"static": static[None].astype(np.float32), "goal": goal_plane[None].astype(np.float32)}
        try:
            features, w1, b1, w2, b2, *e = self.session.run(self._outputs, feeds, run)
        except Exception as exc:  # onnxruntime's: a crafted graph failing (an allocation, a shape)
            if run.terminate:
                raise QueryCancelled from None
            raise NavlearnError(f"{self.path}: the graph failed ({run_failure(exc)})") from None
        if b1.ndim != 1 or not len(b1):
            shape = b1.shape
            raise NavlearnError(
                f"{self.path}: not a navlearn ONNX model (output 'b1' has shape {shape}, expected (H,))"
            )
        hidden = len(b1)
        if not e:
            e = [np.zeros((hidden, NO_MOVE + 1), np.float32)]
        width, side = self.config.width, static.shape[-1]
        expected = {
            "features": (1, width, side, side),
            "w1": (hidden, width * 9),
            "b1": (hidden,),
            "w2": (NO_MOVE, hidden),
            "b2": (NO_MOVE,),
            "e": (hidden, NO_MOVE + 1),
        }
        for (name, shape), value in zip(expected.items(), (features, w1, b1, w2, b2, e[0]), strict=True):
            if value.shape != shape or value.dtype != np.float32:
                raise NavlearnError(
                    f"{self.path}: not a navlearn ONNX model (output {name!r} is {value.dtype} of shape "
                    f"{value.shape}, expected float32 of {shape} for width {width} and side {side})"
                )
            if not np.isfinite(value).all():
                raise NavlearnError(f"{self.path}: output {name!r} holds NaN or inf (a broken model)")
        return features[0], w1, b1, w2, b2, e[0]
