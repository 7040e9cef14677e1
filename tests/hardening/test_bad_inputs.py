"""Bad input files and arguments: one line on stderr, exit 2, never a traceback, nothing
accepted silently. Each case builds its files in a fresh folder and runs the CLI's main()."""

import json
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import navlearn
from navlearn.cli.main import main
from navlearn.errors import ConfigError
from navlearn.planning.neural.dataset import DatasetConfig
from navlearn.train.global_planner import TrainConfig
from tests.map_yaml import map_yaml

PLAN = ["plan", "--start", "0,0", "--goal", "1,1", "--cells", "--map"]
SIMULATE = ["simulate", "--scenario", "static"]
_LISTENING: list[socket.socket] = []


def _busy_port() -> int:
    """A loopback port another socket listens on (kept open for the session)."""
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    sock.listen()
    _LISTENING.append(sock)
    return int(sock.getsockname()[1])


def _npy_header(path: Path, shape: tuple[int, ...], descr: str = "<f8") -> None:
    with open(path, "wb") as fh:
        np.lib.format.write_array_header_1_0(fh, {"descr": descr, "fortran_order": False, "shape": shape})
        fh.write(b"\0" * 64)


def bomb(d: Path) -> list[str]:
    (d / "m.pgm").write_bytes(b"P5\n100000 100000\n255\n\0\0")
    (d / "m.yaml").write_text(map_yaml("m.pgm"))
    return [*PLAN, str(d / "m.yaml")]


def big_png(d: Path) -> list[str]:  # under PIL's limit, over navlearn's (set to 10^6 below)
    Image.new("L", (1200, 1000), 254).save(d / "m.png")
    (d / "m.yaml").write_text(map_yaml("m.png"))
    return [*PLAN, str(d / "m.yaml")]


def big_npy(d: Path) -> list[str]:
    _npy_header(d / "m.npy", (100000, 100000))
    return [*PLAN, str(d / "m.npy")]


def float_tiff(d: Path) -> list[str]:  # NaN pixels read as free space before
    pixels = np.full((20, 20), 254.0, np.float32)
    pixels[:, 10] = np.nan
    Image.fromarray(pixels, "F").save(d / "m.tiff")
    (d / "m.yaml").write_text(map_yaml("m.tiff", 0.1, "mode: scale\n"))
    return [*PLAN, str(d / "m.yaml")]


def npy(array: np.ndarray) -> Callable[[Path], list[str]]:
    def make(d: Path) -> list[str]:
        np.save(d / "m.npy", array, allow_pickle=True)
        return [*PLAN, str(d / "m.npy")]

    return make


def truncated_npy(d: Path) -> list[str]:
    _npy_header(d / "m.npy", (30, 30))
    return [*PLAN, str(d / "m.npy")]


def text(name: str, content: str, *args: str) -> Callable[[Path], list[str]]:
    def make(d: Path) -> list[str]:
        (d / name).write_text(content)
        return [a.replace("FILE", str(d / name)) for a in args]

    return make


def simulate_with(option: str, content: str) -> Callable[[Path], list[str]]:
    """`simulate --scenario static OPTION FILE`, FILE a YAML of `content`."""
    return text("c.yaml", content, *SIMULATE, option, "FILE")


SCENARIO = "name: x\nmap: office_open\nstart: [5.6, 8.9, 0.0]\ngoal: [6.2, 8.9]\n"
ROWS_5_HEADER_3 = "type octile\nheight 3\nwidth 4\nmap\n" + "....\n" * 5


def missing_beside(d: Path) -> list[str]:
    (d / "cwd").mkdir()
    grid = np.zeros((20, 20), np.int8)
    np.save(d / "cwd" / "m.npy", grid)  # in the working directory, not beside the scenario
    (d / "s").mkdir()
    (d / "s" / "scenario.yaml").write_text("map: m.npy\nstart: [-4, 6, 0]\ngoal: [-3, 6]\n")
    return ["simulate", "--scenario", str(d / "s" / "scenario.yaml")]


