"""A second driver on one experiment folder is refused in one line, exit 2, before it writes."""

import json
import os
import subprocess
import sys
import time

import tomli_w

from infantroll.experiments.runner import runner_lock

from .conftest import VALUES


def _spec(folder):
    path = folder / "chaos.toml"
    path.write_text(tomli_w.dumps(VALUES))
    return path


def test_a_second_driver_is_refused_in_one_line_before_it_writes(tmp_path):
    exp = tmp_path / "exp"
    holder = subprocess.Popen([sys.executable, "-c", (
        "import sys, time; from pathlib import Path\n"
        "from infantroll.experiments.runner import runner_lock\n"
        f"with runner_lock(Path({str(exp)!r})):\n"
        "    print('held', flush=True); time.sleep(60)")],
        stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        second = subprocess.run(
            [sys.executable, "-m", "infantroll", "experiment", "run", str(_spec(tmp_path)),
             "--out", str(exp), "--backend", "inline"],
            capture_output=True, text=True, check=False)
        assert second.returncode == 2
        assert second.stderr.strip().splitlines() == [second.stderr.strip()]
        assert f"another runner (pid {holder.pid} on " in second.stderr
        assert not (exp / "experiment.toml").exists()
    finally:
        holder.kill()  # kill -9: the OS drops the lock with its holder
        holder.wait()
    t0 = time.monotonic()
    with runner_lock(exp):
        assert json.loads((exp / ".runner.lock.json").read_text())["pid"] == os.getpid()
    assert time.monotonic() - t0 < 5
