"""Output names from data files stay inside the output folder the user named."""

from pathlib import Path

import pytest

from navlearn.cli.main import main
from navlearn.errors import InputError
from navlearn.paths import MAX_NAME, RUN_MARKER, claim_folder, output_file, safe_name


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("static", "static"),
        ("office_open_7", "office_open_7"),
        ("../../x", "_x"),
        ("/etc/passwd", "_etc_passwd"),
        ("..", "_"),
        (".", "_"),
        ("", "_"),
        (".hidden", "hidden"),
        ("a/b\\c", "a_b_c"),
        ("C:\\Windows", "C_Windows"),
        ("name with spaces", "name_with_spaces"),
        ("nul\x00byte", "nul_byte"),
        ("ünïcode", "_n_code"),
        ("v1.2=a+b-c", "v1.2=a+b-c"),
        ("x" * 300, "x" * MAX_NAME),
    ],
)
def test_safe_name(text: str, expected: str, tmp_path: Path):
    assert safe_name(text) == expected
    path = output_file(tmp_path, text, ".png")
    assert path.parent == tmp_path and path.resolve().parent == tmp_path.resolve() and path.name == expected + ".png"


@pytest.mark.parametrize("name", ["../../escaped", "/tmp/absolute_escape"])
def test_a_scenario_name_cannot_move_the_plot_out_of_its_folder(name: str, tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    scenario = work / "s.yaml"
    scenario.write_text(f"name: {name}\nmap: office_open\nstart: [5.6, 8.9, 0.0]\ngoal: [6.2, 8.9]\ntime_limit: 20\n")
    plot = work / "plot"
    assert main(["simulate", "--scenario", str(scenario), "--plot", str(plot)]) == 0
    expected = plot / f"{safe_name(name)}_dwa_0.png"
    assert (
        sorted(p.name for p in plot.iterdir()) == [expected.name] and f"figure: {expected}" in capsys.readouterr().out
    )
    assert sorted(p.name for p in work.iterdir()) == ["plot", "s.yaml"] and [p.name for p in tmp_path.iterdir()] == [
        "a"
    ]
    assert not Path("/tmp/absolute_escape_dwa_0.png").exists()


def test_a_folder_holding_another_commands_run_is_refused(tmp_path: Path) -> None:
    """By its marker, or, for a folder made before markers, by its files; a folder of the same
    command (a resume) and a new or unrelated one are taken and marked."""
    bc = tmp_path / "bc"
    claim_folder(bc, "train bc")
    assert (bc / RUN_MARKER).read_text() == "train bc\n"
    claim_folder(bc, "train bc")  # a resume
    with pytest.raises(InputError, match=r"bc holds a `navlearn train bc` run, whose files `navlearn train ppo` would"):
        claim_folder(bc, "train ppo")
    old = tmp_path / "old_dataset"
    old.mkdir()
    (old / "meta.json").write_text("{}")
    with pytest.raises(InputError, match="holds a `navlearn data global` run"):
        claim_folder(old, "train global")
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("a user's own file")
    assert claim_folder(mine, "evaluate local") == mine and (mine / RUN_MARKER).is_file()


def test_ppo_fine_tuning_into_its_bc_models_folder_keeps_the_bc_model(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    """`train ppo --bc-model x/best.pt --out x` replaced the BC model it had just read."""
    import shutil

    from navlearn.control.learned.selector import shipped_model_path

    folder = tmp_path / "x"
    folder.mkdir()
    shutil.copy(shipped_model_path("bc"), folder / "best.pt")
    (folder / "data_train.npz").write_bytes(b"")  # a BC run's episodes, as `train bc` leaves them
    before = (folder / "best.pt").read_bytes()
    args = ["train", "ppo", "--preset", "tiny", "--bc-model", str(folder / "best.pt"), "--out", str(folder)]
    assert main([*args, "--timesteps", "128"]) == 2
    assert "holds a `navlearn train bc` run" in capsys.readouterr().err
    assert (folder / "best.pt").read_bytes() == before


def test_a_folder_of_another_suite_or_a_reproduce_run_is_refused(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    """`evaluate local --suite obstacle --out F` on F of the static suite replaced its tables and
    mixed both suites' runs; reproduce neither marked nor checked its folder, and a reproduce
    folder read as a demo's (a fresh-user audit's findings). A refused --batch 0 left a marked
    empty folder."""
    static = tmp_path / "static"
    assert main(["evaluate", "local", "--suite", "static", "--runs", "1", "--out", str(static)]) == 0
    capsys.readouterr()
    table = (static / "table.md").read_text()
    assert main(["evaluate", "local", "--suite", "obstacle", "--runs", "1", "--out", str(static)]) == 2
    assert "holds runs of the static suite" in capsys.readouterr().err and (static / "table.md").read_text() == table
    assert main(["evaluate", "local", "--suite", "static", "--runs", "1", "--out", str(static)]) == 0  # a resume
    assert main(["reproduce", "--preset", "tiny", "--out", str(static)]) == 2
    assert "holds a `navlearn evaluate local` run, whose files `navlearn reproduce`" in capsys.readouterr().err
    old_reproduce = tmp_path / "r"  # a reproduce folder made before the marker: its stages and report
    (old_reproduce / "global_data").mkdir(parents=True)
    (old_reproduce / "report.html").write_text("<html></html>")
    assert main(["demo", "--out", str(old_reproduce)]) == 2
    assert "holds a `navlearn reproduce` run" in capsys.readouterr().err
    batch = tmp_path / "batch"
    assert main(["evaluate", "local", "--suite", "static", "--runs", "1", "--batch", "0", "--out", str(batch)]) == 2
    assert "--batch must be >= 1, got 0" in capsys.readouterr().err and not batch.exists()


def test_a_ctrl_c_another_library_wrapped_is_an_interruption(monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    """Ctrl-C during `export onnx` cut torch's lazy import short, and torch's exporter raised its
    own error around it: a traceback and exit 1."""
    import navlearn.cli.plan as plan

    def wrapped(args: object) -> int:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise RuntimeError("TorchExportError: module 'torch._dynamo' has no attribute 'exc'") from exc

    monkeypatch.setattr(plan, "run", wrapped)
    assert main(["plan", "--map", "office_open", "--start", "5.6,8.9", "--goal", "3.3,6.7"]) == 130
    assert capsys.readouterr().err == "navlearn: interrupted (plan)\n"
    monkeypatch.setattr(plan, "run", lambda args: 1 / 0)  # others stay errors
    with pytest.raises(ZeroDivisionError):
        main(["plan", "--map", "office_open", "--start", "5.6,8.9", "--goal", "3.3,6.7"])


def test_a_bad_field_in_a_users_config_file_names_the_file(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    """`data global --config bogus.yaml` said only "DatasetConfig: unknown field(s)"."""
    bogus = tmp_path / "bogus.yaml"
    bogus.write_text("bogus_key: 1\n")
    assert main(["data", "global", "--preset", "tiny", "--config", str(bogus), "--out", str(tmp_path / "d")]) == 2
    assert f"navlearn: error: {bogus}: DatasetConfig: unknown field(s) ['bogus_key']" in capsys.readouterr().err


def test_train_ppo_refuses_workers_it_would_not_take(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    """With the local executor the environments run in this process: --workers 2 was ignored."""
    args = ["train", "ppo", "--preset", "tiny", "--bc-model", "x.pt", "--out", str(tmp_path / "p"), "--workers", "2"]
    assert main(args) == 2
    assert "--workers goes with --executor ray" in capsys.readouterr().err and not (tmp_path / "p").exists()
