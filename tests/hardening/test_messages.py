"""Messages: quiet exports that refuse an existing output before exporting, PIL images read as
the shades they show without warnings, far-away inputs without RuntimeWarnings."""

import warnings
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from navlearn.cli.main import main
from navlearn.maps import load_map
from tests.map_yaml import map_yaml

EXPORTS = {"global": ["export", "onnx"], "local": ["export", "onnx", "--kind", "local"]}


@pytest.mark.parametrize("kind", ["global", "local"])
def test_export_onnx_is_quiet(kind: str, tmp_path: Path, capfd):  # type: ignore[no-untyped-def]
    out = tmp_path / "m.onnx"
    assert main([*EXPORTS[kind], "--out", str(out)]) == 0
    captured = capfd.readouterr()
    assert captured.err == f"exporting the shipped {kind} model to ONNX (about 10 s)\n"  # none of the exporter's
    assert captured.out.count("\n") == 1 and captured.out.startswith(f"wrote {out} ")


@pytest.mark.parametrize("kind", ["global", "local"])
@pytest.mark.parametrize(
    ("existing", "message"),
    [
        ("file", "m.onnx already exists; remove it or choose another output path"),
        ("folder", "m.onnx is a folder; name the output file"),
    ],
)
def test_export_onto_an_existing_output_fails_first_naming_it(
    kind: str, existing: str, message: str, tmp_path: Path, capfd, monkeypatch
):  # type: ignore[no-untyped-def]
    import torch

    def no_export(*args, **kwargs):  # type: ignore[no-untyped-def]
        raise AssertionError("the export ran")

    monkeypatch.setattr(torch.onnx, "export", no_export)
    out = tmp_path / "m.onnx"
    if existing == "file":
        out.write_bytes(b"keep me")
    else:
        out.mkdir()
    assert main([*EXPORTS[kind], "--out", str(out)]) == 2
    err = capfd.readouterr().err
    assert err == f"navlearn: error: {tmp_path / message}\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.onnx"]  # no temporary file left
    assert out.is_dir() if existing == "folder" else out.read_bytes() == b"keep me"


def _palette_map(tmp_path: Path, transparency: bool) -> Path:
    img = Image.new("P", (4, 3))
    img.putpalette([255, 255, 255, 0, 0, 0] + [128, 128, 128] * 254)  # index 0 white, 1 black
    img.putdata([0, 1, 0, 1] * 3)
    if transparency:
        img.info["transparency"] = bytes([255, 255] + [0] * 254)
    img.save(tmp_path / "m.png", transparency=img.info.get("transparency"))
    (tmp_path / "m.yaml").write_text(map_yaml("m.png", 1))
    return tmp_path / "m.yaml"


@pytest.mark.parametrize("transparency", [False, True])
def test_palette_images_read_as_their_shades_without_warnings(transparency: bool, tmp_path: Path):
    path = _palette_map(tmp_path, transparency)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        grid = load_map(path)
    assert (grid.data == np.array([[0, 100, 0, 100]] * 3)).all()  # white free, black occupied


def test_a_one_bit_image_reads_as_black_and_white(tmp_path: Path):
    Image.fromarray(np.array([[True, False]] * 2)).convert("1").save(tmp_path / "m.png")
    (tmp_path / "m.yaml").write_text(map_yaml("m.png", 1))
    assert (load_map(tmp_path / "m.yaml").data == np.array([[0, 100]] * 2)).all()


@pytest.mark.parametrize(
    ("start", "message"),
    [("[1e308, 8.9, 0.0]", "the start (1e+308, 8.9) is off the map"), ("[-1e308, 1e308, 0]", "is off the map")],
)
def test_far_scenario_starts_are_off_the_map_without_warnings(start: str, message: str, tmp_path: Path, capsys):  # type: ignore[no-untyped-def]
    path = tmp_path / "s.yaml"
    path.write_text(f"map: office_open\nstart: {start}\ngoal: [6.2, 8.9]\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert main(["simulate", "--scenario", str(path)]) == 2
    assert message in capsys.readouterr().err
