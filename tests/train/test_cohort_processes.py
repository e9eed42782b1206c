"""A cohort's groups in processes of their own: the numbers of the same groups in threads,
exact resume after ``kill -9`` of a group's process or of the parent, no orphans."""

import io
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
import zipfile

import pandas as pd
import pytest
import torch
from typer.testing import CliRunner

from infantroll.cli import app
from infantroll.train import make_config, save_config
from infantroll.train.cohort import (
    CohortError,
    cohort_configs,
    member_dirs,
    resume_cohort,
    train_cohort,
)
from infantroll.train.lock import run_lock
from infantroll.train.run import checkpoints

pytestmark = pytest.mark.usefixtures("one_torch_thread")

TINY = {"ppo.n_steps": 32, "ppo.batch_size": 64, "ppo.n_epochs": 2, "env.max_steps": 40}
# 256 timesteps per rollout: a checkpoint at 512, the end at 1024.
FOUR = cohort_configs(make_config(9, preset="fast", steps=1024, checkpoint_every=512, seed=7)
                      .with_overrides(TINY), 4)

# `python SCRIPT train ...`: the CLI, whose group processes (spawned: they import this
# file again, as __mp_main__, and so are patched too) print their pid once they wrote
# their first checkpoint, then wait to be killed.
PAUSE_AT_CHECKPOINT = textwrap.dedent("""
    import os, time
    from infantroll.train.cohort import CohortTrainer

    original = CohortTrainer._checkpoint

    def checkpoint(self, steps):
        original(self, steps)
        print("checkpoint", os.getpid(), flush=True)
        time.sleep(120)

    CohortTrainer._checkpoint = checkpoint

    if __name__ == "__main__":
        from infantroll.cli import main

        main()
""")


def _weights(run):
    with zipfile.ZipFile(run / "model.zip") as archive:
        return torch.load(io.BytesIO(archive.read("policy.pth")), weights_only=True)


def _progress(run):
    return pd.read_csv(run / "progress.csv").drop(columns=["fps", "wall_s"])


def _same_members(ours, theirs):
    for a, b in zip(ours, theirs, strict=True):
        wa, wb = _weights(a), _weights(b)
        assert wa.keys() == wb.keys()
        assert all(torch.equal(wa[key], wb[key]) for key in wa), a
        pd.testing.assert_frame_equal(_progress(a), _progress(b))


@pytest.fixture(scope="module")
def in_processes(tmp_path_factory):
    """FOUR trained without interruption as two processes of two."""
    return train_cohort(FOUR, tmp_path_factory.mktemp("procs") / "cohort", progress=False,
                        processes=2)


def test_two_processes_of_two_equal_two_groups_in_one_process(in_processes, tmp_path):
    threads = train_cohort(FOUR, tmp_path / "threads", progress=False, groups=2)
    _same_members(in_processes, threads)
    for k, run in enumerate(in_processes):
        record = json.loads((run / "meta.json").read_text())["cohort"]
        assert record["processes"] == record["groups"] == 2
        assert (record["group"], record["index_in_group"]) == (k // 2, k % 2)
        assert record["seeds"] == [7, 8, 9, 10] and record["group_size"] == 2


def _start_paused(tmp_path, out):
    save_config(tmp_path / "config.toml", FOUR[0])
    script = tmp_path / "paused.py"
    script.write_text(PAUSE_AT_CHECKPOINT)
    proc = subprocess.Popen(
        [sys.executable, str(script), "train", "--config", str(tmp_path / "config.toml"),
         "--cohort", "4", "--processes", "2", "--out", str(out), "--no-progress"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    assert proc.stdout is not None
    pids = []
    try:
        for _ in range(2):
            word, pid = proc.stdout.readline().split()
            assert word == "checkpoint"
            pids.append(int(pid))
    except BaseException:
        proc.kill()
        proc.wait()
        raise
    return proc, pids


def _gone(pid):
    """Whether process ``pid`` has ended (a zombie has: its files and locks are closed)."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] in ("Z", "X")
    except FileNotFoundError:
        return True


def _check_checkpointed(dirs):
    assert all([s for s, _ in checkpoints(d)] == [512] for d in dirs)
    assert not any((d / "model.zip").exists() for d in dirs)


def test_a_killed_group_process_stops_the_cohort_in_one_line_and_resumes_exactly(
        in_processes, tmp_path):
    out = tmp_path / "killed"
    proc, pids = _start_paused(tmp_path, out)
    os.kill(pids[0], signal.SIGKILL)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2, err
    errors = [line for line in err.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and "Traceback" not in err, err
    assert "was killed (SIGKILL)" in errors[0] and "--resume" in errors[0]
    assert all(_gone(pid) for pid in pids)  # the other group was stopped, not orphaned
    dirs = member_dirs(out, FOUR)
    _check_checkpointed(dirs)
    result = CliRunner().invoke(app, ["train", "--cohort", "4", "--resume", str(out),
                                      "--no-progress"])
    assert result.exit_code == 0, result.output
    _same_members(dirs, in_processes)
    for d in dirs:
        meta = json.loads((d / "meta.json").read_text())
        assert meta["status"] == "finished" and meta["resumed_at"][0]["timesteps"] == 512
        assert meta["cohort"]["processes"] == 2


def test_the_group_processes_end_with_their_killed_parent_and_the_cohort_resumes_exactly(
        in_processes, tmp_path):
    out = tmp_path / "orphaned"
    proc, pids = _start_paused(tmp_path, out)
    proc.kill()
    proc.communicate()
    deadline = time.monotonic() + 30
    while not all(_gone(pid) for pid in pids):
        assert time.monotonic() < deadline, "a group process outlived its parent"
        time.sleep(0.2)
    dirs = member_dirs(out, FOUR)
    for d in dirs:
        with run_lock(d):  # free: nothing writes there any more
            pass
    _check_checkpointed(dirs)
    _same_members(resume_cohort(dirs, progress=False), in_processes)


def test_placement_options_are_checked(tmp_path, monkeypatch):
    with pytest.raises(CohortError, match="each process trains one group"):
        train_cohort(FOUR, tmp_path / "a", groups=4, processes=2)
    with pytest.raises(CohortError, match="processes=0"):
        train_cohort(FOUR, tmp_path / "b", processes=0)
    from infantroll.train.cohort import api
    from infantroll.train.cohort.api import _placement

    monkeypatch.setattr(api, "usable_core_ids", lambda: [0, 1])
    assert _placement(FOUR, None, None) == (2, 2)  # one process per usable core
    assert _placement(FOUR[:1], None, None) == (1, 1)  # at most K
    assert _placement(FOUR, 3, 1) == (3, 1)  # one process: its groups in threads
    warp = [c.with_overrides({"ppo.backend": "warp"}) for c in FOUR]
    assert _placement(warp, None, None) == (1, 1)  # one device: one process, one group
    with pytest.raises(CohortError, match="one group in one process"):
        _placement(warp, None, 2)
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()
    result = CliRunner().invoke(app, ["train", "--processes", "2", "--out",
                                      str(tmp_path / "d")])
    assert result.exit_code == 2 and "--processes applies to a new --cohort" in result.output


def test_a_failing_group_process_surfaces_its_error(tmp_path):
    dirs = member_dirs(tmp_path / "locked", FOUR)
    with run_lock(dirs[3]):  # another writer holds the last member's folder
        with pytest.raises(CohortError, match=r"seeds 9-10 failed: RunLocked: .* in use"):
            train_cohort(FOUR, tmp_path / "locked", progress=False, processes=2)
