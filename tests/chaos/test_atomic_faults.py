"""The fault injection of infantroll.atomic: a full disk or a kill mid-write leaves the old file."""

import errno
import subprocess
import sys

import pytest

from infantroll.atomic import FAULT_ENV, FAULT_ONCE_ENV, atomic_write_text, parse_fault


def test_a_full_disk_leaves_the_old_file_and_names_the_new_one(tmp_path, monkeypatch):
    target = tmp_path / "meta.json"
    atomic_write_text(target, "old")
    monkeypatch.setenv(FAULT_ENV, "enospc:meta.json:2")
    atomic_write_text(target, "first")  # the 1st matching write goes through
    for _ in range(2):  # from the 2nd on the disk stays full
        with pytest.raises(OSError) as info:
            atomic_write_text(target, "second")
        assert info.value.errno == errno.ENOSPC and info.value.filename == str(target)
    atomic_write_text(tmp_path / "other.txt", "x")  # another path is not affected
    assert target.read_text() == "first"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["meta.json", "other.txt"]


def test_a_fault_with_a_once_file_fires_once(tmp_path, monkeypatch):
    monkeypatch.setenv(FAULT_ENV, "enospc:a.txt")
    monkeypatch.setenv(FAULT_ONCE_ENV, str(tmp_path / "fired"))
    with pytest.raises(OSError):
        atomic_write_text(tmp_path / "a.txt", "1")
    atomic_write_text(tmp_path / "a.txt", "2")
    assert (tmp_path / "a.txt").read_text() == "2" and (tmp_path / "fired").is_file()


def test_a_kill_mid_write_leaves_the_old_file_whole(tmp_path):
    target = tmp_path / "step.zip"
    atomic_write_text(target, "old")
    code = f"from infantroll.atomic import atomic_write_text as w; w({str(target)!r}, 'new' * 99)"
    proc = subprocess.run([sys.executable, "-c", code], env={
        **__import__("os").environ, FAULT_ENV: "kill:step.zip"}, check=False)
    assert proc.returncode == -9
    assert target.read_text() == "old"
    # The half-written temporary file stays, under a name no reader takes for the file.
    left = [p.name for p in tmp_path.iterdir() if p != target]
    assert len(left) == 1 and left[0].startswith(".step.zip.") and left[0].endswith(".tmp")


@pytest.mark.parametrize("bad", ["boom:x", "kill:", "kill:x:0", "enospc"])
def test_a_bad_fault_is_one_line_naming_it(bad):
    with pytest.raises(ValueError, match=f"INFANTROLL_FAULT={bad!r} is not allowed"):
        parse_fault(bad)
