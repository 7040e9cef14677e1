"""The learned DWA's ONNX export and onnxruntime selector: the same logits and choices as torch
and numpy on closed-loop observations, the same episode, and named errors for bad files."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from navlearn.control.base import RobotState, Scan
from navlearn.control.learned.deploy import OnnxSelector, export_onnx
from navlearn.control.learned.features import build_observation
from navlearn.control.learned.model import load_model
from navlearn.control.learned.selector import LearnedDWAPlanner, NumpySelector, shield, shipped_model_path
from navlearn.errors import InputError, NavlearnError
from navlearn.navigation import Step
from navlearn.sim.episode import run_episode
from navlearn.sim.scenarios import load_scenario


@pytest.fixture(scope="module")
def onnx_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return export_onnx(shipped_model_path("ppo"), tmp_path_factory.mktemp("ldwa_onnx") / "ppo.onnx")


def _closed_loop_observations() -> tuple[np.ndarray, np.ndarray]:
    """(observations (N, 511), validity (N, 63)) of every cycle of the obstacle scenario driven
    by the learned DWA (numpy, shipped PPO model)."""
    planner = LearnedDWAPlanner.from_file(shipped_model_path("ppo"))
    obs, valid = [], []

    def on_cycle(state: RobotState, scan: Scan, step: Step) -> None:
        assert step.cycle is not None
        obs.append(build_observation(step.cycle, state, planner.goal, scan))
        valid.append(step.cycle.valid)

    run_episode(load_scenario("obstacle"), planner, seed=0, on_cycle=on_cycle)
    return np.stack(obs), np.stack(valid)


def test_onnx_gives_torch_logits_and_the_numpy_choice_on_closed_loop_observations(onnx_path: Path):
    obs, valid = _closed_loop_observations()
    assert len(obs) > 100 and (~valid).any()  # a real episode, with invalid candidates to mask
    model, card = load_model(shipped_model_path("ppo"))
    with torch.no_grad():
        x = torch.from_numpy(obs)
        z_torch, adjusted_torch = model.logits(x).numpy(), model(x).numpy()
    onnx_selector, numpy_selector = OnnxSelector(onnx_path), NumpySelector.from_model(model)
    assert onnx_selector.card == card and onnx_selector.beta == model.config.beta
    assert onnx_selector.hidden == model.config.hidden and onnx_selector.n_candidates == 63
    z_onnx = np.stack([onnx_selector.logits(o) for o in obs])
    adjusted_onnx = np.stack([onnx_selector.adjusted(o) for o in obs])
    assert np.allclose(z_onnx, z_torch, atol=1e-4) and np.allclose(adjusted_onnx, adjusted_torch, atol=1e-4)
    assert not np.allclose(adjusted_onnx, z_onnx)  # the soft mask is in the graph
    batch = onnx_selector.session.run(["adjusted"], {"obs": obs})[0]  # any batch size
    assert np.allclose(batch, adjusted_torch, atol=1e-4)
    chosen = [shield(z, v) for z, v in zip(adjusted_onnx, valid, strict=True)]
    assert chosen == [shield(z, v) for z, v in zip(adjusted_torch, valid, strict=True)]
    assert chosen == [shield(numpy_selector.adjusted(o), v) for o, v in zip(obs, valid, strict=True)]


def test_an_onnx_planner_drives_the_episode_the_numpy_planner_drives(onnx_path: Path):
    planner = LearnedDWAPlanner.from_file(onnx_path)
    assert isinstance(planner.selector, OnnxSelector)
    scenario = load_scenario("obstacle")
    with_onnx = run_episode(scenario, "learned", seed=0, model=onnx_path)
    with_numpy = run_episode(scenario, "learned", seed=0, model=shipped_model_path("ppo"))
    assert with_onnx.outcome == with_numpy.outcome == "success"
    assert np.array_equal(with_onnx.commands, with_numpy.commands) and with_onnx.shield_acts == with_numpy.shield_acts


def test_bad_onnx_files_and_observations_are_named(onnx_path: Path, tmp_path: Path):
    with pytest.raises(NavlearnError, match="no such learned-DWA ONNX file"):
        LearnedDWAPlanner.from_file(tmp_path / "missing.onnx")
    corrupt = tmp_path / "corrupt.onnx"
    corrupt.write_bytes(onnx_path.read_bytes()[:300])
    with pytest.raises(NavlearnError, match="not a navlearn learned-DWA ONNX model"):
        LearnedDWAPlanner.from_file(corrupt)
    from navlearn.planning.neural.planner import shipped_model_path as shipped_global

    with pytest.raises(NavlearnError, match="is a neural global planner's model, not a learned-DWA"):
        OnnxSelector(shipped_global().with_suffix(".onnx"))  # a valid ONNX file, but the global planner's
    from navlearn.planning.neural.deploy import OnnxFastNet

    with pytest.raises(NavlearnError, match="is a learned-DWA .local planner. model, not a neural global"):
        OnnxFastNet(onnx_path)
    with pytest.raises(InputError, match="not a learned-DWA model"):
        export_onnx(shipped_global(), tmp_path / "global.onnx")
    selector = OnnxSelector(onnx_path)
    with pytest.raises(InputError, match="shape"):
        selector.adjusted(np.zeros(510, np.float32))
    obs = np.zeros(511, np.float32)
    obs[3] = np.inf
    with pytest.raises(InputError, match="NaN or infinite"):
        selector.logits(obs)


def test_onnx_inference_does_not_import_torch(onnx_path: Path):
    code = (
        "import sys, numpy as np; from navlearn.control.learned.selector import LearnedDWAPlanner; "
        f"p = LearnedDWAPlanner.from_file({str(onnx_path)!r}); p.selector.adjusted(np.zeros(511, np.float32)); "
        "assert 'torch' not in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def test_an_export_holds_no_paths_of_the_machine_that_made_it(onnx_path: Path):
    import onnx

    proto = onnx.load(str(onnx_path))
    assert not [p.key for node in proto.graph.node for p in node.metadata_props if "stack_trace" in p.key]
    assert str(Path(__file__).parents[2]).encode() not in onnx_path.read_bytes()  # not the checkout's path
