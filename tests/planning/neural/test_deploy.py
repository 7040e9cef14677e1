from pathlib import Path

import numpy as np
import pytest
import torch

from navlearn.errors import NavlearnError
from navlearn.evaluation.global_planners import sample_pairs
from navlearn.maps import Costmap, generate_map
from navlearn.planning.neural.deploy import OnnxFastNet, export_onnx
from navlearn.planning.neural.encoding import encode, static_channels
from navlearn.planning.neural.model import ModelConfig, build_model, save_model
from navlearn.planning.neural.planner import NeuralPlanner

CONFIG = ModelConfig(variant="fast", size=32, width=8)


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory) -> Path:  # type: ignore[no-untyped-def]
    torch.manual_seed(0)
    return save_model(tmp_path_factory.mktemp("onnx") / "model.pt", build_model(CONFIG), CONFIG)


def test_onnx_arrays_equal_torch_and_plans_are_the_same(checkpoint: Path, tmp_path: Path):
    onnx_path = export_onnx(checkpoint, tmp_path / "model.onnx")
    net = OnnxFastNet(onnx_path)
    assert net.config == CONFIG
    torch_planner = NeuralPlanner.from_checkpoint(checkpoint)
    static = static_channels(np.where(np.random.default_rng(0).random((32, 32)) < 0.2, 254, 0).astype(np.uint8))
    goal_plane = encode(static, (3, 4), (20, 25))[4]
    arrays = net.rollout_arrays(static, goal_plane), torch_planner.model.rollout_arrays(static, goal_plane)
    for a, b in zip(*arrays, strict=True):
        assert a.shape == b.shape and np.allclose(a, b, atol=1e-4)
    onnx_planner = NeuralPlanner.from_checkpoint(onnx_path)
    rng = np.random.default_rng(1)
    cm = Costmap.from_grid(generate_map("open", 5), robot_radius=0.105)
    free = np.argwhere(cm.data < 253)
    for _ in range(5):
        s, g = free[rng.integers(len(free), size=2)]
        r1, r2 = torch_planner.plan_cells(cm, s, g), onnx_planner.plan_cells(cm, s, g)
        assert r1.status is r2.status and np.array_equal(r1.cells, r2.cells)


def test_a_heading_model_exports_its_heading_table(tmp_path: Path):
    from dataclasses import replace

    config = replace(CONFIG, heading=True)
    torch.manual_seed(2)
    model = build_model(config)
    torch.nn.init.normal_(model.heading.weight)  # type: ignore[union-attr]
    onnx_path = export_onnx(save_model(tmp_path / "heading.pt", model, config), tmp_path / "heading.onnx")
    static = static_channels(np.zeros((32, 32), np.uint8))
    goal_plane = encode(static, (3, 4), (20, 25))[4]
    onnx_arrays = OnnxFastNet(onnx_path).rollout_arrays(static, goal_plane)
    torch_arrays = model.eval().rollout_arrays(static, goal_plane)
    assert len(onnx_arrays) == 6 and onnx_arrays[-1].any()
    for a, b in zip(onnx_arrays, torch_arrays, strict=True):
        assert a.shape == b.shape and np.allclose(a, b, atol=1e-4)


def test_bad_onnx_files_and_backends_are_named(checkpoint: Path, tmp_path: Path):
    bad = tmp_path / "bad.onnx"
    bad.write_bytes(b"not onnx")
    with pytest.raises(NavlearnError, match="not a navlearn ONNX model"):
        OnnxFastNet(bad)
    with pytest.raises(NavlearnError, match="not found"):
        OnnxFastNet(tmp_path / "missing.onnx")
    import json
    from dataclasses import asdict

    import onnx
    from onnx import TensorProto, helper

    graph = helper.make_graph(  # a valid ONNX file with our metadata but not our outputs
        [helper.make_node("Identity", ["static"], ["features"])],
        "other",
        [helper.make_tensor_value_info("static", TensorProto.FLOAT, [1, 3, 8, 8])],
        [helper.make_tensor_value_info("features", TensorProto.FLOAT, [1, 3, 8, 8])],
    )
    other = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    entry = other.metadata_props.add()
    entry.key, entry.value = "navlearn_model_config", json.dumps(asdict(CONFIG))
    onnx.save(other, str(tmp_path / "other.onnx"))
    with pytest.raises(NavlearnError, match="its outputs are"):
        OnnxFastNet(tmp_path / "other.onnx")
    with pytest.raises(NavlearnError, match="needs a .onnx"):
        NeuralPlanner.from_checkpoint(checkpoint, backend="onnx")
    with pytest.raises(NavlearnError, match="backend must be"):
        NeuralPlanner.from_checkpoint(checkpoint, backend="tensorrt")


