"""ONNX export of the learned DWA's selector and its onnxruntime inference path.

The exported graph is `model.SelectorMLP.forward` as it is: input `obs`, the raw observations
(B, 7 + P K) float32 of `features.build_observation` (P values per candidate: 8 for the paper's
observation, 11 for `motion`; any batch B); outputs `logits`, the raw
logits z (B, K), and `adjusted`, z~ = z + beta (1 - m) (B, K). The feature scaling (the model's
`mean` and `std`), the validity flags m (read from the observation, as in torch) and beta are all
inside the graph, so the observation goes in unchanged. The file's metadata holds the format
(`navlearn_format`), the SelectorConfig (`navlearn_selector_config`, beta included) and the model
card (`navlearn_model_card`). The exporter is torch's (torch.export-based, needs onnxscript);
inference needs onnxruntime only, not torch.

`LearnedDWAPlanner.from_file` loads a `.onnx` file with `OnnxSelector`. The numpy selector stays
the default: for this 511-128-128-63 MLP onnxruntime is no faster than the numpy forward pass
(BENCHMARKS.md); it is the path for runtimes that take ONNX.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from navlearn.control.learned.features import observation_size
from navlearn.control.learned.selector import check_observation
from navlearn.errors import NavlearnError
from navlearn.onnx_session import cpu_session, export_module, run_failure
from navlearn.paths import check_output

ONNX_FORMAT = "navlearn-learned-dwa-onnx-v1"
OUTPUTS = ("logits", "adjusted")


def export_onnx(
    model_path: str | os.PathLike[str],
    out: str | os.PathLike[str],
    overwrite: bool = True,
    starting: Callable[[], None] | None = None,
) -> Path:
    """Write the learned-DWA model file `model_path` as ONNX at `out` (atomically; onto an existing
    file only with `overwrite`; `starting` is called once the model is read and checked and the
    output can be made, before the ~10 s export); returns the path."""
    import torch
    from torch.export import Dim

    from navlearn.control.learned.model import SelectorMLP, load_model

    model, card = load_model(model_path)

    class _Exported(torch.nn.Module):
        """Both the raw and the adjusted logits of the selector."""

        def __init__(self, selector: SelectorMLP) -> None:
            super().__init__()
            self.selector = selector

        def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
            z = self.selector.logits(obs)
            return z, self.selector.adjust(z, obs)

    example = torch.zeros(2, model.config.obs_size)  # batch 2: torch.export specialises a size-1 dimension
    config = {**asdict(model.config), "hidden": list(model.config.hidden)}
    metadata = {
        "navlearn_format": ONNX_FORMAT,
        "navlearn_selector_config": json.dumps(config),
        "navlearn_model_card": json.dumps(card),
    }
    return export_module(
        _Exported(model),
        (example,),
        (["obs"], list(OUTPUTS)),
        {"obs": {0: Dim("batch", min=1, max=1 << 20)}},
        metadata,
        check_output(out, overwrite),
        starting,
    )


class OnnxSelector:
    """The selector behind onnxruntime, with `NumpySelector`'s interface: raw observation
    (7 + P K,) -> z (`logits`) or z~ (`adjusted`) (K,)."""

    def __init__(self, path: str | os.PathLike[str], threads: int = 1) -> None:
        path = Path(path)
        if not path.is_file():
            raise NavlearnError(f"{path}: no such learned-DWA ONNX file")
        self.path = path
        try:
            self.session = cpu_session(path, threads)
            meta = self.session.get_modelmeta().custom_metadata_map
            if "navlearn_model_config" in meta:
                raise NavlearnError(f"{path} is a neural global planner's model, not a learned-DWA (local planner) one")
            if meta.get("navlearn_format") != ONNX_FORMAT:
                raise ValueError(f"expected the metadata navlearn_format = {ONNX_FORMAT!r}")
            config = json.loads(meta["navlearn_selector_config"])
            self.card = json.loads(meta["navlearn_model_card"])
            self.beta = float(config["beta"])
            self.hidden = tuple(int(h) for h in config["hidden"])
            self.n_candidates = int(config["n_candidates"])
            self.n_costs = int(config.get("n_costs", 4))
        except NavlearnError:
            raise
        except Exception as exc:  # not an ONNX file, or not one of ours
            kind = type(exc).__name__
            raise NavlearnError(f"{path}: not a navlearn learned-DWA ONNX model ({kind}: {exc})") from None
        self.obs_size = observation_size(self.n_candidates, self.n_costs)
        inputs = self.session.get_inputs()
        if [i.name for i in inputs] != ["obs"] or inputs[0].shape[1:] != [self.obs_size]:
            raise NavlearnError(f"{path}: the graph's input does not match its config (obs of {self.obs_size} values)")

    def _run(self, obs: NDArray[np.floating], output: str) -> NDArray[np.float32]:
        """`output` for one observation; NavlearnError naming the file when the graph answers with
        another shape than (1, K), another dtype than float32 (an int64 graph's robot never moved)
        or with NaN or inf (a broken or foreign graph)."""
        x = check_observation(obs, self.obs_size)
        try:
            out = np.asarray(self.session.run([output], {"obs": x[None]})[0])
        except Exception as exc:  # onnxruntime's: a crafted graph failing (an allocation, a shape)
            raise NavlearnError(f"{self.path}: the graph failed ({run_failure(exc)})") from None
        if out.shape != (1, self.n_candidates) or out.dtype != np.float32:
            expected = (1, self.n_candidates)
            raise NavlearnError(
                f"{self.path}: output {output!r} is {out.dtype} of shape {out.shape}, expected float32 of {expected}"
            )
        if not np.isfinite(out).all():
            raise NavlearnError(f"{self.path}: output {output!r} holds NaN or inf (a broken model)")
        return out[0]

    def logits(self, obs: NDArray[np.floating]) -> NDArray[np.float32]:
        """Raw logits z (K,) of one raw observation; InputError on a wrong shape or non-finite values."""
        return self._run(obs, "logits")

    def adjusted(self, obs: NDArray[np.floating]) -> NDArray[np.float32]:
        """z~ = z + beta (1 - m) (K,)."""
        return self._run(obs, "adjusted")

    def adjusted_rows(self, obs: NDArray[np.floating]) -> NDArray[np.float32]:
        """z~ (N, K) of observations (N, 7 + P K), a row at a time (exactly `adjusted` of each row)."""
        return np.stack([self.adjusted(row) for row in obs])
