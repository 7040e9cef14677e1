"""The helpers of `navlearn.errors` that shape messages."""

from pathlib import Path

import pytest

from navlearn.errors import ConfigError, InputError, NavlearnError, first_line, naming_file, require_file


def test_naming_file_puts_the_path_in_front_once() -> None:
    with pytest.raises(ConfigError, match=r"^f\.yaml: bad$"), naming_file("f.yaml"):
        raise ConfigError("bad")
    with pytest.raises(ConfigError, match=r"^f\.yaml: bad$"), naming_file("f.yaml"):
        raise ConfigError("f.yaml: bad")  # already named: as it is


def test_naming_file_keeps_an_error_it_cannot_rebuild() -> None:
    class TwoParts(NavlearnError):
        def __init__(self, a: int, b: int) -> None:
            super().__init__(f"{a}-{b}")

    with pytest.raises(TwoParts, match="^1-2$"), naming_file("f.yaml"):
        raise TwoParts(1, 2)


def test_require_file_names_a_folder_a_missing_file_and_an_unreadable_name(tmp_path: Path) -> None:
    (tmp_path / "m.yaml").write_text("")
    require_file(tmp_path / "m.yaml", "map", InputError)
    with pytest.raises(InputError, match=f"^{tmp_path} is a folder, not a map file$"):
        require_file(tmp_path, "map", InputError)
    with pytest.raises(InputError, match="^map file not found: "):
        require_file(tmp_path / "none.yaml", "map", InputError)
    (tmp_path / "best.pt").write_bytes(b"")  # a training run's folder
    with pytest.raises(InputError, match=r"is a folder, not a model file \(its model file: .*best.pt\)$"):
        require_file(tmp_path, "model", InputError)
    with pytest.raises(InputError, match=r"^cannot look for the map file \S+x \(File name too long\)$"):
        require_file(tmp_path / ("x" * 300), "map", InputError)


def test_first_line_is_the_message_s_first_non_blank_line_or_the_type() -> None:
    assert first_line(ValueError("\n  bad value at 3  \nTraceback...")) == "bad value at 3"
    assert first_line(KeyError()) == "KeyError"
    assert first_line(RuntimeError("  \n")) == "RuntimeError"