@pytest.mark.parametrize("backend", ["torch", "onnx"])
def test_the_shipped_model_loads_and_plans_on_the_built_in_maps(backend: str):
    from navlearn.maps import resolve_map

    planner = NeuralPlanner.from_checkpoint(backend=backend)
    assert planner.encoding.size == 64
    ok = 0
    for name in ("turtlebot3_world", "office_open", "office_cluttered"):
        cm = Costmap.from_grid(resolve_map(name), robot_radius=0.105)
        for s, g in sample_pairs(cm, 4, np.random.default_rng(0)):
            result = planner.plan_cells(cm, s, g)
            if result.ok:
                ok += 1
                assert (cm.data[result.cells[:, 0], result.cells[:, 1]] < 253).all()
                assert tuple(result.cells[0]) == tuple(s) and tuple(result.cells[-1]) == tuple(g)
    assert ok >= 11  # of 12 pairs on one connected region, at least 2 m apart


def test_a_flipped_bit_in_an_onnx_weight_is_refused(checkpoint: Path, tmp_path: Path):
    """ONNX files carry no checksum: a bit flipped in the shipped planner's weights loaded and
    planned, its features finite but wrong (27 of 30 paths changed; an export review's finding).
    Exports and the shipped file carry their graph's SHA-256, checked when a session opens."""
    import onnx

    from navlearn.onnx_session import DIGEST_KEY, graph_digest
    from navlearn.planning.neural.planner import shipped_model_path

    exported = onnx.load(str(export_onnx(checkpoint, tmp_path / "model.onnx")))
    shipped = onnx.load(str(shipped_model_path().with_suffix(".onnx")))
    for model in (exported, shipped):
        assert {p.key: p.value for p in model.metadata_props}[DIGEST_KEY] == graph_digest(model.graph)
    weight = max(shipped.graph.initializer, key=lambda t: len(t.raw_data))
    data = bytearray(weight.raw_data)
    data[len(data) // 2] ^= 0x40  # one exponent bit of one float
    weight.raw_data = bytes(data)
    onnx.save(shipped, str(tmp_path / "flipped.onnx"))
    with pytest.raises(NavlearnError, match="flipped.onnx: the model is damaged: its graph differs"):
        OnnxFastNet(tmp_path / "flipped.onnx")
    kept = [p for p in shipped.metadata_props if p.key != DIGEST_KEY]  # another exporter's file: taken as it is
    del shipped.metadata_props[:]
    shipped.metadata_props.extend(kept)
    onnx.save(shipped, str(tmp_path / "foreign.onnx"))
    OnnxFastNet(tmp_path / "foreign.onnx")


def test_an_onnx_file_with_other_inputs_a_paper_config_or_no_heading_table_is_refused_at_load(
    checkpoint: Path, tmp_path: Path
):
    """These loaded (and passed the ROS node's start-up checks) and failed at the first plan, or
    planned with the heading table at zero (an export review's finding)."""
    import onnx

    from navlearn.onnx_session import DIGEST_KEY

    good = onnx.load(str(export_onnx(checkpoint, tmp_path / "model.onnx")))

    def variant(name: str, edit) -> Path:  # type: ignore[no-untyped-def]
        model = onnx.ModelProto()
        model.CopyFrom(good)
        edit(model)
        kept = [p for p in model.metadata_props if p.key != DIGEST_KEY]  # crafted: no digest
        del model.metadata_props[:]
        model.metadata_props.extend(kept)
        onnx.save(model, str(tmp_path / name))
        return tmp_path / name

    def rename_input(model):  # type: ignore[no-untyped-def]
        for node in model.graph.node:
            node.input[:] = ["x" if i == "static" else i for i in node.input]
        model.graph.input[0].name = "x"

    def set_config(**fields):  # type: ignore[no-untyped-def]
        def edit(model):  # type: ignore[no-untyped-def]
            import json

            for p in model.metadata_props:
                if p.key == "navlearn_model_config":
                    p.value = json.dumps({**json.loads(p.value), **fields})

        return edit

    def drop_e(model):  # type: ignore[no-untyped-def]
        outputs = [o for o in model.graph.output if o.name != "e"]
        del model.graph.output[:]
        model.graph.output.extend(outputs)

    with pytest.raises(NavlearnError, match=r"its inputs are \['goal', 'x'\], expected \('static', 'goal'\)"):
        OnnxFastNet(variant("renamed.onnx", rename_input))
    with pytest.raises(NavlearnError, match="its config says the paper variant; only fast exports"):
        OnnxFastNet(variant("paper.onnx", set_config(variant="paper")))

    def heading_without_e(model):  # type: ignore[no-untyped-def]
        set_config(heading=True)(model)
        drop_e(model)

    with pytest.raises(NavlearnError, match="a heading model without its heading table"):
        OnnxFastNet(variant("heading.onnx", heading_without_e))
