"""The task's pieces (the roll and the milestone tasks), shared by every kind of worlds.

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

The milestone tasks (``RollConfig.task``, docs/tasks.md) read one world with
:func:`read_task` (the same Python floats and booleans in every back-end) and turn the
readings into progress, condition and fall with :func:`task_rule` (floats or arrays);
:func:`next_hold` counts the steps the condition held, and :func:`step_outcome` with
``held`` and ``fell`` gives the reward terms and flags. The roll is the case
``held = hold >= 1`` of the same rule, and without ``held`` :func:`step_outcome`
computes it as always (the Warp worlds call it so, on torch).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any, NamedTuple

import mujoco
import numpy as np

from infantroll import constants as C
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
#: Sitting: the largest tilt (deg) of the trunk's (chest's) long axis from world z that
#: counts as sitting up straight.
SIT_MAX_TILT_DEG = 30.0
#: Sitting: the least height (m) of the head body's origin (the top of the neck) above the
#: floor that counts as the head held up. Seated upright it is 0.26 m at 1 month and 0.32 m
#: at 9 months; lying after a fall it is below 0.07 m.
SIT_MIN_HEAD_HEIGHT = 0.18


@dataclass(frozen=True)
class StepOutcome:
    """Reward terms and episode flags of one control step (floats or arrays)."""

    success: Any
    truncated: Any
    success_term: Any
    progress_term: Any
    effort_term: Any
    #: The episode ended without success and not by divergence (a fall; never for the roll).
    failed: Any = False

    @property
    def terminated(self) -> Any:
        """The episode ended in this step by its task: success or a fall."""
        return self.success | self.failed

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
                 diverged: Any, steps: Any, xp: Any = np, held: Any = None,
                 fell: Any = None) -> StepOutcome:
    """Reward terms and flags after a step (see the reward in :mod:`infantroll.env.roll`).

    ``rho`` is the task's progress (the roll's rho, or a milestone's p). ``held``: the
    success condition has held long enough (:func:`next_hold`); None: the roll's rule
    ``rho >= success_rho``. ``fell``: the task's fall (the episode ends, no success);
    None: no fall (the roll).

    ``config`` is a :class:`RollConfig` or anything with its :data:`OUTCOME_FIELDS` as
    attributes (per-model arrays that broadcast against ``rho``: see
    :func:`outcome_settings`). ``effort`` is ``sum(u**2)`` of the clipped command,
    ``steps`` the control steps taken in the episode including this one. ``xp`` is the
    array namespace: ``numpy`` (floats or arrays) or ``torch`` (tensors); only its
    ``logical_and``, ``logical_or``, ``logical_not`` and ``where`` are used, which the two
    share, so both compute the same float64 numbers.
    """
    reached = rho >= config.success_rho if held is None else held
    success = xp.logical_and(reached, xp.logical_not(diverged))
    failed: Any = False
    ended = success
    if fell is not None:
        failed = xp.logical_and(xp.logical_and(fell, xp.logical_not(diverged)),
                                xp.logical_not(success))
        ended = xp.logical_or(success, failed)
    truncated = xp.logical_or(diverged, xp.logical_and(steps >= config.max_steps,
                                                       xp.logical_not(ended)))
    return StepOutcome(
        success=success, truncated=truncated,
        success_term=xp.where(success, config.success_reward, 0.0),
        progress_term=xp.where(xp.logical_or(success, diverged), 0.0,
                               config.progress_scale * (rho - previous_rho)),
        effort_term=xp.where(diverged, 0.0, -config.alpha * effort), failed=failed)


class TaskElements(NamedTuple):
    """What :func:`read_task` reads of a model: body ids and per-geom floor-contact roles."""

    head: int
    torso: int
    floor: int
    #: Per geom: its floor contact is a fall (:data:`infantroll.constants.SIT_FALL_BODIES`).
    fall_geom: np.ndarray
    #: Per geom: its floor contact is support by the hands (``SIT_HAND_BODIES``).
    hand_geom: np.ndarray


def task_elements(model: mujoco.MjModel) -> TaskElements:
    """The :class:`TaskElements` of ``model`` (names from :mod:`infantroll.constants`)."""
    def geoms_of(bodies: Sequence[str]) -> np.ndarray:
        ids = [model.body(b).id for b in bodies]
        return np.isin(model.geom_bodyid, ids)

    return TaskElements(head=model.body(C.HEAD_BODY).id, torso=model.body(C.TORSO_BODY).id,
                        floor=model.geom(C.FLOOR_GEOM).id,
                        fall_geom=geoms_of(C.SIT_FALL_BODIES),
                        hand_geom=geoms_of(C.SIT_HAND_BODIES))


class TaskReading(NamedTuple):
    """One world's quantities a milestone task's rule needs (floats and booleans)."""

    #: head_lift: world z of the head's long axis (sine of its elevation above the floor
    #: plane); sit: world z of the chest's long axis (cosine of the trunk's tilt).
    axis_z: float
    #: sit: height of the head body's origin above the floor (m); head_lift: 0.
    head_height: float
    #: sit: a fall body touches the floor; head_lift: False.
    fall_contact: bool
    #: sit: a hand touches the floor; head_lift: False.
    hand_contact: bool


def floor_contacts(data: mujoco.MjData, elements: TaskElements) -> tuple[bool, bool]:
    """(a fall body touches the floor, a hand touches the floor), from ``data.contact``."""
    pairs = data.contact.geom[: data.ncon]
    floor = elements.floor
    other = pairs[:, 1][pairs[:, 0] == floor].tolist() + pairs[:, 0][pairs[:, 1] == floor].tolist()
    return (bool(elements.fall_geom[other].any()), bool(elements.hand_geom[other].any()))


def read_task(task: str, data: mujoco.MjData, elements: TaskElements) -> TaskReading:
    """What ``task``'s rule reads of one world (see :class:`TaskReading`)."""
    if task == "head_lift":
        return TaskReading(float(data.xmat[elements.head, 8]), 0.0, False, False)
    if task == "sit":
        fall, hand = floor_contacts(data, elements)
        return TaskReading(float(data.xmat[elements.torso, 8]),
                           float(data.xpos[elements.head, 2]), fall, hand)
    raise ValueError(f"env.task={task!r} has no reading here (the roll reads rho)")


