from pathlib import Path

import pytest

from navlearn.atomic import atomic_path, write_text


def test_success_replaces_and_failure_keeps_the_old_file(tmp_path: Path):
    target = tmp_path / "sub" / "f.txt"
    write_text(target, "old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("interrupted")
    assert target.read_text() == "old"
    assert [p.name for p in target.parent.iterdir()] == ["f.txt"]  # no temporary left behind
    with atomic_path(target, suffix=".npz") as tmp:
        assert tmp.name.endswith(".npz")
        tmp.write_text("new")
    assert target.read_text() == "new"


def test_written_files_get_the_usual_permissions(tmp_path):  # type: ignore[no-untyped-def]
    import os

    mask = os.umask(0o022)
    try:
        path = write_text(tmp_path / "a.txt", "x")
    finally:
        os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o644


def test_a_folder_in_the_way_is_named_not_the_temporary_file(tmp_path: Path):
    with pytest.raises(IsADirectoryError) as info:
        write_text(tmp_path, "x")
    assert info.value.filename == str(tmp_path) and not list(tmp_path.iterdir())


def test_a_temporary_file_a_killed_writer_left_goes_at_the_next_write(tmp_path: Path):
    """SIGKILL during a checkpoint write left `.last.zip.c_5h2nqr.zip` beside it for good."""
    import os
    import time

    target = tmp_path / "last.zip"
    old, young = tmp_path / ".last.zip.c_5h2nqr.zip", tmp_path / ".last.zip.kq2.zip"
    other = tmp_path / ".best.zip.x1.zip"  # another target's
    for path in (old, young, other):
        path.write_bytes(b"partial")
    hours_ago = time.time() - 2 * 3600
    os.utime(old, (hours_ago, hours_ago))
    os.utime(other, (hours_ago, hours_ago))
    with atomic_path(target, suffix=".zip") as tmp:
        tmp.write_bytes(b"whole")
    assert target.read_bytes() == b"whole" and not old.exists()
    assert young.exists() and other.exists()  # maybe another process's write in progress; not this target's
