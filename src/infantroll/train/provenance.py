"""What a run folder records about itself: versions, git commit, meta.json, hashes, status.

``meta.json`` holds the versions, git commit, host, times, seed, preset version, status
and the sha256 of every checkpoint and model this code saved into the folder. SB3's
loader unpickles (runs) code stored in an archive, so resuming first checks a file
against its recorded hash (:func:`check_trusted`).
"""

from __future__ import annotations

import hashlib
import io
import json
import platform
import socket
import subprocess
import zipfile
from dataclasses import dataclass
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path
from typing import Any

from infantroll.atomic import atomic_write_bytes, atomic_write_text
from infantroll.runfolder import CHECKPOINT_DIR, CHECKPOINT_PREFIX, META_FILE, MODEL_FILE, RunError

__all__ = ["KEEP_CHECKPOINTS", "RunStatus", "check_trusted", "checkpoints", "git_commit",
           "model_bytes", "new_meta", "now", "prune_checkpoints", "read_meta", "readable",
           "record_hash", "run_status", "save_model_atomic", "sha256_file", "versions",
           "write_meta"]

#: Checkpoints kept in ``checkpoints/`` (older ones are pruned after each save).
KEEP_CHECKPOINTS = 3
#: Packages whose versions every run records.
RECORDED_PACKAGES: tuple[str, ...] = ("infantroll", "mujoco", "gymnasium", "stable-baselines3",
                                      "torch", "numpy")


@dataclass(frozen=True)
class RunStatus:
    """What a run folder holds."""

    path: Path
    finished: bool
    timesteps: int


# -- provenance ------------------------------------------------------------------------
def versions() -> dict[str, str]:
    """Python's and :data:`RECORDED_PACKAGES`' versions (``not installed`` if absent)."""
    out = {"python": platform.python_version()}
    for pkg in RECORDED_PACKAGES:
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def git_commit() -> str | None:
    """The commit of the checkout this package runs from, or None outside git."""
    try:
        result = subprocess.run(["git", "rev-parse", "HEAD"], cwd=Path(__file__).parent,
                                capture_output=True, text=True, timeout=5, check=False)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return result.stdout.strip() or None if result.returncode == 0 else None


def now() -> str:
    """The UTC time in ISO format, to the second."""
    return datetime.now(UTC).isoformat(timespec="seconds")


def new_meta(seed: int, total_timesteps: int, preset_version: int) -> dict[str, Any]:
    """``meta.json`` of a run folder just created (status ``created``).

    ``preset_version``: the version of the preset its PPO settings start from
    (:data:`infantroll.train.config.PRESET_VERSIONS`).
    """
    return {"status": "created", "seed": seed, "created": now(),
            "host": socket.gethostname(), "versions": versions(),
            "git_commit": git_commit(), "timesteps": 0,
            "total_timesteps": total_timesteps, "preset_version": preset_version,
            "sha256": {}}


def read_meta(run_dir: Path) -> dict[str, Any]:
    """``meta.json`` of a run, or an empty dict if it has none yet."""
    path = run_dir / META_FILE
    return json.loads(path.read_text()) if path.is_file() else {}


def write_meta(run_dir: Path, meta: dict[str, Any]) -> None:
    """Write ``meta.json`` atomically."""
    atomic_write_text(run_dir / META_FILE, json.dumps(meta, indent=2, sort_keys=True))


# -- checkpoints and status ------------------------------------------------------------
def checkpoints(run_dir: Path) -> list[tuple[int, Path]]:
    """(timesteps, path) of every checkpoint, oldest first."""
    folder = run_dir / CHECKPOINT_DIR
    found = []
    for path in folder.glob(f"{CHECKPOINT_PREFIX}*.zip") if folder.is_dir() else []:
        try:
            found.append((int(path.stem.removeprefix(CHECKPOINT_PREFIX)), path))
        except ValueError:
            continue
    return sorted(found)


def readable(path: Path) -> bool:
    """Whether ``path`` is an intact SB3 archive holding ``policy.pth``."""
    try:
        with zipfile.ZipFile(path) as archive:
            return archive.testzip() is None and "policy.pth" in archive.namelist()
    except (zipfile.BadZipFile, OSError):
        return False


def prune_checkpoints(run_dir: Path) -> None:
    """Delete all but the newest :data:`KEEP_CHECKPOINTS` checkpoints with their state."""
    from infantroll.train.state import state_paths

    for _, old in checkpoints(run_dir)[:-KEEP_CHECKPOINTS]:
        old.unlink(missing_ok=True)  # the zip first: it is what makes a checkpoint visible
        for extra in state_paths(old.with_suffix("")):
            extra.unlink(missing_ok=True)


def run_status(run_dir: Path) -> RunStatus:
    """Whether ``run_dir`` is finished and how far it got."""
    meta = read_meta(run_dir)
    done = checkpoints(run_dir)
    return RunStatus(run_dir, bool(meta.get("status") == "finished"
                                   and (run_dir / MODEL_FILE).is_file()),
                     int(meta.get("timesteps", done[-1][0] if done else 0)))


# -- hashes and trust ------------------------------------------------------------------
def model_bytes(model: Any) -> bytes:
    """What ``model.save`` writes, in memory."""
    buffer = io.BytesIO()
    model.save(buffer)
    return buffer.getvalue()


def save_model_atomic(model: Any, path: Path) -> None:
    """``model.save`` into memory, then an atomic write of the bytes."""
    atomic_write_bytes(path, model_bytes(model))


def sha256_file(path: Path) -> str:
    """Hex sha256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def record_hash(run_dir: Path, meta: dict[str, Any], path: Path, payload: bytes) -> None:
    """Record ``payload``'s sha256 for ``path`` in ``meta.json`` (and drop pruned ones)."""
    hashes = meta.setdefault("sha256", {})
    present = {p.relative_to(run_dir).as_posix() for _, p in checkpoints(run_dir)}
    for key in [k for k in hashes if k.startswith(f"{CHECKPOINT_DIR}/") and k not in present]:
        del hashes[key]  # pruned checkpoints
    hashes[path.relative_to(run_dir).as_posix()] = hashlib.sha256(payload).hexdigest()
    write_meta(run_dir, meta)


def check_trusted(run_dir: Path, path: Path, meta: dict[str, Any]) -> None:
    """Refuse ``path`` unless its sha256 is the one ``meta.json`` recorded when it was saved.

    SB3's loader unpickles the file, which can run any code put into it; a file this
    package saved into this folder has its hash in ``meta.json``.

    Raises
    ------
    RunError
        If the hash is missing or differs (the message says how to override: ``--trust``).
    """
    key = path.relative_to(run_dir).as_posix()
    recorded = meta.get("sha256", {}).get(key)
    if recorded is None:
        why = "has no hash recorded in meta.json"
    elif recorded != sha256_file(path):
        why = "differs from the sha256 recorded in meta.json when it was saved"
    else:
        return
    raise RunError(f"{path} {why}; resuming unpickles it, which can run code stored in it. "
                   "Pass --trust (trust=True) only if you trust where this folder came from")
