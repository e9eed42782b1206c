"""Facts about the machine this process runs on, and how a worker process uses it.

Shared by every layer that starts processes of its own (the experiment runner's local
workers, a cohort's group processes): which cores are usable, pinning a process to one,
capping the native thread pools, and ending a worker whose parent is gone.
"""

from __future__ import annotations

import os
import threading
import time

#: Environment variables of the native thread pools (OpenMP, MKL, OpenBLAS).
NATIVE_THREAD_VARS = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")
#: Exit status of a worker that stopped because its parent ended.
ORPHAN_EXIT = 70


def usable_core_ids() -> list[int]:
    """The cores this process may run on (its CPU affinity, e.g. under taskset), sorted."""
    try:
        return sorted(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return list(range(os.cpu_count() or 1))


def usable_cores() -> int:
    """How many cores this process may run on (:func:`usable_core_ids`)."""
    return len(usable_core_ids())


def pin_to_core(core: int) -> None:
    """Run this process on ``core`` only (where the OS lets a process choose)."""
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {core})


def limit_native_threads(threads: int) -> None:
    """Cap the native thread pools that start after this (unless the user set them)."""
    for var in NATIVE_THREAD_VARS:
        os.environ.setdefault(var, str(threads))


def exit_with_parent(parent: int, period_s: float = 1.0) -> None:
    """End this process (status :data:`ORPHAN_EXIT`) soon after process ``parent`` ends.

    A daemon thread polls the parent's id: a worker whose parent was killed stops instead
    of writing on into run folders that the next run will resume from their checkpoints.
    """
    threading.Thread(target=_watch_parent, args=(parent, period_s), daemon=True,
                     name="exit-with-parent").start()


def _watch_parent(parent: int, period_s: float) -> None:
    while os.getppid() == parent:
        time.sleep(period_s)
    os._exit(ORPHAN_EXIT)
