"""The rolling task as a Gymnasium environment (``infantroll/Roll-v0``), and milestone tasks.

The milestone tasks share the body, observation and action space (``RollConfig.task``:
head lift, sitting; their rules in docs/tasks.md and :mod:`infantroll.env.task`).

Roll progress
-------------
For the pelvis (``hip``) and torso (``chest``), ``d_b`` is the world-z component of the
body's local x axis (the belly direction), negated for a supine start, and
``rho_b = (d_b + 1) / 2``; ``rho = (rho_hip + rho_chest) / 2``. So rho is 0 in the
start posture and 1 in the opposite one, and ``rho = (1 - cos(theta)) / 2`` for a roll by
theta: 0.5 is side-lying (90 deg), 0.95 success (154 deg). The paper's text writes each
alignment in [-1, 1]; its thresholds only make sense in this [0, 1] form, which is what
the authors' code computes.

Reward
------
``reward = success + progress + effort`` with ``success = 500`` on the step where
rho >= 0.95 (the episode then terminates), ``progress = 100 * (rho_t+1 - rho_t)`` on every
other step, and ``effort = -alpha * sum(u**2)`` on **every** step, the success step
included, as in the authors' code that produced the paper's models (the paper's equation
omits it there; with |u| <= 1 it is at most 0.92 against 500).

Milestone tasks
---------------
``task = "head_lift"`` or ``"sit"``: the same reward with the task's progress p in place
of rho, success once the task's condition has held for ``hold_s`` (``info["hold_s"]``
counts it), and for sitting a fall (trunk or head on the floor) ends the episode as a
termination without success reward. ``info["rho"]`` is then p.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from infantroll import constants as C
from infantroll.body import build_model, check_age
from infantroll.env.config import RollConfig
from infantroll.env.observation import ObservationReader
from infantroll.env.task import (
    STATE_SPEC,
    TaskReading,
    every_substep_sensed,
    frame_skip,
    has_diverged,
    next_hold,
    read_task,
    reset_world,
    roll_progress,
    simulate,
    step_outcome,
    task_elements,
    task_rule,
)


class RollEnv(gym.Env[np.ndarray, np.ndarray]):
    """Supine-to-prone (or prone-to-supine) rolling of the infant.

    Keyword arguments are the fields of :class:`infantroll.env.config.RollConfig`, plus
    ``render_mode`` (``"rgb_array"`` or None), ``camera``, ``width`` and ``height``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 100}

    def __init__(self, render_mode: str | None = None, camera: str = "side", width: int = 640,
                 height: int = 480, **settings: Any) -> None:
        self.config = RollConfig.from_dict(settings)
        cfg = self.config
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode={render_mode!r}; allowed: None, 'rgb_array'")
        self.render_mode = render_mode
        self._build(cfg)
        low, high = self.model.actuator_forcerange.T.astype(np.float32)
        self.action_space = gym.spaces.Box(low=low, high=high, dtype=np.float32)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (self.reader.size,),
                                                np.float32)
        self._ctrl = np.zeros(self.model.nu)
        self._sign = -1.0 if cfg.start == "supine" else 1.0
        # Surface frame of an inclined floor (None on level ground, so that today's
        # computation stays exactly as it was).
        self._surface: np.ndarray | None = None
        self._normal: np.ndarray | None = None
        if cfg.incline_deg:
            from infantroll.body.builder import floor_quat

            self._surface = floor_quat(cfg.floor_tilt_deg)
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, self._surface)
            self._normal = rot.reshape(3, 3)[:, 2].copy()
        # Sensors can be skipped in inner substeps only while no delay buffer needs them.
        self._every_substep = every_substep_sensed(cfg)
        self._pending_ages: tuple[float, float] | None = None
        self.rebuild_s = 0.0
        self._camera = camera
        self._size = (width, height)
        self._renderer: mujoco.Renderer | None = None
        self._steps = 0
        self._rho = 0.0
        self._hold = 0
        self.divergences = 0

    def _build(self, cfg: RollConfig) -> None:
        """Grow the body of ``cfg`` and make every view of its simulator arrays."""
        self.model = build_model(cfg.body_age, cfg.resolved_actuation_age, **cfg.scene())
        self.data = mujoco.MjData(self.model)
        self.frame_skip = frame_skip(cfg.ctrl_dt, self.model.opt.timestep)
        self._step_dt = self.frame_skip * self.model.opt.timestep
        self.reader = ObservationReader(self.model, self.data)
        self.obs_layout = self.reader.layout
        self._low = self.model.actuator_forcerange[:, 0].copy()
        self._high = self.model.actuator_forcerange[:, 1].copy()
        self._hip = self.data.body(C.PELVIS_BODY).xmat
        self._chest = self.data.body(C.TORSO_BODY).xmat
        self._site_ids = np.array([self.model.site(s).id for _, s, _ in C.ANALYSIS_SITES])
        self._elements = task_elements(self.model)

    # -- growth ------------------------------------------------------------------------
    def set_ages(self, body_age: float, actuation_age: float) -> None:
        """Grow (or shrink) the infant to these ages (months) at the next :meth:`reset`.

        The body is rebuilt in memory there (see :attr:`rebuild_s`, the seconds the
        last rebuild took); observation and action spaces do not change with age.
        """
        ages = (check_age(body_age, "body_age"), check_age(actuation_age, "actuation_age"))
        current = (self.config.body_age, self.config.resolved_actuation_age)
        self._pending_ages = None if ages == current else ages

    def _apply_pending_ages(self) -> None:
        if self._pending_ages is None:
            return
        body_age, actuation_age = self._pending_ages
        self._pending_ages = None
        start = time.perf_counter()
        cfg = replace(self.config, body_age=body_age, actuation_age=actuation_age)
        self._build(cfg)
        self.config = cfg
        self.rebuild_s = time.perf_counter() - start
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # -- task quantities -------------------------------------------------------------
    def roll_progress(self) -> tuple[float, float, float]:
        """(rho, rho_pelvis, rho_torso) of the current state, each in [0, 1].

        On an incline the belly axis is projected on the surface normal instead of
        world z, so lying flat on the slope reads as on level ground.
        """
        if self._normal is None:
            return roll_progress(self._sign, float(self._hip[6]), float(self._chest[6]))
        n = self._normal
        return roll_progress(self._sign, float(n @ self._hip[0::3]),
                             float(n @ self._chest[0::3]))

    def task_reading(self) -> TaskReading:
        """What a milestone task's rule reads of the current state (not for the roll)."""
        return read_task(self.config.task, self.data, self._elements)

    def progress(self) -> tuple[float, bool, bool, dict[str, float]]:
        """(progress, condition met, fell, the task's own info) of the current state.

        The roll: rho, rho >= success_rho, no fall, and rho's pelvis and torso parts; a
        milestone task: :func:`infantroll.env.task.task_rule` of :meth:`task_reading`.
        """
        if self.config.task == "roll":
            rho, pelvis, torso = self.roll_progress()
            return rho, rho >= self.config.success_rho, False, {"rho_pelvis": pelvis,
                                                                "rho_torso": torso}
        reading = self.task_reading()
        p, met, fell = task_rule(self.config, *reading)
        return float(p), bool(met), bool(fell), task_info(self.config.task, reading)

    def site_positions(self) -> np.ndarray:
        """World positions (5, 3) of the analysis sites, in ``ANALYSIS_SITES`` order."""
        return self.data.site_xpos[self._site_ids]

    def lateral_axis(self) -> np.ndarray:
        """World direction of the infant's left (the pelvis's local +y axis)."""
        return self._hip.reshape(3, 3)[:, 1].copy()

    # -- gymnasium API ----------------------------------------------------------------
    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Lie down with jittered hinges, settle with zero action, observe."""
        super().reset(seed=seed)
        self._apply_pending_ages()
        reset_world(self.model, self.data, self.config, self.np_random,
                    surface_quat=self._surface)
        self._ctrl[:] = 0.0
        self._steps = 0
        self._hold = 0
        rho, _, _, parts = self.progress()
        self._rho = rho
        return self.reader.read(self._ctrl), self._info(rho, parts, {}, False)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Hold the clipped command for ``frame_skip`` physics steps."""
        cfg = self.config
        # maximum/minimum rather than np.clip: same result, a fifth of the call overhead.
        np.maximum(action, self._low, out=self._ctrl)
        np.minimum(self._ctrl, self._high, out=self._ctrl)
        self.data.ctrl[:] = self._ctrl
        start_time = self.data.time
        self._simulate()
        self._steps += 1
        effort = float(self._ctrl @ self._ctrl)
        diverged = has_diverged(self.data.time, start_time, self._step_dt, effort)
        rho, met, fell, parts = self.progress()
        self._hold = int(next_hold(self._hold, met))
        held = self._hold >= cfg.hold_steps
        if cfg.task == "roll":
            out = step_outcome(cfg, rho, self._rho, effort, diverged, self._steps, held=held)
        else:
            out = step_outcome(cfg, rho, self._rho, effort, diverged, self._steps,
                               held=held, fell=fell)
        success, truncated = bool(out.success), bool(out.truncated)
        terminated = bool(out.terminated)
        terms = {"success": float(out.success_term), "progress": float(out.progress_term),
                 "effort": float(out.effort_term)}
        self._rho = rho
        if diverged:
            self.divergences += 1
        obs = self.reader.read(self._ctrl)
        info = self._info(rho, parts, terms, success)
        info["diverged"] = diverged
        if cfg.task != "roll":
            info["fell"] = bool(out.failed)
        return obs, float(out.reward), terminated, truncated, info

    def render(self) -> np.ndarray | None:
        """RGB frame from the configured camera (``render_mode="rgb_array"``)."""
        if self.render_mode is None:
            return None
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, height=self._size[1],
                                             width=self._size[0])
        self._renderer.update_scene(self.data, camera=self._camera)
        return self._renderer.render()

    def close(self) -> None:
        """Release the renderer, if any."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # -- exact resume --------------------------------------------------------------------
    def get_state(self) -> dict[str, Any]:
        """Everything a bit-identical continuation from here needs; no pickles.

        Plain numpy arrays, ints, floats, strings and dicts of them: the MuJoCo
        integration state (delay buffers included), the held command, the step and
        divergence counters, the last roll progress, the state of the reset RNG
        (``np_random``) and, for growth, the body's ages and any ages pending for the
        next reset.
        """
        physics = np.empty(mujoco.mj_stateSize(self.model, STATE_SPEC))
        mujoco.mj_getState(self.model, self.data, physics, STATE_SPEC)
        rng = None if self._np_random is None else self._np_random.bit_generator.state
        return {"physics": physics, "ctrl": self._ctrl.copy(), "steps": int(self._steps),
                "rho": float(self._rho), "hold": int(self._hold),
                "divergences": int(self.divergences),
                "np_random": rng, "np_random_seed": self._np_random_seed,
                "ages": [self.config.body_age, self.config.resolved_actuation_age],
                "pending_ages": None if self._pending_ages is None else list(self._pending_ages)}

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a :meth:`get_state` of an env with the same configuration.

        A state taken at other ages (a growing run) first rebuilds the body at them. A
        state saved before the hold counter existed continues with it at 0.
        """
        if "ages" in state:
            saved = (float(state["ages"][0]), float(state["ages"][1]))
            if saved != (self.config.body_age, self.config.resolved_actuation_age):
                self._pending_ages = saved
                self._apply_pending_ages()
            pending = state.get("pending_ages")
            self._pending_ages = None if pending is None else (float(pending[0]),
                                                               float(pending[1]))
        physics = np.asarray(state["physics"], dtype=np.float64)
        if physics.shape != (mujoco.mj_stateSize(self.model, STATE_SPEC),):
            raise ValueError(f"saved env state has {physics.size} values; this body needs "
                             f"{mujoco.mj_stateSize(self.model, STATE_SPEC)} (another "
                             "body or MuJoCo version)")
        mujoco.mj_setState(self.model, self.data, physics, STATE_SPEC)
        self._ctrl[:] = state["ctrl"]
        self._steps = int(state["steps"])
        self._rho = float(state["rho"])
        self._hold = int(state.get("hold", 0))
        self.divergences = int(state["divergences"])
        rng = state["np_random"]
        if rng is None:
            self._np_random = None
        else:
            generator = getattr(np.random, rng["bit_generator"])()
            generator.state = rng
            self._np_random = np.random.Generator(generator)
        self._np_random_seed = state["np_random_seed"]

    # -- helpers -----------------------------------------------------------------------
    def _info(self, rho: float, parts: dict[str, float], terms: dict[str, float],
              success: bool) -> dict[str, Any]:
        if self.config.task == "roll":
            task: dict[str, Any] = {"side_lying": rho >= self.config.side_lying_rho,
                                    "rolled_over": rho >= self.config.success_rho}
        else:
            task = {"task": self.config.task, "hold_s": self._hold * self.config.ctrl_dt}
        return {
            "rho": rho,
            **parts,
            **task,
            "reward_terms": terms,
            "is_success": success,
            "divergences": self.divergences,
            "body_age": self.config.body_age,
            "actuation_age": self.config.resolved_actuation_age,
        }

    def _simulate(self) -> None:
        """Advance ``frame_skip`` physics steps (:func:`infantroll.env.task.simulate`).

        With a sensor delay every substep's sensors are evaluated, since the delay buffer
        needs each sample; otherwise only the last one's (bit-identical observations, less
        physics).
        """
        simulate(self.model, (self.data,), self.frame_skip, self._every_substep)


def task_info(task: str, reading: TaskReading) -> dict[str, float]:
    """A milestone task's readings in the units of docs/tasks.md, for ``info``."""
    angle = math.degrees(math.asin(max(-1.0, min(1.0, reading.axis_z))))
    if task == "head_lift":
        return {"head_elevation_deg": angle}
    return {"trunk_tilt_deg": 90.0 - angle, "head_height": reading.head_height,
            "hand_contact": float(reading.hand_contact)}
