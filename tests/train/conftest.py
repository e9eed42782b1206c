import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import torch


@pytest.fixture(scope="module")
def one_torch_thread():
    """What the trainer does (``ppo.torch_threads = 1``); on 2 shared cores it is much faster."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture(scope="session")
def kill_after_checkpoint():
    """``kill(script, config, out)``: run ``script`` (argv: ``config``, ``out``) in a child
    process and SIGKILL it as soon as it prints ``checkpoint``; fails if it never does."""
    return _kill_after_checkpoint


def _kill_after_checkpoint(script: str, config: Path, out: Path) -> None:
    proc = subprocess.Popen([sys.executable, "-c", script, str(config), str(out)],
                            stdout=subprocess.PIPE,
                            env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().strip() == b"checkpoint", "no checkpoint was written"
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
