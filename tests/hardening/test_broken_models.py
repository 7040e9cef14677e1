"""Model files that load but answer wrongly: an ONNX graph of the right names whose outputs have
other shapes or NaN (the numba kernels index them unchecked), a selector whose config asks for a
huge network, zero feature scales or a card that is no mapping. Each is refused with one line
naming the file, before any allocation or rollout."""

import json
from pathlib import Path

import numpy as np
import onnx
import pytest
import torch
from onnx import TensorProto, helper, numpy_helper

from navlearn.cli.main import main
from navlearn.control.learned.deploy import OnnxSelector, export_onnx
from navlearn.control.learned.model import SelectorConfig, SelectorMLP, load_model, save_model
from navlearn.errors import NavlearnError
from navlearn.onnx_session import DIGEST_KEY
from navlearn.planning.neural.deploy import OnnxFastNet

WIDTH, HIDDEN = 4, 6
GOOD = {  # the outputs of a width-4 fast network with a 6-unit head, for a side of 8
    "features": np.zeros((1, WIDTH, 8, 8), np.float32),
    "w1": np.zeros((HIDDEN, WIDTH * 9), np.float32),
    "b1": np.zeros(HIDDEN, np.float32),
    "w2": np.zeros((8, HIDDEN), np.float32),
    "b2": np.zeros(8, np.float32),
    "e": np.zeros((HIDDEN, 9), np.float32),
}


def constant_graph(path: Path, outputs: dict[str, np.ndarray], metadata: dict[str, str]) -> Path:
    """An ONNX file whose inputs are navlearn's and whose outputs are the given constants."""
    nodes = [helper.make_node("Constant", [], [n], value=numpy_helper.from_array(a, n)) for n, a in outputs.items()]
    graph = helper.make_graph(
        nodes,
        "crafted",
        [
            helper.make_tensor_value_info(n, TensorProto.FLOAT, s)
            for n, s in (("static", [1, 3, "s", "s"]), ("goal", [1, "s", "s"]))
        ],
        [helper.make_tensor_value_info(n, TensorProto.FLOAT, None) for n in outputs],
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)], ir_version=8)
    for key, value in metadata.items():
        entry = model.metadata_props.add()
        entry.key, entry.value = key, value
    onnx.save(model, str(path))
    return path


def neural_graph(path: Path, **changes: np.ndarray) -> OnnxFastNet:
    config = {"variant": "fast", "size": 8, "width": WIDTH, "bottleneck": 0}
    return OnnxFastNet(constant_graph(path, {**GOOD, **changes}, {"navlearn_model_config": json.dumps(config)}))


def test_the_crafted_graph_with_the_right_shapes_runs(tmp_path: Path):
    arrays = neural_graph(tmp_path / "ok.onnx").rollout_arrays(
        np.zeros((3, 8, 8), np.float32), np.zeros((8, 8), np.float32)
    )
    assert [a.shape for a in arrays] == [(WIDTH, 8, 8), (HIDDEN, 36), (HIDDEN,), (8, HIDDEN), (8,), (HIDDEN, 9)]


@pytest.mark.parametrize(
    ("output", "value", "message"),
    [
        (
            "w1",
            np.ones((1, 50_000), np.float32),
            "output 'w1' is float32 of shape (1, 50000), expected float32 of (6, 36)",
        ),
        (
            "features",
            np.ones((1, 1, 1, 1), np.float32),
            "output 'features' is float32 of shape (1, 1, 1, 1), expected float32 of (1, 4, 8, 8)",
        ),
        ("b1", np.ones((2, 3), np.float32), "output 'b1' has shape (2, 3), expected (H,)"),
        ("w2", np.ones((8, 5), np.float32), "output 'w2' is float32 of shape (8, 5), expected float32 of (8, 6)"),
        ("features", np.full((1, WIDTH, 8, 8), np.nan, np.float32), "output 'features' holds NaN or inf"),
        ("b2", np.full(8, np.inf, np.float32), "output 'b2' holds NaN or inf"),
        ("w2", np.zeros((8, HIDDEN)), "output 'w2' is float64 of shape (8, 6), expected float32"),
    ],
)
def test_a_neural_graph_with_wrong_outputs_is_refused(output, value, message, tmp_path: Path):  # type: ignore[no-untyped-def]
    net = neural_graph(tmp_path / "bad.onnx", **{output: value})
    with pytest.raises(NavlearnError, match="bad.onnx") as err:
        net.rollout_arrays(np.zeros((3, 8, 8), np.float32), np.zeros((8, 8), np.float32))
    assert message in str(err.value)


