import os
import signal
import socket
import subprocess
import sys
import textwrap

import pytest
from typer.testing import CliRunner

from infantroll.cli import app
from infantroll.train import make_config, resume, train
from infantroll.train.lock import RunLocked, run_lock
from infantroll.train.run import prepare_run

HOLD = textwrap.dedent("""
    import sys, time
    from infantroll.train.lock import run_lock
    with run_lock(sys.argv[1]):
        print("held", flush=True)
        time.sleep(60)
""")


@pytest.fixture
def holder(tmp_path):
    """A separate process that holds the lock of tmp_path/run, killed with SIGKILL after."""
    run = prepare_run(make_config(9, steps=1024, checkpoint_every=512), tmp_path / "run")
    proc = subprocess.Popen([sys.executable, "-c", HOLD, str(run)], stdout=subprocess.PIPE,
                            env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    assert proc.stdout.readline().strip() == b"held"
    yield run, proc
    proc.kill()
    proc.wait()


def test_a_second_writer_gets_one_line_naming_the_holder(holder):
    run, proc = holder
    with pytest.raises(RunLocked) as err:
        resume(run, progress=False)
    assert f"host {socket.gethostname()}, pid {proc.pid}, since " in str(err.value)
    with pytest.raises(RunLocked):
        train(make_config(9, steps=1024), run, overwrite=True, progress=False)
    assert (run / "config.toml").is_file()  # --overwrite did not delete the holder's run
    result = CliRunner().invoke(app, ["train", "--resume", str(run)])
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {run} is in use by another writer")


def test_a_lock_left_by_kill_9_does_not_block(holder):
    run, proc = holder
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert (run / ".lock.json").is_file()  # the killed holder's note is still there
    with run_lock(run), run_lock(run):  # free again, and re-entrant in one process
        pass
    assert not (run / ".lock.json").exists()
