"""Atomic file writes: write to a temporary sibling, fsync, then rename.

A reader never sees a half-written file, and a crash leaves either the old file or
the new one. The file gets the mode an ordinary ``open(path, "w")`` would give it
(0666 less the umask, e.g. 0644), not ``mkstemp``'s private 0600, so a lab group can
read runs, tables and reports on a shared filesystem.

A write that fails (a full disk, say) raises an ``OSError`` that names the file it was
writing, and leaves the old file, if any, in place.

Fault injection (tests/chaos and bench/chaos.py; docs/safety.md "Faults"): with
``INFANTROLL_FAULT=ACTION:PATTERN[:N]`` in the environment, the N-th write (default the
first) in a process to a path containing ``PATTERN``, and with ``enospc`` every later
one too, gets half its bytes into the temporary file and then:

- ``enospc``: raises ``OSError(ENOSPC)`` as a full disk would (the disk stays full
  while the variable is set);
- ``kill``: kills its own process with SIGKILL, mid-write.

With ``INFANTROLL_FAULT_ONCE=FILE`` too, a fault fires only in the process that first
creates ``FILE``: once, over every process of a study (a worker's retry lives).
"""

from __future__ import annotations

import errno
import os
import signal
import tempfile
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

_UMASK_LOCK = threading.Lock()
#: The environment variables of the fault injection (module docstring).
FAULT_ENV = "INFANTROLL_FAULT"
FAULT_ONCE_ENV = "INFANTROLL_FAULT_ONCE"
FAULT_ACTIONS: tuple[str, ...] = ("enospc", "kill")
_FAULT_LOCK = threading.Lock()
_FAULT_COUNTS: dict[str, int] = {}


def current_umask() -> int:
    """The process's umask (read without changing it where the OS allows)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    with _UMASK_LOCK:  # os.umask can only be read by setting it
        mask = os.umask(0o022)
        os.umask(mask)
    return mask


@dataclass(frozen=True)
class Fault:
    """A parsed ``INFANTROLL_FAULT``: what to do at the ``nth`` write matching ``pattern``."""

    action: str
    pattern: str
    nth: int


def parse_fault(text: str) -> Fault:
    """``ACTION:PATTERN[:N]`` as a :class:`Fault`.

    Raises
    ------
    ValueError
        One line naming the value and what is allowed.
    """
    action, _, pattern = text.partition(":")
    nth = "1"
    head, _, tail = pattern.rpartition(":")
    if head and tail.isdigit():
        pattern, nth = head, tail
    if action not in FAULT_ACTIONS or not pattern or int(nth) < 1:
        raise ValueError(f"{FAULT_ENV}={text!r} is not allowed; expected ACTION:PATTERN[:N] "
                         f"with ACTION one of {list(FAULT_ACTIONS)} and N >= 1")
    return Fault(action, pattern, int(nth))


def _fault_for(path: Path) -> Fault | None:
    """The fault this write is to suffer, if ``INFANTROLL_FAULT`` asks for one."""
    text = os.environ.get(FAULT_ENV)
    if not text:
        return None
    fault = parse_fault(text)
    if fault.pattern not in path.as_posix():
        return None
    with _FAULT_LOCK:
        count = _FAULT_COUNTS[text] = _FAULT_COUNTS.get(text, 0) + 1
    due = count == fault.nth or (fault.action == "enospc" and count > fault.nth)
    if not due:
        return None
    once = os.environ.get(FAULT_ONCE_ENV)
    if once:
        try:  # O_EXCL: of every process racing here, one creates the file and fires
            os.close(os.open(once, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644))
        except FileExistsError:
            return None
    return fault


def _write(fh: BinaryIO, payload: bytes, path: Path) -> None:
    """Write ``payload``, or fail half-way as the fault injection says."""
    fault = _fault_for(path)
    if fault is not None:
        fh.write(payload[: len(payload) // 2])
        fh.flush()
        if fault.action == "kill":
            os.kill(os.getpid(), signal.SIGKILL)
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    fh.write(payload)


def atomic_write_bytes(path: Path, payload: bytes) -> None:
    """Replace ``path`` with ``payload`` atomically (same-directory temp file + rename).

    Raises
    ------
    OSError
        If the write fails (e.g. ENOSPC), naming ``path``; ``path`` is left as it was.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~current_umask())
        with os.fdopen(fd, "wb") as fh:
            _write(fh, payload, path)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as err:
        Path(tmp).unlink(missing_ok=True)
        if err.filename is None and err.errno is not None:
            # A full disk says only "No space left on device"; say which file it was.
            raise OSError(err.errno, err.strerror, str(path)) from err
        raise
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: Path, text: str) -> None:
    """Replace ``path`` with UTF-8 ``text`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))
