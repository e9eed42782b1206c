"""A cohort's rolling worlds in MuJoCo Warp: K models x N worlds stepped on one device.

:class:`WarpWorlds` has the interface of :class:`infantroll.env.cohort.CohortWorlds` (one
:class:`RollConfig` per model, ``n_envs`` worlds per model; ``reset() -> obs (K, N, obs)``,
``step(actions (K, N, nu)) -> (obs, rewards (K, N), dones (K, N), infos)`` with SB3's
auto-reset: a finished world is reset at once and its last observation and episode
statistics go to ``infos[k][i]``), with the physics in MuJoCo Warp instead of MuJoCo's CPU
pool. Observations, rewards and flags are torch tensors on the Warp device
(``wp.to_torch`` views of the simulator arrays; no host copy on the step path except the
``dones`` that decide which worlds to reset).

Physics
    One Warp model per distinct body (body age, actuation age, scene, ``ctrl_dt``); every
    model of the cohort with that body owns ``n_envs`` consecutive worlds of its
    ``mjw.Data``. A control step writes the clipped commands into ``ctrl`` and runs
    ``frame_skip`` ``mjw.step`` calls (a captured CUDA graph on a GPU). Warp computes
    sensors in every substep; CPU MuJoCo skips them in all but the last, which gives the
    same values (sensors describe the state at the start of the last substep).
Task
    Roll progress comes from the pelvis and torso quaternions (the world-z component of the
    local x axis, ``2 (x z - w y)``, as ``xmat[6]`` in :class:`RollEnv`); reward terms and
    flags are :func:`infantroll.env.task.step_outcome` itself, run on torch tensors; the observation
    is :class:`~infantroll.env.observation.ObservationReader`'s layout, built from the
    same index slices.
Reset
    On the device, from a pool of prepared starts: every body has a second ``mjw.Data``
    (the pool) holding, for each of its worlds, the settled start of that world's next
    episode with its observation and rho. A world that ends takes its start by
    device-to-device copies and its pool row goes stale. A refill draws the stale rows'
    jitter from each world's own RNG and places the lying pose on the host
    (:func:`infantroll.env.task.reset_world`'s draws and :func:`place_lying`, in the same
    order), writes every row's pre-settle state into the pool and runs the settling
    steps once for the whole pool: fresh rows recompute their own start. A refill runs
    when :data:`REFILL_FRACTION` of a body's rows are stale, and at once when a world
    ends whose row is still stale. The starts are :class:`RollEnv`'s under the same seed
    up to float32 physics (docs/gpu.md).
Divergence
    Warp does not reset a world that blew up; a world whose ``qacc`` went bad (Warp's
    ``BADQACC`` flag), whose command was not finite, or whose roll progress or observation
    is not finite (a NaN or infinite position, velocity or sensor) ends its episode with
    zero reward terms and is reset from the pool like any other. Unlike ``RollEnv`` (where
    MuJoCo has already reset the state, so the terminal observation is finite) it ends as
    a termination, not a truncation (``TimeLimit.truncated`` False, ``diverged`` True): the
    trainer must not bootstrap from the value of a non-finite observation, which would
    carry NaN through GAE into the model's weights.
Buffers
    ``nconmax`` and ``njmax`` are sized from the model (:func:`buffer_sizes`); a contact or
    constraint overflow after a step raises with the sizes to raise.

Limits: float32 physics (see docs/gpu.md for the tolerances against CPU MuJoCo), only the
settings :func:`infantroll.env.batched.batched_support` accepts, no growth, and of those
no sensor or motor delays, no touch, and the roll only (no milestone task, no hold:
:func:`task_support`, checked before any run folder is made).

Modules: :mod:`~infantroll.env.warp.ready` (is the extra installed, do its versions fit,
is the device there), :mod:`~infantroll.env.warp.body` (one body's Warp model and device
arrays, buffers, physics steps), :mod:`~infantroll.env.warp.task` (the task's reads of
the device arrays; the reward itself is :mod:`infantroll.env.task`'s),
:mod:`~infantroll.env.warp.pool` (the reset pool) and :mod:`~infantroll.env.warp.worlds`
(:class:`WarpWorlds` and :class:`ModelWorlds`). The names below are importable from here.
"""

from infantroll.env.warp.body import CONTACTS_PER_GEOM, buffer_sizes
from infantroll.env.warp.pool import REFILL_FRACTION
from infantroll.env.warp.ready import (
    INSTALL_HINT,
    WARP_DEVICE_HELP,
    WarpUnavailable,
    check_ready,
    check_versions,
    check_warp_device,
    installed_versions,
    require_warp,
    version_mismatch,
    warp_available,
)
from infantroll.env.warp.task import task_support
from infantroll.env.warp.worlds import ModelWorlds, WarpWorlds

__all__ = [
    "CONTACTS_PER_GEOM",
    "INSTALL_HINT",
    "REFILL_FRACTION",
    "WARP_DEVICE_HELP",
    "ModelWorlds",
    "WarpUnavailable",
    "WarpWorlds",
    "buffer_sizes",
    "check_ready",
    "check_versions",
    "check_warp_device",
    "installed_versions",
    "require_warp",
    "task_support",
    "version_mismatch",
    "warp_available",
]
