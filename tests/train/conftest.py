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


#: What turns a tensor into host data (or syncs with its device) when Python asks for it.
_HOST_METHODS = ("numpy", "cpu", "item", "tolist", "__array__", "__bool__", "__float__",
                 "__int__", "__index__")


class HostCopyGuard:
    """Makes a cohort trainer's rollouts and updates fail on any tensor-to-host conversion.

    ``watch(trainer)``: while the trainer's ``_collect`` or ``_update`` runs, every
    ``torch.Tensor`` method of :data:`_HOST_METHODS` raises, except inside the worlds'
    ``step``/``reset`` (the worlds' own business) and the trainer's three sanctioned host
    transfers, ``rollout.host_flags`` (the done flags), ``update.host`` (the KL early
    stop's values) and ``logs.host`` (an update's logged values, once per update), whose
    arguments are recorded in ``calls``.
    """

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        from infantroll.train.cohort import logs, rollout, update

        self.monkeypatch = monkeypatch
        self.watching = False
        self.allowed = 0
        self.calls: list[tuple[str, str, type, tuple[int, ...]]] = []  # (phase, fn, type, shape)
        self.phase = ""
        for name in _HOST_METHODS:
            method = getattr(torch.Tensor, name)
            monkeypatch.setattr(torch.Tensor, name, self._guarded(name, method))
        for module, name, label in ((update, "host", "host"),
                                    (rollout, "host_flags", "host_flags"),
                                    (logs, "host", "log_host")):
            monkeypatch.setattr(module, name, self._sanctioned(label, getattr(module, name)))

    def _guarded(self, name, method):
        guard = self

        def guarded(self, *args, **kwargs):
            if guard.watching and not guard.allowed:
                raise AssertionError(f"Tensor.{name} during the trainer's {guard.phase}")
            return method(self, *args, **kwargs)
        return guarded

    def _sanctioned(self, name, fn):
        def sanctioned(x):
            if self.watching:
                self.calls.append((self.phase, name, type(x), tuple(x.shape)))
            return self._allowing(fn, x)
        return sanctioned

    def _allowing(self, fn, *args, **kwargs):
        self.allowed += 1
        try:
            return fn(*args, **kwargs)
        finally:
            self.allowed -= 1

    def _phase(self, name, fn):
        def watched(*args, **kwargs):
            self.watching, self.phase = True, name
            try:
                return fn(*args, **kwargs)
            finally:
                self.watching = False
        return watched

    def watch(self, trainer) -> None:
        """Guard ``trainer``'s rollouts and updates (its worlds' calls stay unguarded)."""
        worlds = trainer.worlds
        for name in ("step", "reset"):
            method = getattr(worlds, name)
            self.monkeypatch.setattr(worlds, name,
                                     lambda *a, _m=method, **kw: self._allowing(_m, *a, **kw))
        for name in ("_collect", "_update"):
            self.monkeypatch.setattr(trainer, name, self._phase(name, getattr(trainer, name)))


@pytest.fixture
def host_copy_guard(monkeypatch):
    """A :class:`HostCopyGuard` (undone after the test)."""
    return HostCopyGuard(monkeypatch)
