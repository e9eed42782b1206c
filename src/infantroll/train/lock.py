"""One writer per run folder: an OS-level file lock plus a note naming its holder.

The lock is ``RUN/.lock``, held with ``flock`` (the ``filelock`` package) by training,
resuming and experiment jobs for as long as they write into the folder. The operating
system drops it when its process ends, however it ends, so a run killed with ``kill -9``
never blocks a later resume. ``RUN/.lock.json`` (host, pid, start time) only serves the
error message of a second writer; it is rewritten by each new holder.

``flock`` is advisory and works between processes of one machine, and across machines
on NFSv4 and most cluster filesystems; on a filesystem without working locks, two
writers on different hosts are not kept apart.
"""

from __future__ import annotations

import json
import os
import socket
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path

from filelock import FileLock, Timeout

from infantroll.atomic import atomic_write_text
from infantroll.runfolder import HOLDER_FILE, LOCK_FILE

# Locks this process holds, by lock path: a job that trains and then evaluates takes the
# lock once; the nested `with run_lock(...)` of train/resume reuses it (a second flock
# on a new file descriptor would block on our own lock).
_HELD: dict[str, FileLock] = {}


class RunLocked(RuntimeError):
    """Another process is writing into the run folder."""


def lock_holder(run_dir: Path) -> str:
    """``host H, pid P, since T`` of the process that holds (or last held) the lock."""
    try:
        info = json.loads((Path(run_dir) / HOLDER_FILE).read_text())
        return f"host {info['host']}, pid {info['pid']}, since {info['started']}"
    except (OSError, ValueError, KeyError, TypeError):
        return "holder unknown (it is still starting)"


@contextmanager
def run_lock(run_dir: Path) -> Iterator[None]:
    """Hold ``run_dir``'s writer lock (creating the folder); re-entrant in one process.

    Raises
    ------
    RunLocked
        At once, without waiting, if another process holds it; the message names the
        holder.
    """
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    key = str((run_dir / LOCK_FILE).resolve())
    if key in _HELD:
        yield
        return
    lock = FileLock(key, timeout=0)
    try:
        lock.acquire()
    except Timeout:
        raise RunLocked(f"{run_dir} is in use by another writer ({lock_holder(run_dir)}); "
                        "wait for it to finish, or stop it, then try again") from None
    _HELD[key] = lock
    try:
        atomic_write_text(run_dir / HOLDER_FILE, json.dumps({
            "host": socket.gethostname(), "pid": os.getpid(),
            "started": datetime.now(UTC).isoformat(timespec="seconds")}))
        yield
    finally:
        del _HELD[key]
        (run_dir / HOLDER_FILE).unlink(missing_ok=True)
        lock.release()