CASES = [
    ("image header 100000 x 100000", bomb, "declares more pixels than PIL opens"),
    ("image over the map limit", big_png, "a 1000 x 1200 map (1200000 cells) is over the limit of 1000000 cells"),
    (".npy header (100000, 100000)", big_npy, "a 100000 x 100000 map (10000000000 cells) is over the limit"),
    ("32-bit float TIFF with NaN pixels", float_tiff, "32-bit images are not map_server maps (use 8 or 16 bits)"),
    ("complex .npy", npy(np.zeros((5, 5), complex)), "must hold booleans, integers or real floats, got dtype complex"),
    ("object .npy", npy(np.array([[None]], object)), "got dtype object"),
    ("truncated .npy", truncated_npy, "the header declares 7200 bytes of data but 64 follow"),
    ("3-D .npy", npy(np.zeros((2, 2, 2))), "a BARN grid is a 2D array of 0 and 1, got shape (2, 2, 2)"),
    (
        "MovingAI 3 rows in the header, 5 in the body",
        text("m.map", ROWS_5_HEADER_3, *PLAN, "FILE"),
        "expected 3 rows (the header's height) but the map has 5",
    ),
    ("MovingAI height 0", text("m.map", "type octile\nheight 0\nwidth 4\nmap\n", *PLAN, "FILE"), "must be >= 1"),
    (
        "MovingAI huge header",
        text("m.map", "type octile\nheight 99999999\nwidth 99999999\nmap\n.\n", *PLAN, "FILE"),
        "is over the limit",
    ),
    (
        "--cells 99999999999999999999,0",
        lambda d: ["plan", "--map", "office_open", "--cells", "--start", "99999999999999999999,0", "--goal", "1,1"],
        "--start is beyond any map",
    ),
    (
        "scenario obstacles: 5",
        text("s.yaml", SCENARIO + "obstacles: 5\n", "simulate", "--scenario", "FILE"),
        "obstacles must be a list",
    ),
    (
        "scenario time_limit: .inf",
        text("s.yaml", SCENARIO + "time_limit: .inf\n", "simulate", "--scenario", "FILE"),
        "Scenario.time_limit must be finite, got inf",
    ),
    (
        "scenario start off the map",
        text("s.yaml", SCENARIO.replace("5.6, 8.9, 0.0", "500, 8.9, 0"), "simulate", "--scenario", "FILE"),
        "the start (500, 8.9) is off the map (x 0 to 12 m, y 0 to 9.6 m)",
    ),
    (
        "scenario start: '123' (text, read as (1, 2, 3) before)",
        text("s.yaml", SCENARIO.replace("[5.6, 8.9, 0.0]", "'123'"), "simulate", "--scenario", "FILE"),
        "start must be a list of numbers [x, y, heading], got '123'",
    ),
    (
        "scenario goal off the map",
        text("s.yaml", SCENARIO.replace("6.2, 8.9", "6.2, -1"), "simulate", "--scenario", "FILE"),
        "the goal (6.2, -1) is off the map",
    ),
    (
        "scenario YAML syntax error",
        text("s.yaml", "name: [x\nmap: office_open\n", "simulate", "--scenario", "FILE"),
        "not valid YAML (line 2, column 4",
    ),
    ("scenario map missing beside it (present in the cwd)", missing_beside, "map file not found: "),
    (
        "map_server YAML syntax error",
        text("m.yaml", "image: m.pgm\nresolution: [0.05\n", *PLAN, "FILE"),
        "not valid YAML (line 3, column 1",
    ),
    (
        "map_server resolution: true",
        text("m.yaml", "image: m.pgm\nresolution: true\norigin: [0, 0, 0]\n", *PLAN, "FILE"),
        "field 'resolution' must be a number, got True",
    ),
    (
        "export onnx into a folder where no file can be made",
        lambda d: ["export", "onnx", "--out", "/proc/navlearn_test.onnx"],
        "No such file or directory: /proc/navlearn_test.onnx",  # not the temporary file's name
    ),
    (
        "simulate --bag where no folder can be made (before the episode)",
        lambda d: [*SIMULATE, "--bag", "/proc/navlearn_test_bag"],
        "No such file or directory (cannot write in the folder): /proc",
    ),
    (
        "simulate --plot naming a file",
        text("f.txt", "keep", *SIMULATE, "--plot", "FILE"),
        "f.txt is a file where a folder is to be made",
    ),
    (
        "maps generate --out naming a file",
        text("f.txt", "keep", "maps", "generate", "--out", "FILE"),
        "f.txt is a file where a folder is to be made",
    ),
    (
        "evaluate global --out naming a file (found before the pairs are planned)",
        text("f.txt", "keep", "evaluate", "global", "--maps", "office_open", "--planner", "astar", "--out", "FILE"),
        "f.txt is a file where a folder is to be made",
    ),
    (
        "simulate --model with a shipped name that is not bc, ppo or learned",
        lambda d: [*SIMULATE, "--controller", "bc_fast", "--model", "src/navlearn/data/models/learned_dwa_ppo.pt"],
        "--model PATH goes with --controller bc, ppo, learned, not bc_fast",
    ),
    (
        "evaluate global --planner neural_paper with the shipped fast model",
        lambda d: (
            ["evaluate", "global", "--maps", "office_open", "--planner", "neural_paper", "--paper-model"]
            + [str(Path(navlearn.__file__).parent / "data" / "models" / "neural_global.pt")]
        ),
        "the planner neural_paper needs a paper-variant model; ",
    ),
    (
        "plan --model with A*",
        lambda d: ["plan", "--map", "office_open", "--start", "5.6,8.9", "--goal", "3.3,6.7", "--model", "x.onnx"],
        "--model goes with a neural planner in --planner (astar takes none), not astar",
    ),
    (
        "evaluate local --global-model behind A* alone",
        lambda d: ["evaluate", "local", "--suite", "static", "--runs", "1", "--global-model", "x.pt"],
        "--global-model goes with a neural global planner in --global-planner (astar takes none)",
    ),
    ("--speed without --live", lambda d: [*SIMULATE, "--speed", "2"], "--speed paces the live view: give --live too"),
    ("--live-port 70000", lambda d: [*SIMULATE, "--live", "--live-port", "70000"], "LiveView.port must be <= 65535"),
    ("--live --speed 0", lambda d: [*SIMULATE, "--live", "--speed", "0"], "LiveView.speed must be > 0"),
    ("--live-port in use", lambda d: [*SIMULATE, "--live", "--live-port", str(_busy_port())], "is the port in use?"),
    (
        "DWA config YAML syntax error",
        simulate_with("--dwa-config", "horizon: : 1\n"),
        "not valid YAML (line 1, column 10",
    ),
    (
        "DWA config n_v: 2.5",
        simulate_with("--dwa-config", "n_v: 2.5\n"),
        "DWAConfig.n_v must be an integer, got 2.5",
    ),
    (
        "DWA config rollout_dt: 1.0e-8 (a billion rollout points)",
        simulate_with("--dwa-config", "rollout_dt: 1.0e-8\n"),
        "DWAConfig.rollout_dt must be >= horizon / 1000 = 0.0017 s (at most 1000 points per rollout), got 1e-08",
    ),
    (
        "evaluate global --pairs 1000000000",
        lambda d: ["evaluate", "global", "--maps", "office_open", "--planner", "astar", "--pairs", "1000000000"],
        "at most 10000 start-goal pairs per map, got 1000000000",
    ),
    (
        "dataset episodes: {train: 1.0e+11}",
        text(
            "p.yaml",
            "episodes: {train: 1.0e+11, val: 1, test: 1}\n",
            "data",
            "global",
            "--config",
            "FILE",
            "--out",
            "o",
        ),
        "DatasetConfig.episodes.train must be <= 1000000, got 100000000000.0",
    ),
    (
        "config navigation: {costmap: 5}",
        simulate_with("--config", "navigation: {costmap: 5}\n"),
        "NavigatorConfig.costmap must be a mapping of CostmapConfig's fields, got 5",
    ),
    (
        "config navigation: [1]",
        simulate_with("--config", "navigation: [1]\n"),
        "must be a mapping of NavigatorConfig's fields, got [1]",
    ),
    (
        "config navigation: {mark_scans: 'no'} (text, not YAML's false)",
        simulate_with("--config", "navigation: {mark_scans: 'no'}\n"),
        "NavigatorConfig.mark_scans must be true or false, got 'no'",
    ),
]


