import os
import stat

import pytest

from infantroll.atomic import atomic_write_bytes, atomic_write_text, current_umask


def _mode(path):
    return stat.S_IMODE(path.stat().st_mode)


@pytest.mark.parametrize("umask", [0o022, 0o002, 0o077])
def test_atomic_files_get_the_mode_the_umask_gives(tmp_path, umask):
    old = os.umask(umask)
    try:
        atomic_write_text(tmp_path / "a.toml", "x = 1\n")
        atomic_write_bytes(tmp_path / "b.zip", b"\0")
        with open(tmp_path / "plain.txt", "w") as fh:  # what an ordinary writer gets
            fh.write("x")
        assert current_umask() == umask
    finally:
        os.umask(old)
    assert _mode(tmp_path / "a.toml") == 0o666 & ~umask
    assert _mode(tmp_path / "b.zip") == _mode(tmp_path / "plain.txt")


def test_a_replaced_file_gets_the_new_content_and_no_temp_file_remains(tmp_path):
    atomic_write_text(tmp_path / "a.txt", "old")
    atomic_write_text(tmp_path / "a.txt", "new")
    assert (tmp_path / "a.txt").read_text() == "new"
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]