def test_plan_with_a_wrong_graph_is_one_line_exit_2(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    neural_graph(tmp_path / "bad.onnx")  # its features are for a side of 8; the window's is larger
    args = ["plan", "--map", "office_open", "--start", "5.6,8.9", "--goal", "3.3,6.7", "--planner", "neural"]
    assert main([*args, "--model", str(tmp_path / "bad.onnx")]) == 2
    err = capsys.readouterr().err
    assert (
        err.count("\n") == 1 and "bad.onnx: not a navlearn ONNX model (output 'features' is float32 of shape" in err
    ), err


def _selector_file(path: Path, **payload_changes) -> Path:  # type: ignore[no-untyped-def]
    save_model(path, SelectorMLP(SelectorConfig(hidden=(8,))), {"name": "test"})
    payload = torch.load(path, weights_only=True)
    for key, value in payload_changes.items():
        if key == "std":
            payload["state_dict"]["std"] = value
        else:
            payload[key] = value
    torch.save(payload, path)
    return path


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            {"config": {"n_candidates": 63, "n_costs": 4, "hidden": [10**9], "beta": -10.0}},
            "SelectorConfig.hidden[0] must be <= 4096",
        ),
        (
            {"config": {"n_candidates": 63, "n_costs": 4, "hidden": [8] * 17, "beta": -10.0}},
            "must list 1 to 16 layer widths",
        ),
        (
            {"config": {"n_candidates": 2500, "n_costs": 64, "hidden": [4096] * 16, "beta": -10.0}},
            "958314948 weights are over the limit of 20000000",  # each layer within bounds, 3.8 GB in all
        ),
        ({"std": torch.zeros(511)}, "feature scales (std) must be > 0"),
        ({"card": "notadict"}, "the model card must be a mapping, got str"),
    ],
)
def test_a_selector_file_asking_for_too_much_or_broken_is_refused(change, message, tmp_path: Path):  # type: ignore[no-untyped-def]
    path = _selector_file(tmp_path / "m.pt", **change)
    with pytest.raises(NavlearnError, match="m.pt") as err:
        load_model(path)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_a_selector_graph_answering_nan_the_wrong_width_or_integers_is_refused(tmp_path: Path):
    good = OnnxSelector(export_onnx(_selector_file(tmp_path / "m.pt"), tmp_path / "m.onnx"))
    obs = np.zeros(511, np.float32)
    assert good.logits(obs).shape == (63,)
    meta = {p.key: p.value for p in onnx.load(str(tmp_path / "m.onnx")).metadata_props if p.key != DIGEST_KEY}
    for name, logits, message in (
        ("nan.onnx", np.full((1, 63), np.nan, np.float32), "output 'logits' holds NaN or inf"),
        ("narrow.onnx", np.zeros((1, 5), np.float32), "output 'logits' is float32 of shape (1, 5), expected float32"),
        # an int64 graph ran a whole episode in which the robot never moved (an export review's finding)
        ("ints.onnx", np.zeros((1, 63), np.int64), "output 'logits' is int64 of shape (1, 63), expected float32"),
    ):
        graph = helper.make_graph(
            [
                helper.make_node("Constant", [], ["logits"], value=numpy_helper.from_array(logits, "l")),
                helper.make_node("Identity", ["logits"], ["adjusted"]),
            ],
            "crafted",
            [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["batch", 511])],
            [
                helper.make_tensor_value_info(n, helper.np_dtype_to_tensor_dtype(logits.dtype), None)
                for n in ("logits", "adjusted")
            ],
        )
        model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)], ir_version=8)
        for key, value in meta.items():
            entry = model.metadata_props.add()
            entry.key, entry.value = key, value
        onnx.save(model, str(tmp_path / name))
        with pytest.raises(NavlearnError, match=name) as err:
            OnnxSelector(tmp_path / name).logits(obs)
        assert message in str(err.value)