@pytest.mark.parametrize(("case", "make", "message"), CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_one_line_exit_2(case: str, make, message: str, tmp_path: Path, capsys, monkeypatch, recwarn):  # type: ignore[no-untyped-def]
    monkeypatch.setenv("NAVLEARN_MAX_MAP_CELLS", "1000000" if case == "image over the map limit" else "")
    args = make(tmp_path)
    monkeypatch.chdir(tmp_path / "cwd" if (tmp_path / "cwd").is_dir() else tmp_path)
    code = main(args)
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and err.startswith("navlearn: error: ") and message in err, err
    assert not [str(w.message) for w in recwarn if not issubclass(w.category, DeprecationWarning)]


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: TrainConfig(rollout_episodes=-1), "TrainConfig.rollout_episodes must be >= 1, got -1"),
        (lambda: TrainConfig(max_steps_per_epoch=0), "TrainConfig.max_steps_per_epoch must be >= 1, got 0"),
        (lambda: DatasetConfig(episodes={"train": 2.5, "val": 1, "test": 1}), "episodes.train must be an integer"),
        (lambda: DatasetConfig(episodes=5), "DatasetConfig.episodes must give ('train', 'val', 'test') counts"),  # type: ignore[arg-type]
    ],
)
def test_training_and_dataset_counts_are_checked(make, message):  # type: ignore[no-untyped-def]
    with pytest.raises(ConfigError, match=re.escape(message)):
        make()


