"""The learned-DWA commands: train bc|ppo, evaluate offline, evaluate local with bc/ppo/--model."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from navlearn.cli.main import main


@pytest.fixture(scope="module")
def bc_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("bc_cli")
    assert main(["train", "bc", "--preset", "tiny", "--out", str(out)]) == 0
    return out


def test_train_bc_then_ppo_then_table_vi(bc_run: Path, tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    capsys.readouterr()
    ppo_out = tmp_path / "ppo"
    assert main(["train", "ppo", "--preset", "tiny", "--bc-model", str(bc_run / "best.pt"), "--out", str(ppo_out)]) == 0
    assert "Meta Val. Acc." in capsys.readouterr().out and (ppo_out / "best.pt").is_file()
    args = ["evaluate", "offline", "--data", str(bc_run), "--json", "--model", str(bc_run / "best.pt")]
    assert main([*args, str(ppo_out / "best.pt")]) == 0
    table = json.loads(capsys.readouterr().out)["models"]
    assert set(table) == {str(bc_run / "best.pt"), str(ppo_out / "best.pt")}
    assert main([*args, "--model", str(ppo_out / "best.pt")]) == 0  # repeated: both (it kept the last one only)
    assert json.loads(capsys.readouterr().out)["models"] == table
    assert main([*args, str(bc_run / "best.pt")]) == 2 and "at most once" in capsys.readouterr().err
    card = json.loads((bc_run / "summary.json").read_text())
    assert main(["evaluate", "offline", "--data", str(bc_run), "--json", "--model", str(bc_run / "best.pt")]) == 0
    assert json.loads(capsys.readouterr().out)["models"]["learned"]["meta"] == card["meta"]


def test_evaluate_local_with_shipped_and_given_models(bc_run: Path, tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    out = tmp_path / "eval"
    args = ["evaluate", "local", "--suite", "static", "--runs", "1", "--out", str(out), "--json"]
    assert main([*args, "--controller", "dwa,bc,ppo"]) == 0
    summary = json.loads(capsys.readouterr().out)["controllers"]
    assert set(summary) == {"dwa", "bc", "ppo"} and summary["bc"]["runs"] == 1
    out2 = tmp_path / "eval2"
    args[7] = str(out2)
    assert main([*args, "--controller", "dwa,learned", "--model", str(bc_run / "best.pt")]) == 0
    rows = json.loads((out2 / "runs.json").read_text())
    assert {r["model"] for r in rows if r["controller"] == "learned"} == {str(bc_run / "best.pt")}


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--controller", "dwa,learned"], "needs --model"),
        (["--controller", "bc", "--model", "missing.pt"], "no such learned-DWA model file"),
        (["--controller", "bc,ppo", "--model", "README.md"], "exactly one of bc, ppo, learned"),
        (["--controller", "dwa,foo"], "unknown local planner 'foo'; available: dwa, teacher, bc, ppo, learned"),
    ],
)
def test_bad_learned_options_are_one_line(extra, needle):  # type: ignore[no-untyped-def]
    proc = subprocess.run(
        [sys.executable, "-m", "navlearn.cli.main", "evaluate", "local", "--suite", "static", "--runs", "1", *extra],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=Path(__file__).resolve().parents[2],
    )
    assert proc.returncode == 2 and needle in proc.stderr and "Traceback" not in proc.stderr


def test_corrupt_model_file_is_one_line(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"\x00garbage")
    assert (
        main(["evaluate", "local", "--suite", "static", "--runs", "1", "--controller", "learned", "--model", str(bad)])
        == 2
    )
    assert "cannot read the learned-DWA model" in capsys.readouterr().err


def test_export_onnx_local_defaults_to_the_shipped_ppo_and_drives_evaluate(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    from navlearn.control.learned.deploy import OnnxSelector
    from navlearn.control.learned.model import load_model
    from navlearn.control.learned.selector import shipped_model_path

    onnx = tmp_path / "ppo.onnx"
    assert main(["export", "onnx", "--kind", "local", "--out", str(onnx)]) == 0
    said = capsys.readouterr()
    assert f"--controller learned --model {onnx}" in said.out
    assert said.err == "exporting the shipped local model to ONNX (about 10 s)\n"  # before the silent export
    assert OnnxSelector(onnx).card == load_model(shipped_model_path("ppo"))[1]
    out = tmp_path / "eval"
    args = ["evaluate", "local", "--suite", "static", "--runs", "1", "--out", str(out), "--json"]
    assert main([*args, "--controller", "learned", "--model", str(onnx)]) == 0
    assert json.loads(capsys.readouterr().out)["controllers"]["learned"]["runs"] == 1
    bad = tmp_path / "bad.onnx"
    bad.write_bytes(b"\x00garbage")
    assert main([*args, "--controller", "learned", "--model", str(bad)]) == 2
    assert "not a navlearn learned-DWA ONNX model" in capsys.readouterr().err
    from navlearn.planning.neural.planner import shipped_model_path as shipped_global

    assert main(["export", "onnx", "--kind", "local", "--model", str(shipped_global()), "--out", str(bad)]) == 2
    assert "not a learned-DWA model file" in capsys.readouterr().err


def test_evaluate_offline_takes_the_registry_names_and_names_a_size_mismatch(bc_run: Path, capsys):  # type: ignore[no-untyped-def]
    args = ["evaluate", "offline", "--data", str(bc_run), "--json", "--controller"]
    assert main([*args, "bc,ppo_fast"]) == 0  # the names of `simulate` and `evaluate local`
    assert set(json.loads(capsys.readouterr().out)["models"]) == {"bc", "ppo_fast"}
    assert main([*args, "crowd_bc"]) == 2
    assert "unknown crowd_bc; shipped models: bc, ppo, bc_crowd" in capsys.readouterr().err
    assert main([*args, "bc_crowd"]) == 2  # 700 values against the data's 511: before, a torch traceback
    assert "reads 700 values per observation" in capsys.readouterr().err


def test_damaged_bc_data_and_checkpoints_are_named_plainly(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    from navlearn.errors import NavlearnError
    from navlearn.train import bc
    from navlearn.train.common import load_checkpoint

    (tmp_path / "data_val.npz").write_bytes(b"\x89not an archive" * 20)
    with pytest.raises(NavlearnError) as info:
        bc.load_data(tmp_path, "val")
    assert "not an .npz archive" in str(info.value) and "allow_pickle" not in str(info.value)
    (tmp_path / "last.pt").write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(NavlearnError) as info:
        load_checkpoint(tmp_path / "last.pt", {}, bc.CHECKPOINT_FORMAT)
    assert str(info.value).count("cannot read") == 1, str(info.value)


def test_train_ppo_with_missing_bc_data_fails_before_training(bc_run: Path, tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    out = tmp_path / "ppo"
    args = ["train", "ppo", "--preset", "tiny", "--bc-model", str(bc_run / "best.pt"), "--out", str(out)]
    assert main([*args, "--data", str(tmp_path / "nothere")]) == 2  # before, PPO trained fully, then failed
    assert "point --data at its run folder" in capsys.readouterr().err and not out.exists()


def test_train_bc_names_the_round_of_its_best_epoch(tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    config = tmp_path / "dagger.yaml"
    config.write_text("dagger_rounds: 1\nepochs: 1\n")
    out = tmp_path / "bc"
    assert main(["train", "bc", "--preset", "tiny", "--config", str(config), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    line = capsys.readouterr().out.splitlines()[-1]
    where = f"DAgger round {summary['best_round']}" if summary["best_round"] else "plain BC"
    assert line.endswith(f"(best: {where}, epoch {summary['best_epoch']})"), line
