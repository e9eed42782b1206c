"""The worlds protocol: every worlds class has what the cohort trainer uses.

mypy checks the classes against :class:`Worlds` statically (``infantroll.env.worlds``);
these tests check real instances and that the protocol module imports no Warp.
"""

import subprocess
import sys

import pytest

from infantroll.env.batched import BatchedRollEnv
from infantroll.env.cohort import CohortWorlds
from infantroll.env.config import RollConfig
from infantroll.env.worlds import Worlds


def test_cohort_worlds_are_worlds_and_a_batched_env_is_not():
    worlds = CohortWorlds([RollConfig(body_age=9.0), RollConfig(body_age=3.0)], 2, threads=1)
    try:
        assert isinstance(worlds, Worlds)
        assert not isinstance(BatchedRollEnv(2), Worlds)  # one model's worlds: no envs
        assert len(worlds.envs) == 2 and worlds.envs[0].num_envs == 2
    finally:
        worlds.close()


def test_warp_worlds_are_worlds():
    pytest.importorskip("mujoco_warp", reason='MuJoCo Warp not installed (pip install -e ".[gpu]")')
    from infantroll.env.warp import WarpWorlds

    worlds = WarpWorlds([RollConfig(body_age=9.0)], 1, device="cpu")
    assert isinstance(worlds, Worlds)


def test_the_protocol_and_the_warp_package_import_no_warp():
    """So that the trainer's annotation and ``check_ready`` cost nothing without the
    extra, and a missing extra is reported in one line rather than as an ImportError."""
    code = ("import sys, infantroll.env.worlds, infantroll.env.warp; "
            "print(sorted(m for m in ('warp', 'mujoco_warp') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]"
