"""MuJoCo and MuJoCo Warp held to the same minor version: the installed pair, the check the
Warp backend runs at start, and the pins of pyproject's ``gpu`` extra."""

import importlib.metadata
import re
import tomllib
from pathlib import Path

import pytest

from infantroll.env.warp import ready as warp_env

PYPROJECT = Path(__file__).resolve().parents[2] / "pyproject.toml"


def test_the_installed_mujoco_and_mujoco_warp_share_major_and_minor_version():
    """Fails where an install drifted apart (MuJoCo Warp 4.1 beside MuJoCo 4.2 fails at
    model load); skipped without the gpu extra."""
    mujoco_version, warp_version = warp_env.installed_versions()
    if warp_version is None:
        pytest.skip('MuJoCo Warp not installed (pip install -e ".[gpu]")')
    assert mujoco_version.split(".")[:2] == warp_version.split(".")[:2], (
        f"mujoco {mujoco_version} with mujoco-warp {warp_version}")
    assert warp_env.version_mismatch(mujoco_version, warp_version) is None
    # the bindings this process imports are the mujoco-core that MuJoCo Warp depends on
    assert importlib.metadata.version("mujoco-core") == mujoco_version


@pytest.mark.parametrize("mujoco_version, warp_version, fits", [
    ("4.2.0", "4.2.0", True), ("4.2.3", "4.2.0", True), ("4.2.0", None, True),
    ("4.2.0", "4.1.0", False), ("4.1.0", "4.2.0", False), ("5.2.0", "4.2.0", False),
    ("4.10.0", "4.1.0", False), ("4.2.0rc1", "4.2.0", True),
])
def test_version_mismatch_compares_major_and_minor(mujoco_version, warp_version, fits):
    why = warp_env.version_mismatch(mujoco_version, warp_version)
    assert (why is None) == fits
    if not fits:
        assert f"MuJoCo Warp {warp_version} does not fit MuJoCo {mujoco_version}" in why
        assert 'pip install -e ".[gpu]"' in why and "\n" not in why


def test_a_drifted_pair_is_refused_in_one_line_before_any_model_is_built(monkeypatch):
    monkeypatch.setattr(warp_env, "installed_versions", lambda: ("4.2.0", "4.1.0"))
    monkeypatch.setattr(warp_env, "warp_available", lambda: True)
    with pytest.raises(warp_env.WarpUnavailable, match=r"MuJoCo Warp 4\.1\.0 does not fit "
                       r"MuJoCo 4\.2\.0.*pip install") as err:
        warp_env.check_ready("cpu")
    assert "\n" not in str(err.value) and isinstance(err.value, ValueError)


def _extra(name: str) -> dict[str, str]:
    """{distribution: specifier} of one optional-dependency group of pyproject.toml."""
    project = tomllib.loads(PYPROJECT.read_text())["project"]
    found = {}
    for requirement in project["optional-dependencies"][name]:
        match = re.fullmatch(r"([A-Za-z0-9_.-]+)\s*(.*)", requirement)
        assert match, requirement
        found[match[1].lower()] = match[2].replace(" ", "")
    return found


def test_the_gpu_extra_holds_mujoco_and_mujoco_warp_to_one_minor_version():
    """So that a fresh install resolves a pair that fits, today and after the next
    release of either (an unpinned mujoco would move on without mujoco-warp)."""
    gpu = _extra("gpu")
    assert {"mujoco", "mujoco-warp", "warp-lang"} <= set(gpu)
    mujoco_pin = re.fullmatch(r"==(\d+)\.(\d+)\.\*", gpu["mujoco"])
    warp_pin = re.fullmatch(r"==(\d+)\.(\d+)\.\*", gpu["mujoco-warp"])
    assert mujoco_pin and warp_pin, gpu
    assert mujoco_pin.groups() == warp_pin.groups()
    assert gpu["warp-lang"].startswith("==")
    default = tomllib.loads(PYPROJECT.read_text())["project"]["dependencies"]
    assert "mujoco>=4.1,<5" in default  # the default install stays current
