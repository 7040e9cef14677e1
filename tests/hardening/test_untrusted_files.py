"""Files that are not what they claim to be (session 35's audit of untrusted input): a FIFO or a
device where a file is read, a config of gigabytes, torch files and archives that unpack to far
more than their size, ONNX graphs with operators navlearn's exports never use, damaged run
records. Each is one line on stderr and exit 2, read before anything large is allocated; none
hangs (a guard thread releases a FIFO's blocked reader, so a regression fails instead)."""

import json
import os
import threading
import zipfile
from pathlib import Path

import numpy as np
import pytest

from navlearn.cli.main import main
from navlearn.control.learned.selector import shipped_model_path
from tests.map_yaml import map_yaml

SIMULATE = ["simulate", "--scenario", "static"]
PLAN = ["plan", "--start", "0.3,0.3", "--goal", "0.8,0.8", "--map"]


def _fifo(path: Path) -> Path:
    """A FIFO at `path`; a daemon thread opens it after 20 s, so a reader blocked on it gets EOF."""
    os.mkfifo(path)

    def release() -> None:
        threading.Event().wait(20.0)
        os.close(os.open(path, os.O_RDWR | os.O_NONBLOCK))

    threading.Thread(target=release, daemon=True).start()
    return path


def _one_line_exit_2(args: list[str], capsys) -> str:  # type: ignore[no-untyped-def]
    code = main(args)
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and err.startswith("navlearn: error: "), err
    return err


def _map_yaml(d: Path, image: str) -> Path:
    (d / "m.yaml").write_text(map_yaml(image))
    return d / "m.yaml"


