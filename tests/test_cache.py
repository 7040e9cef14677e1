"""`navlearn.cache.numba_cache_fallback`: numba gets a cache folder where it would find none."""

import os
from pathlib import Path

import pytest

from navlearn import cache


@pytest.fixture
def read_only_install(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A package folder that cannot be written (it does not exist: root may write anywhere);
    NUMBA_CACHE_DIR and NAVLEARN_CACHE_DIR unset."""
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.delenv("NAVLEARN_CACHE_DIR", raising=False)
    return tmp_path / "site-packages" / "navlearn"


def test_no_writable_cache_anywhere_gets_navlearns(read_only_install, tmp_path: Path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    (tmp_path / "file").write_text("")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "file" / "cache"))  # under a file: cannot be made
    cache.numba_cache_fallback(read_only_install)
    folder = Path(os.environ["NUMBA_CACHE_DIR"])
    assert folder.is_dir() and os.access(folder, os.W_OK)


def test_a_writable_user_cache_is_left_to_numba(read_only_install, tmp_path: Path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    cache.numba_cache_fallback(read_only_install)
    assert "NUMBA_CACHE_DIR" not in os.environ


def test_the_users_setting_is_kept(read_only_install, tmp_path: Path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.setenv("NUMBA_CACHE_DIR", "/mine")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "nowhere" / "x"))
    cache.numba_cache_fallback(read_only_install)
    assert os.environ["NUMBA_CACHE_DIR"] == "/mine"
