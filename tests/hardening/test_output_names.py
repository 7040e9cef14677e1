"""Output names from data files stay inside the output folder the user named."""

from pathlib import Path

import pytest

from navlearn.cli.main import main
from navlearn.paths import MAX_NAME, output_file, safe_name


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