def head_lift_rule(head_lift_deg: float, axis_z: Any) -> tuple[Any, Any]:
    """(p, condition) of the prone head lift from the head axis' world z (floats or arrays).

    ``p = clip(axis_z / sin(head_lift_deg), 0, 1)``: the sine of the head's elevation as a
    share of the target's, 1 at the target; the condition is elevation >= target.
    """
    target = math.sin(math.radians(head_lift_deg))
    return np.minimum(np.maximum(axis_z / target, 0.0), 1.0), axis_z >= target


def sit_rule(axis_z: Any, head_height: Any, fall_contact: Any, hand_contact: Any
             ) -> tuple[Any, Any, Any]:
    """(p, condition, fell) of unsupported sitting (floats or arrays).

    ``p = max(axis_z, 0)``, the cosine of the trunk's tilt (1 upright, 0 lying); the
    condition: tilt <= :data:`SIT_MAX_TILT_DEG`, head origin >= :data:`SIT_MIN_HEAD_HEIGHT`
    above the floor, no floor contact of a fall body or a hand; a fall: a fall body
    (upper trunk, head) touches the floor.
    """
    upright = axis_z >= math.cos(math.radians(SIT_MAX_TILT_DEG))
    free = np.logical_not(np.logical_or(fall_contact, hand_contact))
    met = np.logical_and(np.logical_and(upright, head_height >= SIT_MIN_HEAD_HEIGHT), free)
    # logical_or with False: a bool (array) whether the contacts came as Python or numpy
    return np.maximum(axis_z, 0.0), met, np.logical_or(fall_contact, False)


def task_rule(config: RollConfig, axis_z: Any, head_height: Any, fall_contact: Any,
              hand_contact: Any) -> tuple[Any, Any, Any]:
    """(progress, condition, fell) of a milestone task from :class:`TaskReading` fields.

    Floats (one world) or arrays of every world's readings, with the same operations.
    """
    if config.task == "head_lift":
        p, met = head_lift_rule(config.head_lift_deg, axis_z)
        return p, met, np.logical_and(met, False)  # no fall: False in met's shape
    if config.task == "sit":
        return sit_rule(axis_z, head_height, fall_contact, hand_contact)
    raise ValueError(f"env.task={config.task!r} has no milestone rule (the roll is rho's)")


def next_hold(hold: Any, met: Any) -> Any:
    """The hold counter after a step: consecutive steps ``met`` held, 0 where it failed."""
    return np.where(met, hold + 1, 0)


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


def every_substep_sensed(config: RollConfig) -> bool:
    """True if ``config``'s sensors must be evaluated in every physics substep.

    A sensor delay's buffer takes one sample per physics step, so none may be skipped;
    without one only the last substep's sensors reach the observation.
    """
    return config.sensor_delay_ms != 0


def simulate(model: mujoco.MjModel, worlds: Sequence[mujoco.MjData], skip: int,
             every_substep: bool = False) -> None:
    """Advance every world ``skip`` physics steps, evaluating sensors only in the last.

    Sensors computed in a step describe the state at its start and are overwritten by
    the next step, so only the last substep's values reach the observation; skipping
    the others gives bit-identical observations for ~10 % less physics time.
    ``every_substep`` (see :func:`every_substep_sensed`) evaluates them in every step,
    as a sensor delay's buffer needs.
    """
    if every_substep:
        for data in worlds:
            mujoco.mj_step(model, data, nstep=skip)
        return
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
