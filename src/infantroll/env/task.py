"""The rolling task's pieces, shared by every kind of worlds.

Each function works on one world (Python floats) and on many at once (numpy arrays) with
the same floating-point operations in the same order, so a batched env built from them
gives bit-identical observations, rewards and terminations. The reward terms, the
termination and the truncation (:func:`step_outcome`) and the roll progress
(:func:`roll_progress`) also run on torch tensors: :class:`~infantroll.env.roll.RollEnv`,
:class:`~infantroll.env.batched.BatchedRollEnv` and
:class:`~infantroll.env.cohort.CohortWorlds` call them with numpy, the MuJoCo Warp worlds
(:mod:`infantroll.env.warp`) with ``xp=torch`` and one (K, 1) tensor per model for each
setting in :data:`OUTCOME_FIELDS`. So a new task switch belongs here, in one place: a
setting :func:`step_outcome` reads goes into :data:`OUTCOME_FIELDS` (every back-end then
hands it over), and the field goes into :data:`infantroll.env.batched.BATCHED_FIELDS` once
the batched env implements it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import mujoco
import numpy as np

from infantroll.body.pose import place_lying
from infantroll.env.config import RollConfig

_SENSOR_BIT = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)

#: Names of the reward terms, in the order they are summed.
REWARD_TERMS = ("success", "progress", "effort")
#: The :class:`RollConfig` fields :func:`step_outcome` reads (per-model constants of a
#: back-end that steps many models at once, see :func:`outcome_settings`).
OUTCOME_FIELDS = ("success_rho", "max_steps", "success_reward", "progress_scale", "alpha")
#: Everything ``mj_step`` reads from ``mjData`` (time, qpos, qvel, act, ctrl, warm start,
#: applied forces, ...): the MuJoCo state an exact continuation needs.
STATE_SPEC = int(mujoco.mjtState.mjSTATE_INTEGRATION)


@dataclass(frozen=True)
class StepOutcome:
    """Reward terms and episode flags of one control step (floats or arrays)."""

    success: Any
    truncated: Any
    success_term: Any
    progress_term: Any
    effort_term: Any

    @property
    def reward(self) -> Any:
        """``success + progress + effort``, summed in that order."""
        return self.success_term + self.progress_term + self.effort_term


def frame_skip(ctrl_dt: float, timestep: float) -> int:
    """Physics steps per control step; ``ctrl_dt`` must be a whole multiple of it."""
    skip = round(ctrl_dt / timestep)
    if skip < 1 or abs(skip * timestep - ctrl_dt) > 1e-9:
        raise ValueError(f"ctrl_dt={ctrl_dt!r} s is not a whole multiple of the physics "
                         f"timestep {timestep} s")
    return skip


def roll_progress(sign: Any, pelvis_z: Any, torso_z: Any) -> tuple[Any, Any, Any]:
    """(rho, rho_pelvis, rho_torso) from the world-z components of the belly axes."""
    pelvis = 0.5 * (sign * pelvis_z + 1.0)
    torso = 0.5 * (sign * torso_z + 1.0)
    return 0.5 * (pelvis + torso), pelvis, torso


def step_outcome(config: Any, rho: Any, previous_rho: Any, effort: Any,
                 diverged: Any, steps: Any, xp: Any = np) -> StepOutcome:
    """Reward terms and flags after a step (see the reward in :mod:`infantroll.env.roll`).

    ``config`` is a :class:`RollConfig` or anything with its :data:`OUTCOME_FIELDS` as
    attributes (per-model arrays that broadcast against ``rho``: see
    :func:`outcome_settings`). ``effort`` is ``sum(u**2)`` of the clipped command,
    ``steps`` the control steps taken in the episode including this one. ``xp`` is the
    array namespace: ``numpy`` (floats or arrays) or ``torch`` (tensors); only its
    ``logical_and``, ``logical_or``, ``logical_not`` and ``where`` are used, which the two
    share, so both compute the same float64 numbers.
    """
    success = xp.logical_and(rho >= config.success_rho, xp.logical_not(diverged))
    truncated = xp.logical_or(diverged, xp.logical_and(steps >= config.max_steps,
                                                       xp.logical_not(success)))
    return StepOutcome(
        success=success, truncated=truncated,
        success_term=xp.where(success, config.success_reward, 0.0),
        progress_term=xp.where(xp.logical_or(success, diverged), 0.0,
                               config.progress_scale * (rho - previous_rho)),
        effort_term=xp.where(diverged, 0.0, -config.alpha * effort))


def outcome_settings(configs: Sequence[RollConfig],
                     as_array: Callable[[list[Any], bool], Any]) -> SimpleNamespace:
    """Every model's :data:`OUTCOME_FIELDS`, one per-model array each, for :func:`step_outcome`.

    ``as_array(values, integral)`` turns one field's values (one per model) into the
    back-end's array, shaped to broadcast against ``(K, N)`` (``integral``: the field is
    an integer, e.g. ``max_steps``; the others are floats).
    """
    default = RollConfig()
    return SimpleNamespace(**{
        name: as_array([getattr(c, name) for c in configs],
                       isinstance(getattr(default, name), int))
        for name in OUTCOME_FIELDS})


def has_diverged(time: float, start_time: float, step_dt: float, effort: float) -> bool:
    """True if the physics blew up during a step, or the action was not finite.

    When MuJoCo finds a NaN, infinite or huge position, velocity or acceleration it
    warns and resets the state, which sends ``data.time`` back to 0; checking the
    clock catches every such event for the price of one comparison. A NaN action
    (a poisoned policy) shows up as a non-finite effort.
    """
    return time < start_time + step_dt - 1e-9 or not math.isfinite(effort)


def reset_world(model: mujoco.MjModel, data: mujoco.MjData, config: RollConfig,
                rng: np.random.Generator, surface_quat: np.ndarray | None = None) -> None:
    """Lie down with hinges jittered from ``rng``, zero the controls, settle.

    ``surface_quat`` is the orientation of an inclined surface (None: level ground).
    """
    noise = rng.uniform(-config.hinge_noise, config.hinge_noise, model.njnt - 1)
    place_lying(model, data, config.start, noise, surface_quat=surface_quat)
    data.ctrl[:] = 0.0
    if config.settle_steps:
        mujoco.mj_step(model, data, nstep=config.settle_steps)


def simulate(model: mujoco.MjModel, worlds: Sequence[mujoco.MjData], skip: int) -> None:
    """Advance every world ``skip`` physics steps, evaluating sensors only in the last.

    Sensors computed in a step describe the state at its start and are overwritten by
    the next step, so only the last substep's values reach the observation; skipping
    the others gives bit-identical observations for ~10 % less physics time.
    """
    opt = model.opt
    if skip > 1:
        opt.disableflags |= _SENSOR_BIT
        try:
            for data in worlds:
                mujoco.mj_step(model, data, nstep=skip - 1)
        finally:
            opt.disableflags &= ~_SENSOR_BIT
    for data in worlds:
        mujoco.mj_step(model, data)