def test_a_fifo_or_a_device_where_a_file_is_read_is_refused(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    _fifo(tmp_path / "m.pgm")
    err = _one_line_exit_2([*PLAN, str(_map_yaml(tmp_path, "m.pgm"))], capsys)
    assert "a FIFO, not a regular file" in err
    for option in ("--config", "--realism", "--dwa-config"):
        err = _one_line_exit_2([*SIMULATE, option, str(_fifo(tmp_path / f"{option[2:]}.yaml"))], capsys)
        assert "a FIFO, not a regular file" in err, option
    assert "a device, not a regular file" in _one_line_exit_2([*SIMULATE, "--config", "/dev/zero"], capsys)


def test_a_config_over_a_mebibyte_is_refused_unread(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    big = tmp_path / "c.yaml"
    big.write_text("a: [" + "0, " * 400_000 + "0]\n")  # 1.2 MB: parsing it would take ~15 s and ~0.5 GB
    assert "larger than 1 MiB, the most read here" in _one_line_exit_2([*SIMULATE, "--config", str(big)], capsys)


def test_a_torch_file_with_a_compressed_record_is_refused(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    crafted = tmp_path / "m.pt"
    with zipfile.ZipFile(shipped_model_path("ppo")) as src, zipfile.ZipFile(crafted, "w", zipfile.ZIP_DEFLATED) as out:
        for member in src.infolist():  # the same records, deflated: a few MB of zeros could declare GBs
            out.writestr(member.filename, src.read(member))
    err = _one_line_exit_2([*SIMULATE, "--controller", "learned", "--model", str(crafted)], capsys)
    assert "a compressed record (torch.save writes none)" in err


def _graph(path: Path, op: str) -> Path:
    """A one-node ONNX graph with the global planner's metadata: a Loop of 10^15 trips (it ran
    for ever) or a custom operator."""
    import onnx
    from onnx import TensorProto, helper

    out = helper.make_tensor_value_info("out", TensorProto.FLOAT, None)
    if op == "Loop":
        body = helper.make_graph(
            [helper.make_node("Identity", ["cond"], ["cond_out"])],
            "body",
            [
                helper.make_tensor_value_info("i", TensorProto.INT64, []),
                helper.make_tensor_value_info("cond", TensorProto.BOOL, []),
            ],
            [helper.make_tensor_value_info("cond_out", TensorProto.BOOL, [])],
        )
        node = helper.make_node("Loop", ["trips", "keep"], [], body=body)
        inputs = [
            helper.make_tensor_value_info("trips", TensorProto.INT64, []),
            helper.make_tensor_value_info("keep", TensorProto.BOOL, []),
        ]
    else:
        node = helper.make_node("Evil", ["x"], ["out"], domain="com.example")
        inputs = [helper.make_tensor_value_info("x", TensorProto.FLOAT, [1])]
    model = helper.make_model(helper.make_graph([node], "g", inputs, [out]))
    model.metadata_props.add(key="navlearn_model_config", value="{}")
    onnx.save(model, str(path))
    return path


@pytest.mark.parametrize(("op", "message"), [("Loop", "it loops or branches (Loop)"), ("Evil", "com.example.Evil")])
def test_an_onnx_graph_that_loops_or_has_custom_operators_is_refused(op: str, message: str, tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    pytest.importorskip("onnxruntime")
    model = str(_graph(tmp_path / "m.onnx", op))
    args = ["plan", "--map", "office_open", "--start", "5.6,8.9", "--goal", "3.3,6.7", "--planner", "neural"]
    err = _one_line_exit_2([*args, "--model", model], capsys)
    assert "refused the graph: " in err and message in err
    err = _one_line_exit_2([*SIMULATE, "--controller", "learned", "--model", model], capsys)
    assert message in err


def test_archives_that_unpack_past_their_bound_are_refused(tmp_path: Path, monkeypatch, capsys):  # type: ignore[no-untyped-def]
    import hashlib

    from navlearn.planning.neural import dataset
    from navlearn.train import bc

    data = tmp_path / "data"
    dataset.generate_dataset(dataset.preset("tiny"), data, progress=False)
    monkeypatch.setattr(dataset, "MAX_SHARD_BYTES", 1000)  # the tiny shards, deflated as usual, still load
    assert len(dataset.load_split(data, "train")) > 0
    shard = data / "train_0000.npz"  # a bomb in its place, its checksum in meta.json as a forger would put it
    np.savez_compressed(shard, family=np.zeros(5_000_000, np.int8))  # 5 MB of zeros in ~5 KB: ~1000x
    meta = json.loads((data / "meta.json").read_text())
    meta["shards"][shard.name] = hashlib.sha256(shard.read_bytes()).hexdigest()
    (data / "meta.json").write_text(json.dumps(meta))
    with pytest.raises(Exception, match=r"its members unpack to over .*x its size; regenerate it"):
        dataset.load_split(data, "train")
    folder = tmp_path / "bc"
    folder.mkdir()
    rows = {"obs": np.zeros((5000, 511), np.float32), "label": np.zeros(5000, np.int64)}
    np.savez_compressed(folder / "data_val.npz", **rows, dwa_label=rows["label"], episode=rows["label"])
    monkeypatch.setattr(bc, "MAX_DATA_BYTES", 1000)
    err = _one_line_exit_2(["evaluate", "offline", "--data", str(folder)], capsys)
    assert "its members unpack to over" in err


def test_damaged_run_records_are_dropped_or_named(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    out = tmp_path / "eval"
    args = ["evaluate", "local", "--suite", "static", "--runs", "1", "--out", str(out), "--json"]
    assert main(args) == 0
    first = json.loads(capsys.readouterr().out)
    with open(out / "runs.jsonl", "ab") as fh:  # a line nested too deep for json, and one not UTF-8
        fh.write(b"[" * 100_000 + b"]" * 100_000 + b"\n\xff\xfe\n")
    assert main(args) == 0  # the good run is kept, the damaged lines dropped
    assert json.loads(capsys.readouterr().out)["controllers"] == first["controllers"]
    stamp = tmp_path / "stage.json"
    stamp.write_text("[" * 100_000 + "]" * 100_000)
    from navlearn.experiments.reproduce import _read_stamp

    assert _read_stamp(stamp) is None  # the stage is run again


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["evaluate", "local", "--suite", "static", "--runs", "1000000000000"], "--runs must be 1..100000"),
        (["evaluate", "global", "--family", "open", "--n-maps", "1000000000000"], "must be <= 10000"),
        (["evaluate", "local", "--suite", "static", "--runs", "2", "--workers", "100000"], "--workers must be 1..256"),
    ],
)
def test_counts_have_upper_bounds(args: list[str], message: str, capsys) -> None:  # type: ignore[no-untyped-def]
    if "--n-maps" in args:  # argparse's own refusal: exit 2 with its usage lines
        with pytest.raises(SystemExit) as info:
            main(args)
        assert info.value.code == 2 and message in capsys.readouterr().err
        return
    assert message in _one_line_exit_2(args, capsys)


def test_scenarios_and_training_configs_have_upper_bounds(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    from navlearn.errors import ConfigError
    from navlearn.train.ppo import PPOConfig

    scenario = tmp_path / "s.yaml"
    scenario.write_text("name: x\nmap: office_open\nstart: [5.6, 8.9, 0.0]\ngoal: [6.2, 8.9]\ntime_limit: 1.0e+15\n")
    assert "Scenario.time_limit must be <= 3600" in _one_line_exit_2(["simulate", "--scenario", str(scenario)], capsys)
    walkers = "".join(f"    - {{route: [[1.0, {1 + i * 0.001}], [2.0, 2.0]]}}\n" for i in range(501))
    scenario.write_text(
        "name: x\nmap: office_open\nstart: [5.6, 8.9, 0.0]\ngoal: [6.2, 8.9]\nmovers:\n  pedestrians:\n" + walkers
    )
    assert "movers.pedestrians holds 501, at most 500" in _one_line_exit_2(
        ["simulate", "--scenario", str(scenario)], capsys
    )
    with pytest.raises(ConfigError, match="PPOConfig.n_obstacles must be <= 100"):
        PPOConfig(n_obstacles=300_000_000)


def test_carmen_logs_with_a_nan_beam_count_or_an_endless_line_are_refused(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    import gzip

    log = tmp_path / "nan.log"
    log.write_text("FLASER nan 1 2 3\n")
    assert "the beam count must be an integer 1..100000, got nan" in _one_line_exit_2(["replay", str(log)], capsys)
    endless = tmp_path / "long.gz"
    with gzip.open(endless, "wb") as fh:
        fh.write(b"x" * 3_000_000)  # one line, no newline: read whole, it would take all it declares
    assert "is longer than 1601024 characters" in _one_line_exit_2(["replay", str(endless)], capsys)


def test_a_barn_folder_with_a_stray_grid_file_still_lists_its_worlds(tmp_path: Path) -> None:
    from navlearn.evaluation.suites import barn_worlds

    (tmp_path / "grid_files").mkdir()
    (tmp_path / "path_files").mkdir()
    np.save(tmp_path / "grid_files" / "grid_3.npy", np.zeros((30, 30), np.int8))
    np.save(tmp_path / "path_files" / "path_3.npy", np.zeros((2, 2), np.int64))
    np.save(tmp_path / "grid_files" / "grid_abc.npy", np.zeros((30, 30), np.int8))
    assert [p.name for p in barn_worlds(tmp_path, None)] == ["grid_3.npy"]


def test_a_fifo_given_as_a_model_is_named_as_no_regular_file(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    model = _fifo(tmp_path / "m.onnx")
    args = ["plan", "--map", "office_open", "--start", "5.6,8.9", "--goal", "3.3,6.7", "--planner", "neural"]
    assert "is not a regular file" in _one_line_exit_2([*args, "--model", str(model)], capsys)


def test_an_onnx_graph_with_external_weights_is_refused_before_any_is_read(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    """Read from bytes, onnxruntime would look for them from the working directory."""
    pytest.importorskip("onnxruntime")
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    weights = numpy_helper.from_array(np.ones(1024, np.float32), "w")
    graph = helper.make_graph(
        [helper.make_node("Add", ["x", "w"], ["out"])],
        "g",
        [helper.make_tensor_value_info("x", TensorProto.FLOAT, [1024])],
        [helper.make_tensor_value_info("out", TensorProto.FLOAT, [1024])],
        [weights],
    )
    model = helper.make_model(graph)
    model.metadata_props.add(key="navlearn_model_config", value="{}")
    path = tmp_path / "m.onnx"
    onnx.save(model, str(path), save_as_external_data=True, location="w.bin", size_threshold=0)
    assert (tmp_path / "w.bin").is_file()
    args = ["plan", "--map", "office_open", "--start", "5.6,8.9", "--goal", "3.3,6.7", "--planner", "neural"]
    assert "refused the graph: its weights lie in external files" in _one_line_exit_2(
        [*args, "--model", str(path)], capsys
    )


def test_header_values_and_model_configs_are_named_with_their_file(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    pytest.importorskip("onnxruntime")
    import onnx

    from navlearn.planning.neural.planner import shipped_model_path

    movingai = tmp_path / "m.map"
    movingai.write_text("type octile\nheight " + "9" * 5000 + "\nwidth 4\nmap\n....\n")  # past int()'s 4300 digits
    err = _one_line_exit_2(["plan", "--map", str(movingai), "--start", "0,0", "--goal", "1,1", "--cells"], capsys)
    assert "header needs integer 'height' and 'width'" in err and len(err) < 400  # not 5000 digits echoed
    model = onnx.load(str(shipped_model_path().with_suffix(".onnx")))
    config = next(p for p in model.metadata_props if p.key == "navlearn_model_config")
    config.value = json.dumps({**json.loads(config.value), "size": 10**6})
    crafted = tmp_path / "big.onnx"
    onnx.save(model, str(crafted))
    args = ["plan", "--map", "office_open", "--start", "5.6,8.9", "--goal", "3.3,6.7", "--planner", "neural"]
    err = _one_line_exit_2([*args, "--model", str(crafted)], capsys)
    assert f"{crafted}: ModelConfig.size must be <= 1024" in err


CLAIM_SCRIPT = """
import resource, sys
from pathlib import Path
import numpy as np
from navlearn.onnx_session import cpu_session, run_failure
session = cpu_session(Path(sys.argv[1]))
try:
    session.run(None, {"x": np.ones(1, np.float32)})
    print("ran")
except Exception as exc:
    print("failed:", run_failure(exc))
print("peak MB", resource.getrusage(resource.RUSAGE_SELF).ru_maxrss >> 10)
"""


def test_an_onnx_graph_claiming_gigabytes_fails_within_the_arena(tmp_path: Path):
    """A ConstantOfShape of 3 GiB from a constant shape: onnxruntime folded it while opening the
    graph (1 GiB per node, outside any bound) and ran it in full; now it is computed in `run`,
    which the process's arena (MAX_RUN_BYTES, 2 GiB) refuses. In a child process, so its peak
    memory is its own."""
    pytest.importorskip("onnxruntime")
    import subprocess
    import sys

    import onnx
    from onnx import TensorProto, helper, numpy_helper

    nodes = [
        helper.make_node("ConstantOfShape", ["shape"], ["big"]),
        helper.make_node("ReduceSum", ["big"], ["total"], keepdims=0),
        helper.make_node("Add", ["x", "total"], ["y"]),
    ]
    shape = numpy_helper.from_array(np.array([3 << 28], np.int64), "shape")  # 3 * 2^28 floats: 3 GiB
    graph = helper.make_graph(
        nodes,
        "claim",
        [helper.make_tensor_value_info("x", TensorProto.FLOAT, [1])],
        [helper.make_tensor_value_info("y", TensorProto.FLOAT, None)],
        [shape],
    )
    path = tmp_path / "claim.onnx"
    onnx.save(helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)]), str(path))
    out = subprocess.run(
        [sys.executable, "-c", CLAIM_SCRIPT, str(path)], capture_output=True, text=True, timeout=120, check=True
    ).stdout
    assert "failed:" in out and "Available memory" in out, out
    # 72 MB here, 1154 MB once in CI (not understood); without the arena 3271 MB: the claim was taken
    assert int(out.split("peak MB")[1]) < 2048, out


def test_an_onnx_graph_with_a_sparse_tensor_is_refused(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    """onnxruntime expands a sparse constant whole when it opens the graph: 2 GB from a few bytes."""
    pytest.importorskip("onnxruntime")
    import onnx
    from onnx import TensorProto, helper

    values = helper.make_tensor("v", TensorProto.FLOAT, [1], [1.0])
    indices = helper.make_tensor("i", TensorProto.INT64, [1], [0])
    sparse = helper.make_sparse_tensor(values, indices, [1 << 29])
    node = helper.make_node("Constant", [], ["out"], sparse_value=sparse)
    out = helper.make_tensor_value_info("out", TensorProto.FLOAT, None)
    model = helper.make_model(helper.make_graph([node], "g", [], [out]))
    model.metadata_props.add(key="navlearn_model_config", value="{}")
    path = tmp_path / "m.onnx"
    onnx.save(model, str(path))
    args = ["plan", "--map", "office_open", "--start", "5.6,8.9", "--goal", "3.3,6.7", "--planner", "neural"]
    assert "refused the graph: it holds sparse tensors (Constant)" in _one_line_exit_2(
        [*args, "--model", str(path)], capsys
    )
