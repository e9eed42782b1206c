"""Whether MuJoCo Warp can run here: the optional extra, its versions, the device asked for.

Every check raises :class:`WarpUnavailable` with one line naming what to do, before a run
writes anything (:func:`check_ready`). Nothing here imports Warp: the extra's presence and
versions are read from package metadata; :func:`load_warp` imports it when a worlds object
is built.
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import itertools
from typing import Any

import mujoco
import torch

#: How to get the optional extra; every "not installed" error names it.
INSTALL_HINT = 'pip install -e ".[gpu]"'
#: Devices ``ppo.warp_device`` accepts: ``cpu``, ``cuda`` or ``cuda:N``.
WARP_DEVICE_HELP = '"cuda", "cuda:N" or "cpu"'


def check_warp_device(device: str) -> str:
    """Return ``device`` or raise naming the allowed forms."""
    ok = isinstance(device, str) and (
        device in ("cpu", "cuda")
        or (device.startswith("cuda:") and device[5:].isdigit()))
    if not ok:
        raise ValueError(f"ppo.warp_device={device!r} is not allowed; expected "
                         f"{WARP_DEVICE_HELP}")
    return device


class WarpUnavailable(RuntimeError, ValueError):
    """Warp cannot run here as asked: the extra is missing or mismatched, or no such device.

    A ``ValueError`` too, so that the CLI prints it as one line and exits 2 (bad input:
    a setting this machine cannot honour), and a ``RuntimeError`` as before.
    """


def warp_available() -> bool:
    """True if the ``gpu`` extra (``warp-lang`` and ``mujoco-warp``) is installed."""
    return all(importlib.util.find_spec(m) is not None for m in ("warp", "mujoco_warp"))


def require_warp() -> None:
    """Raise one line naming the install command if the ``gpu`` extra is missing."""
    if not warp_available():
        raise WarpUnavailable("ppo.backend='warp' needs MuJoCo Warp, which is not installed; "
                              f"run: {INSTALL_HINT}")


def _minor(version: str) -> tuple[int, ...]:
    """``major.minor`` of a version string as integers (``"4.2.0"`` -> ``(4, 2)``)."""
    parts = []
    for piece in version.split(".")[:2]:
        digits = "".join(itertools.takewhile(str.isdigit, piece))
        parts.append(int(digits) if digits else -1)
    return tuple(parts)


def installed_versions() -> tuple[str, str | None]:
    """(MuJoCo's version, MuJoCo Warp's version or None if it is not installed).

    MuJoCo's is the version of the bindings this process imported (``mujoco.__version__``,
    which is the ``mujoco-core`` that MuJoCo Warp also uses); MuJoCo Warp's is read from
    its package metadata, which does not import it (importing it imports and starts Warp).
    """
    try:
        warp_version: str | None = importlib.metadata.version("mujoco-warp")
    except importlib.metadata.PackageNotFoundError:
        warp_version = None
    return str(mujoco.__version__), warp_version


def version_mismatch(mujoco_version: str, warp_version: str | None) -> str | None:
    """None if these MuJoCo and MuJoCo Warp versions fit together, else why not (one line).

    They fit when they share major and minor version: MuJoCo Warp reads MuJoCo's model
    structs field by field, and a MuJoCo of another minor version adds or renames fields
    (MuJoCo Warp 4.1.0 on MuJoCo 4.2.0 fails at model load on ``nefm0dof``). No MuJoCo
    Warp at all also fits here (:func:`require_warp` reports that).
    """
    if warp_version is None or _minor(mujoco_version) == _minor(warp_version):
        return None
    want = ".".join(map(str, _minor(mujoco_version)))
    return (f"MuJoCo Warp {warp_version} does not fit MuJoCo {mujoco_version} (their major."
            f"minor versions differ); run: {INSTALL_HINT} (or pip install "
            f'"mujoco-warp=={want}.*")')


def check_versions() -> None:
    """Raise :class:`WarpUnavailable` (one line) if MuJoCo and MuJoCo Warp do not fit."""
    why = version_mismatch(*installed_versions())
    if why:
        raise WarpUnavailable(f"ppo.backend='warp': {why}")


def check_ready(device: str) -> None:
    """Everything a Warp run needs from this machine, checked before anything is written.

    The ``gpu`` extra installed (:func:`require_warp`), its MuJoCo Warp fitting the
    installed MuJoCo (:func:`check_versions`), and for ``cuda`` / ``cuda:N`` a torch with
    CUDA and a CUDA device of that index (the trainer's tensors live there, so a CPU-only
    torch cannot train on a GPU even where Warp sees one). Raises
    :class:`WarpUnavailable` with one line; a CPU device needs nothing else.
    """
    check_warp_device(device)
    require_warp()
    check_versions()
    if not device.startswith("cuda"):
        return
    if not torch.cuda.is_available():
        build = "a CPU-only torch" if torch.version.cuda is None else "no CUDA device"
        raise WarpUnavailable(f"ppo.warp_device={device!r}: this machine has {build} "
                              f"(torch {torch.__version__}); use ppo.warp_device=cpu without "
                              "a GPU")
    index = int(device[5:]) if ":" in device else 0
    if index >= torch.cuda.device_count():
        raise WarpUnavailable(f"ppo.warp_device={device!r}: torch sees "
                              f"{torch.cuda.device_count()} CUDA device(s); use cuda:0 .. "
                              f"cuda:{torch.cuda.device_count() - 1}")


def quiet_warp(wp: Any) -> None:
    """No start-up banner and no line per kernel module loaded (Warp's info logging)."""
    wp.config.quiet = True
    if hasattr(wp, "LOG_WARNING"):
        wp.config.log_level = wp.LOG_WARNING


def load_warp() -> tuple[Any, Any]:
    """The optional modules ``(warp, mujoco_warp)``, or the one-line install error."""
    require_warp()
    import mujoco_warp as mjw
    import warp as wp

    return wp, mjw