def test_config_kinds_accept_what_the_code_itself_builds():
    from navlearn.config import from_dict
    from navlearn.control.dwa import DWAConfig
    from navlearn.control.learned.model import SelectorConfig
    from navlearn.train.ppo import PPOConfig

    assert SelectorConfig(hidden=tuple(np.array([64, 64]))).hidden == (64, 64)  # numpy integers
    assert DWAConfig(horizon=6.9, rollout_dt=0.0069).horizon == 6.9  # 1000 points, as the planner rounds them
    assert from_dict(PPOConfig, {"walkers": [2, 4]}).walkers == (2, 4)
    with pytest.raises(ConfigError, match=re.escape("PPOConfig.walkers[0] must be an integer, got 1.5")):
        from_dict(PPOConfig, {"walkers": [1.5, 2]})


def test_the_map_size_limit_is_configurable(tmp_path: Path, capsys, monkeypatch):  # type: ignore[no-untyped-def]
    np.save(tmp_path / "m.npy", np.zeros((5, 5), np.int64))
    monkeypatch.setenv("NAVLEARN_MAX_MAP_CELLS", "24")
    assert main([*PLAN, str(tmp_path / "m.npy")]) == 2
    assert "a 5 x 5 map (25 cells) is over the limit of 24 cells" in capsys.readouterr().err
    monkeypatch.setenv("NAVLEARN_MAX_MAP_CELLS", "25")
    assert main([*PLAN, str(tmp_path / "m.npy")]) == 0
    monkeypatch.setenv("NAVLEARN_MAX_MAP_CELLS", "lots")
    assert main([*PLAN, str(tmp_path / "m.npy")]) == 2
    assert "NAVLEARN_MAX_MAP_CELLS must be a positive integer, got 'lots'" in capsys.readouterr().err


def test_a_far_world_point_is_out_of_bounds_without_warnings(capsys, recwarn):  # type: ignore[no-untyped-def]
    assert main(["plan", "--map", "office_open", "--start", "1e308,-1e308", "--goal", "1,1"]) == 1
    assert "OUT_OF_BOUNDS" in capsys.readouterr().err and not [w for w in recwarn if w.category is RuntimeWarning]


def _dataset(expert: Path, d: Path) -> Path:
    data = d / "data"
    shutil.copytree(expert, data)
    return data


def broken_meta(content: str) -> Callable[[Path, Path], Path]:
    def make(expert: Path, d: Path) -> Path:
        data = _dataset(expert, d)
        (data / "meta.json").write_text(content)
        return data

    return make


def meta_edit(edit: Callable[[dict], None]) -> Callable[[Path, Path], Path]:
    def make(expert: Path, d: Path) -> Path:
        data = _dataset(expert, d)
        meta = json.loads((data / "meta.json").read_text())
        edit(meta)
        (data / "meta.json").write_text(json.dumps(meta))
        return data

    return make


def broken_archive(expert: Path, d: Path) -> Path:
    """A shard whose archive is broken, with meta.json's checksum updated to match it."""
    import hashlib

    data = _dataset(expert, d)
    shard = data / "train_0000.npz"
    raw = bytearray(shard.read_bytes())
    raw[len(raw) // 2 : len(raw) // 2 + 64] = b"\xff" * 64
    shard.write_bytes(bytes(raw))
    meta = json.loads((data / "meta.json").read_text())
    meta["shards"]["train_0000.npz"] = hashlib.sha256(bytes(raw)).hexdigest()
    (data / "meta.json").write_text(json.dumps(meta))
    return data


DATASETS = [
    (
        "empty meta.json",
        broken_meta(""),
        "meta.json: not readable JSON (Expecting value: line 1 column 1 (char 0)); delete it and run `navlearn "
        "data global` on the folder again",
    ),
    ("broken meta.json", broken_meta('{"config": '), "meta.json: not readable JSON"),
    ("meta.json a list", broken_meta("[]"), "expected a mapping with config, shards and counts"),
    ("meta.json without size", meta_edit(lambda m: m["config"].pop("size")), "config needs finite numbers size"),
    ("meta.json size NaN", meta_edit(lambda m: m["config"].update(size=float("nan"))), "config needs finite numbers"),
    ("meta.json size 1e300", meta_edit(lambda m: m["config"].update(size=1e300)), "config size must be 8..1024"),
    (
        "meta.json naming a shard outside the folder",
        meta_edit(lambda m: m["shards"].update({"../train_0000.npz": "0" * 64})),
        "shards must map names like train_0000.npz",
    ),
    ("a shard that fails its checksum", meta_edit(lambda m: m["shards"].update({"train_0000.npz": "0"})), "checksum"),
    ("a shard whose checksum matches but whose archive is broken", broken_archive, "not a readable .npz archive"),
]


DATASET_RUNS = [("train", *case) for case in DATASETS] + [
    ("data", *case) for case in DATASETS if "meta.json" in case[0]
]
"""`data global` reads meta.json to resume; it regenerates a shard failing its checksum and keeps one matching it."""


@pytest.mark.parametrize(
    ("command", "case", "make", "message"), DATASET_RUNS, ids=[f"{c[0]}: {c[1]}" for c in DATASET_RUNS]
)
def test_broken_datasets_are_one_line_exit_2(
    command: str, case: str, make, message: str, expert: Path, tmp_path: Path, capsys
):  # type: ignore[no-untyped-def]
    data = make(expert, tmp_path)
    if command == "train":
        args = ["train", "global", "--data", str(data), "--out", str(tmp_path / "run"), "--width", "8"]
    else:
        args = ["data", "global", "--preset", "tiny", "--out", str(data)]
    code = main(args)
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and message in err, err


def _default_sigint() -> None:
    """In the child: Ctrl-C's default disposition, which Python needs to install its handler. A
    test run started in the background (`pytest ... &` in a script) ignores SIGINT, and its
    children would inherit that and never be interrupted."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_during_evaluate_is_one_line_exit_130_and_keeps_the_runs(tmp_path: Path):
    out = tmp_path / "eval"
    # 400 runs (batches of 16): a loaded machine that reads the first batch late still interrupts the run
    cmd = [sys.executable, "-m", "navlearn.cli.main", "evaluate", "local", "--suite", "static", "--runs", "400"]
    proc = subprocess.Popen(
        [*cmd, "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_default_sigint,
    )
    runs = out / "runs.jsonl"
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and not (runs.is_file() and runs.read_text().count("\n") >= 2):  # compiled
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    text = "\n".join(line for line in err.splitlines() if line and not line.startswith("runs:"))  # no bar
    assert proc.returncode == 130 and text == "navlearn: interrupted (evaluate local)", text
    lines = runs.read_text().splitlines()
    assert 2 <= len(lines) < 400 and all(json.loads(line)["controller"] == "dwa" for line in lines)


def _bc_split(d: Path, **changes: np.ndarray) -> None:
    """data_val.npz and data_meta.npz of 4 paper observations, with `changes` in both."""
    arrays = {
        "obs": np.zeros((4, 511), np.float32),
        "label": np.arange(4),
        "dwa_label": np.arange(4),
        "episode": np.zeros(4, np.int64),
    }
    for split in ("val", "meta"):
        np.savez(d / f"data_{split}.npz", **{**arrays, **changes})


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda d: _bc_split(d), ""),  # the good case: it runs
        (lambda d: (d / "data_val.npz").write_bytes(b"PK\x03\x04" + b"\0" * 20), "not an .npz archive"),
        (lambda d: _bc_split(d, obs=np.zeros(511, np.float32)), "obs must be a (N, D) float32 array"),
        (lambda d: _bc_split(d, obs=np.zeros((4, 511))), "obs must be a (N, D) float32 array, got float64"),
        (lambda d: _bc_split(d, obs=np.full((4, 511), np.nan, np.float32)), "obs holds NaN or inf"),
        (lambda d: _bc_split(d, label=np.array([0, 1, 2, 1000])), "candidate indices 0..62 of the model's lattice"),
        (lambda d: _bc_split(d, label=np.array([0, 1, 2, -5])), "label must be candidate indices >= 0, got -5"),
        (lambda d: _bc_split(d, label=np.zeros(4, np.float32)), "label must be 4 integers"),
        (lambda d: _bc_split(d, dwa_label=np.arange(3)), "dwa_label must be 4 integers"),
    ],
)
def test_broken_bc_data_is_one_line_exit_2(make, message: str, tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    _bc_split(tmp_path)
    make(tmp_path)
    code = main(["evaluate", "offline", "--data", str(tmp_path), "--controller", "bc"])
    err = capsys.readouterr().err
    if not message:
        assert code == 0, err
    else:
        assert code == 2 and err.count("\n") == 1 and message in err, err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["plan", "--map", "office_open", "--start", "1,1", "--goal", "2,2", "--plot", "m.onnx"],
            "--plot: must name a .png",
        ),
        (["maps", "show", "office_open", "--out", "notes.txt"], "--out: must name a .png file, got 'notes.txt'"),
        (["export", "onnx", "--out", "m.txt"], "--out: must name a .onnx file, got 'm.txt'"),  # loaders go by suffix
        (["export", "onnx", "--out", "M.ONNX"], "--out: must name a .onnx file, got 'M.ONNX'"),  # case and all
    ],
)
def test_an_output_of_the_wrong_kind_is_refused_before_anything_is_written(
    args, message, tmp_path, capsys, monkeypatch
):  # type: ignore[no-untyped-def]
    monkeypatch.chdir(tmp_path)
    (tmp_path / args[-1]).write_text("keep me")
    with pytest.raises(SystemExit) as exit_:
        main(args)
    assert exit_.value.code == 2 and message in capsys.readouterr().err
    assert (tmp_path / args[-1]).read_text() == "keep me"


@pytest.mark.parametrize(
    "args",
    [
        ["train", "bc", "--out", ""],
        ["evaluate", "local", "--suite", "static", "--out", " "],
        ["simulate", "--scenario", "static", "--model", ""],
        ["export", "onnx", "--out", ".onnx", "--model", ""],
        ["check", "--controller", "ppo", "--model", ""],  # the shipped model was checked
        ["simulate", "--scenario", "static", "--dwa-config", ""],  # the default DWA ran
    ],
    ids=[
        "train bc --out",
        "evaluate local --out",
        "simulate --model",
        "export onnx --model",
        "check --model",
        "--dwa-config",
    ],
)
def test_an_empty_path_is_refused_not_read_as_the_current_folder(args, tmp_path, capsys, monkeypatch):  # type: ignore[no-untyped-def]
    monkeypatch.chdir(tmp_path)  # Path("") is ".": the run went here, a model was read from ./best.pt
    with pytest.raises(SystemExit) as exit_:
        main(args)
    assert exit_.value.code == 2 and "must name a file or folder, got an empty path" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())
