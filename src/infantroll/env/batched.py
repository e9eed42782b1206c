"""N rolling worlds of one MjModel as one SB3 ``VecEnv``.

:class:`BatchedRollEnv` replaces ``DummyVecEnv([Monitor(RollEnv())] * N)`` in training: the
same physics, observation, reward and termination (the pieces of
:mod:`infantroll.env.task` and :class:`~infantroll.env.observation.ObservationReader`,
shared with :class:`~infantroll.env.roll.RollEnv`), world ``i`` seeded ``seed + i`` as SB3
seeds a ``DummyVecEnv``, and bit-identical outputs for the same seeds and actions. It
saves the per-step Python of N wrapped envs: clipping, rewards and flags run in numpy
for all worlds at once, observations are written straight into one ``(N, obs)`` array,
and ``info`` is empty except at an episode's end, where it holds what ``Monitor`` and
the training callbacks need (``episode``, ``episode_stats``, ``is_success``,
``diverged``, ``terminal_observation``, ``TimeLimit.truncated``).

Unsupported settings (a :class:`RollConfig` field this class does not know, set away
from its default) are refused by :func:`batched_support`; the trainer then falls back
to the ``DummyVecEnv`` path and says so.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, fields, replace
from typing import Any, NamedTuple

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium.utils import seeding
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

from infantroll import constants as C
from infantroll.body import build_model
from infantroll.env.config import RollConfig
from infantroll.env.observation import ObservationReader
from infantroll.env.task import (
    REWARD_TERMS,
    STATE_SPEC,
    StepOutcome,
    TaskElements,
    every_substep_sensed,
    frame_skip,
    next_hold,
    read_task,
    reset_world,
    roll_progress,
    simulate,
    step_outcome,
    task_elements,
    task_rule,
)

#: RollConfig fields the batched env implements. A field added later (by a new task
#: switch) is supported only at its default until it is implemented here too.
BATCHED_FIELDS = frozenset({
    "body_age", "actuation_age", "start", "alpha", "ctrl_dt", "max_steps", "settle_steps",
    "hinge_noise", "success_rho", "side_lying_rho", "progress_scale", "success_reward",
    "physics", "head_chest_contact", "task", "hold_s", "head_lift_deg", "motor_delay_ms",
    "sensor_delay_ms", "touch"})


def batched_support(config: RollConfig) -> str | None:
    """None if :class:`BatchedRollEnv` implements ``config``, else why not (one line)."""
    default = RollConfig()
    changed = [f.name for f in fields(RollConfig) if f.name not in BATCHED_FIELDS
               and getattr(config, f.name) != getattr(default, f.name)]
    if changed:
        return f"the batched env does not implement env.{', env.'.join(changed)}"
    return None


@dataclass(frozen=True)
class WorldArrays:
    """The per-world arrays of a batch of worlds, which a task step updates in place.

    Leading shape ``(N,)`` for one :class:`BatchedRollEnv`'s worlds, ``(K, N)`` for a
    :meth:`stack` of K envs' (whose rows each env then keeps with
    :meth:`BatchedRollEnv.share`), ``(K * N,)`` for its :meth:`flat` view.
    """

    #: The clipped commands (float64, ``nu`` per world).
    ctrl: np.ndarray
    #: The observations (float32).
    obs: np.ndarray
    #: The roll progress after the last step (or reset); a milestone task's progress p.
    rho: np.ndarray
    #: Control steps taken in the episode (int64).
    steps: np.ndarray
    #: Consecutive steps the success condition has held (int64).
    hold: np.ndarray
    #: The episode's summed reward, its largest rho and its summed reward terms.
    episode_return: np.ndarray
    episode_rho_max: np.ndarray
    episode_terms: np.ndarray
    #: Steps whose physics diverged, per world (int64).
    divergences: np.ndarray

    @classmethod
    def zeros(cls, n: int, nu: int, obs_dim: int) -> WorldArrays:
        """Zeroed arrays of ``n`` worlds."""
        return cls(ctrl=np.zeros((n, nu)), obs=np.zeros((n, obs_dim), dtype=np.float32),
                   rho=np.zeros(n), steps=np.zeros(n, dtype=np.int64),
                   hold=np.zeros(n, dtype=np.int64),
                   episode_return=np.zeros(n), episode_rho_max=np.zeros(n),
                   episode_terms=np.zeros((n, len(REWARD_TERMS))),
                   divergences=np.zeros(n, dtype=np.int64))

    @classmethod
    def stack(cls, batches: Sequence[WorldArrays]) -> WorldArrays:
        """New arrays with one leading row per batch, holding copies of their values."""
        return cls(**{f.name: np.stack([getattr(b, f.name) for b in batches])
                      for f in fields(cls)})

    def row(self, k: int) -> WorldArrays:
        """Views of row ``k`` (one batch of a :meth:`stack`)."""
        return WorldArrays(**{f.name: getattr(self, f.name)[k] for f in fields(self)})

    def flat(self) -> WorldArrays:
        """Views with the two leading axes of a :meth:`stack` merged into one."""
        return WorldArrays(**{f.name: (a := getattr(self, f.name)).reshape(-1, *a.shape[2:])
                              for f in fields(self)})


class World(NamedTuple):
    """What a task step reads of one world: its data, observation reader and belly axes."""

    data: mujoco.MjData
    reader: ObservationReader
    #: The pelvis and torso rotation matrices (views of ``data.xmat``).
    pelvis_xmat: np.ndarray
    torso_xmat: np.ndarray
    #: What a milestone task reads of the model (:func:`infantroll.env.task.read_task`).
    elements: TaskElements


def world_progress(config: RollConfig, sign: float, worlds: Sequence[World]
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(progress, condition met, fell) of every world's current state.

    The roll: rho (:func:`roll_progress` on the belly axes), ``rho >= success_rho``, no
    fall; a milestone task: :func:`infantroll.env.task.task_rule` on every world's
    :func:`infantroll.env.task.read_task`. :class:`~infantroll.env.roll.RollEnv`'s
    operations on arrays, so the numbers are its numbers.
    """
    n = len(worlds)
    if config.task == "roll":
        pelvis_z, torso_z = np.empty(n), np.empty(n)
        for i, world in enumerate(worlds):
            pelvis_z[i] = world.pelvis_xmat[6]
            torso_z[i] = world.torso_xmat[6]
        rho = roll_progress(sign, pelvis_z, torso_z)[0]
        return rho, rho >= config.success_rho, np.zeros(n, dtype=bool)
    readings = [read_task(config.task, w.data, w.elements) for w in worlds]
    axis_z, head = np.array([r[0] for r in readings]), np.array([r[1] for r in readings])
    fall, hand = np.array([r[2] for r in readings]), np.array([r[3] for r in readings])
    p, met, fell = task_rule(config, axis_z, head, fall, hand)
    return p, met, fell


def write_commands(actions: np.ndarray, low: np.ndarray, high: np.ndarray, ctrl: np.ndarray,
                   worlds: Sequence[mujoco.MjData]) -> np.ndarray:
    """Clip ``actions`` into ``ctrl`` and every world's controls; the worlds' start times.

    ``ctrl`` has one row per world (or a stack of such rows, in world order); ``low`` and
    ``high`` are the float64 force ranges, broadcasting against it.
    """
    # As RollEnv.step: float32 actions cast to float64 by maximum/minimum.
    np.maximum(actions, low, out=ctrl)
    np.minimum(ctrl, high, out=ctrl)
    rows = ctrl.reshape(len(worlds), -1)
    start_time = np.empty(len(worlds))
    for i, data in enumerate(worlds):
        data.ctrl[:] = rows[i]
        start_time[i] = data.time
    return start_time


def task_step(config: RollConfig, sign: float, arrays: WorldArrays, worlds: Sequence[World],
              start_time: np.ndarray, step_dt: Any) -> tuple[StepOutcome, np.ndarray, np.ndarray]:
    """After a step's physics: observe, reward and count every world; (outcome, reward, diverged).

    ``arrays`` (leading shape ``(len(worlds),)``) are updated in place: the step counts,
    observations, rho and episode sums; ``step_dt`` is the control step's length (one
    number, or one per world). :class:`~infantroll.env.roll.RollEnv`'s operations, one
    world at a time where it works on one world, so the numbers are its numbers.
    """
    n = len(worlds)
    arrays.steps[:] += 1
    effort, now = np.empty(n), np.empty(n)
    for i, world in enumerate(worlds):
        row = arrays.ctrl[i]
        effort[i] = row @ row  # one dot per world, as RollEnv sums it
        now[i] = world.data.time
        arrays.obs[i] = world.reader.fill(row)
    # infantroll.env.task.has_diverged for every world
    diverged = (now < start_time + step_dt - 1e-9) | ~np.isfinite(effort)
    rho, met, fell = world_progress(config, sign, worlds)
    arrays.hold[:] = next_hold(arrays.hold, met)
    held = arrays.hold >= config.hold_steps
    out = step_outcome(config, rho, arrays.rho, effort, diverged, arrays.steps, held=held,
                       fell=None if config.task == "roll" else fell)
    reward = out.reward
    arrays.rho[:] = rho
    arrays.divergences[:] += diverged
    arrays.episode_return[:] += reward
    np.maximum(arrays.episode_rho_max, rho, out=arrays.episode_rho_max)
    arrays.episode_terms[:] += np.stack([out.success_term, out.progress_term,
                                         out.effort_term], 1)
    return out, reward, diverged


class SharedVecEnv(VecEnv):
    """A ``VecEnv`` whose worlds are one Python object.

    An attribute or method of "world i" is this object's own, and no world is wrapped
    (episode statistics come from the object itself). The base of
    :class:`BatchedRollEnv` and of the Warp cohort's per-model views.
    """

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The attribute of this env, once per selected world."""
        return [getattr(self, attr_name)] * len(list(self._get_indices(indices)))

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set an attribute of this env (shared by every world)."""
        setattr(self, attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None,
                   **method_kwargs: Any) -> list[Any]:
        """Call a method of this env once per selected world."""
        return [getattr(self, method_name)(*method_args, **method_kwargs)
                for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper],
                       indices: VecEnvIndices = None) -> list[bool]:
        """No world is wrapped."""
        return [False] * len(list(self._get_indices(indices)))


class BatchedRollEnv(SharedVecEnv):
    """``n_envs`` rolling worlds sharing one MjModel (see the module docstring)."""

    def __init__(self, n_envs: int, config: RollConfig | None = None) -> None:
        config = RollConfig() if config is None else config
        reason = batched_support(config)
        if reason:
            raise ValueError(reason)
        if int(n_envs) != n_envs or n_envs < 1:
            raise ValueError(f"n_envs={n_envs!r} is not allowed; expected an integer >= 1")
        self.config = config
        self.render_mode = None
        self.num_envs = int(n_envs)  # VecEnv.__init__ reads attributes through get_attr
        self._rngs: list[np.random.Generator | None] = [None] * n_envs
        self._pending_ages: tuple[float, float | None] | None = None
        self._build(int(n_envs))
        low, high = self.model.actuator_forcerange.T.astype(np.float32)
        obs_dim = self.handles[0].reader.size
        super().__init__(int(n_envs),
                         gym.spaces.Box(-np.inf, np.inf, (obs_dim,), np.float32),
                         gym.spaces.Box(low=low, high=high, dtype=np.float32))
        n, nu = self.num_envs, self.model.nu
        #: The per-world arrays a step updates (see :meth:`share`).
        self.arrays = WorldArrays.zeros(n, nu, obs_dim)
        self._actions = np.zeros((n, nu), dtype=np.float32)
        self._ep_start = np.zeros(n)

    # -- model ---------------------------------------------------------------------------
    def _build(self, n: int) -> None:
        cfg = self.config
        self.model = build_model(cfg.body_age, cfg.resolved_actuation_age, **cfg.scene())
        #: Each world's ``MjData`` and :class:`World` (rebuilt with the model).
        self.worlds = [mujoco.MjData(self.model) for _ in range(n)]
        elements = task_elements(self.model)
        self.handles = [World(d, ObservationReader(self.model, d), d.body(C.PELVIS_BODY).xmat,
                              d.body(C.TORSO_BODY).xmat, elements) for d in self.worlds]
        self.frame_skip = frame_skip(cfg.ctrl_dt, self.model.opt.timestep)
        #: A control step's length in seconds.
        self.step_dt = self.frame_skip * self.model.opt.timestep
        #: Sensors are evaluated in every physics substep (a sensor delay's buffer needs
        #: each sample; :func:`~infantroll.env.task.every_substep_sensed`).
        self.every_substep = every_substep_sensed(cfg)
        #: The float64 force ranges the commands are clipped to.
        self.command_low = self.model.actuator_forcerange[:, 0].copy()
        self.command_high = self.model.actuator_forcerange[:, 1].copy()
        #: -1 for a supine start, 1 for a prone one (rho's sign, see ``roll_progress``).
        self.sign = -1.0 if cfg.start == "supine" else 1.0
        self._nstate = mujoco.mj_stateSize(self.model, STATE_SPEC)

    def set_ages(self, body_age: float, actuation_age: float | None = None) -> None:
        """Grow the body: the shared model is rebuilt after the next step (or ``reset()``).

        Call it at a rollout boundary (``GrowthCallback`` does). The next
        :meth:`step_wait` still steps the current body, then ends every world's episode
        (as a truncation, unless it succeeded on that step), rebuilds the model at the new
        ages and resets all worlds on it. Observation and action spaces stay the same
        (ages change sizes, masses and gears, not the layout or the force ranges).
        """
        new = replace(self.config, body_age=body_age, actuation_age=actuation_age)  # checks
        current = (self.config.body_age, self.config.resolved_actuation_age)
        same = (new.body_age, new.resolved_actuation_age) == current
        self._pending_ages = None if same else (new.body_age, new.resolved_actuation_age)

    def _apply_pending_ages(self) -> None:
        if self._pending_ages is None:
            return
        body, act = self._pending_ages
        self._pending_ages = None
        self.config = replace(self.config, body_age=body, actuation_age=act)
        self._build(self.num_envs)
        if self.handles[0].reader.size != self.arrays.obs.shape[1]:  # the observation space's size
            raise RuntimeError("the new body changed the observation layout")

    # -- VecEnv API --------------------------------------------------------------------
    def reset(self) -> np.ndarray:
        """Reset every world (seeded ``seed + i`` after :meth:`seed`)."""
        self._apply_pending_ages()
        for i in range(self.num_envs):
            self._reset_world(i, self._seeds[i])
        self._reset_seeds()
        self._reset_options()
        return self.arrays.obs.copy()

    @property
    def divergences(self) -> np.ndarray:
        """Steps whose physics diverged, per world (int64)."""
        return self.arrays.divergences

    def share(self, arrays: WorldArrays) -> None:
        """Keep this env's per-world arrays in ``arrays`` from now on.

        ``arrays`` are usually views of a larger batch (row ``k`` of a
        :meth:`WorldArrays.stack` of K envs' arrays), so that a caller stepping many envs
        (:class:`~infantroll.env.cohort.CohortWorlds`) computes their task step in one
        :func:`task_step` over the whole batch, while this env's resets,
        :meth:`get_state` and :meth:`set_state` keep working on its rows. Shapes and
        dtypes must be this env's; the current values are copied in.
        """
        for f in fields(WorldArrays):
            mine, theirs = getattr(self.arrays, f.name), getattr(arrays, f.name)
            if theirs.shape != mine.shape or theirs.dtype != mine.dtype:
                raise ValueError(f"shared {f.name} is {theirs.dtype} {theirs.shape}; this env "
                                 f"has {mine.dtype} {mine.shape}")
            theirs[...] = mine
        self.arrays = arrays

    def step_async(self, actions: np.ndarray) -> None:
        """Store the actions of all worlds (``(n_envs, nu)``)."""
        self._actions = np.asarray(actions, dtype=np.float32).reshape(self.arrays.ctrl.shape)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """Step every world; finished episodes are reset, their last observation kept."""
        start_time = self.begin_step()
        simulate(self.model, self.worlds, self.frame_skip, self.every_substep)
        return self.end_step(start_time)

    def begin_step(self) -> np.ndarray:
        """Clip the stored actions into every world's controls; the worlds' start times.

        :meth:`step_wait` is ``begin_step``, the physics (``simulate``), ``end_step``; a
        caller that advances the physics of many envs at once
        (:class:`~infantroll.env.cohort.CohortWorlds`) calls the two halves itself.
        """
        return write_commands(self._actions, self.command_low, self.command_high,
                              self.arrays.ctrl, self.worlds)

    def end_step(self, start_time: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """Observe, reward and reset after the physics of a step (see :meth:`begin_step`)."""
        out, reward, diverged = task_step(self.config, self.sign, self.arrays, self.handles,
                                          start_time, self.step_dt)
        truncated = out.truncated
        growing = self._pending_ages is not None
        if growing:  # every episode ends here; the next ones start on the new body
            truncated = np.logical_or(truncated, np.logical_not(out.success))
        dones = np.logical_or(out.terminated, truncated)
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(dones).tolist():
            infos[i] = self.finish_episode(i, bool(out.success[i]), bool(truncated[i]),
                                           bool(diverged[i]), reset=not growing)
        if growing:
            self._apply_pending_ages()
            for i in range(self.num_envs):
                self._reset_world(i, None)
        return self.arrays.obs.copy(), reward.astype(np.float32), dones, infos

    def finish_episode(self, i: int, success: bool, truncated: bool, diverged: bool, *,
                       reset: bool = True) -> dict[str, Any]:
        """World ``i``'s episode ended in this step: its ``info``; then reset it (``reset``).

        The keys ``Monitor``, ``DummyVecEnv`` and the training callbacks provide or read
        (see the module docstring). :meth:`end_step` calls it, and so does a caller that
        computed the step with :func:`task_step` over shared arrays (see :meth:`share`).
        """
        a = self.arrays
        info = {
            "episode": {"r": round(float(a.episode_return[i]), 6), "l": int(a.steps[i]),
                        "t": round(time.time() - self._ep_start[i], 6)},
            "episode_stats": {"rho_max": float(a.episode_rho_max[i]),
                              **{f"reward_{name}": float(v)
                                 for name, v in zip(REWARD_TERMS, a.episode_terms[i],
                                                    strict=True)}},
            "is_success": success, "diverged": diverged,
            "body_age": self.config.body_age,
            "actuation_age": self.config.resolved_actuation_age,
            "TimeLimit.truncated": truncated and not success,
            "terminal_observation": a.obs[i].copy(),
        }
        if reset:
            self._reset_world(i, None)
        return info

    def _reset_world(self, i: int, seed: int | None) -> None:
        rng = self._rngs[i]
        if seed is not None or rng is None:
            # gymnasium's own seeding, as RollEnv.reset(seed=...) does it
            rng = self._rngs[i] = seeding.np_random(seed)[0]
        data = self.worlds[i]
        reset_world(self.model, data, self.config, rng)
        self.arrays.ctrl[i] = 0.0
        self.arrays.steps[i] = 0
        self.arrays.hold[i] = 0
        world = self.handles[i]
        if self.config.task == "roll":
            self.arrays.rho[i] = roll_progress(self.sign, float(world.pelvis_xmat[6]),
                                               float(world.torso_xmat[6]))[0]
        else:
            self.arrays.rho[i] = world_progress(self.config, self.sign, [world])[0][0]
        self.arrays.obs[i] = world.reader.fill(self.arrays.ctrl[i])
        self.arrays.episode_return[i] = 0.0
        self.arrays.episode_rho_max[i] = 0.0
        self.arrays.episode_terms[i] = 0.0
        self._ep_start[i] = time.time()

    def close(self) -> None:
        """Nothing to release (no renderer, no subprocesses)."""

    def get_images(self) -> Sequence[np.ndarray | None]:
        """No rendering here: render a policy with ``RollEnv`` (``infantroll render``)."""
        return [None] * self.num_envs

    # -- exact resume --------------------------------------------------------------------
    def get_state(self) -> dict[str, Any]:
        """Everything needed to continue bit-identically: plain arrays, ints and strings.

        Each world's MuJoCo integration state (``mjSTATE_INTEGRATION``: time, qpos, qvel,
        act, warm start, controls, ...), its RNG (PCG64 state as decimal strings), step
        counter, previous rho, episode statistics, the pending reset seeds and ages.
        """
        states = np.empty((self.num_envs, self._nstate))
        for i, data in enumerate(self.worlds):
            mujoco.mj_getState(self.model, data, states[i], STATE_SPEC)
        pending = self._pending_ages
        return {
            "n_envs": self.num_envs,
            "body_age": float(self.config.body_age),
            "actuation_age": float(self.config.resolved_actuation_age),
            "mj_state": states, "ctrl": self.arrays.ctrl.copy(),
            "obs": self.arrays.obs.copy(),
            "rho": self.arrays.rho.copy(), "steps": self.arrays.steps.copy(),
            "hold": self.arrays.hold.copy(),
            "episode_return": self.arrays.episode_return.copy(),
            "episode_rho_max": self.arrays.episode_rho_max.copy(),
            "episode_terms": self.arrays.episode_terms.copy(),
            "divergences": self.divergences.copy(),
            **rng_arrays(self._rngs),
            "pending_seeds": np.array([-1 if s is None else s for s in self._seeds],
                                      dtype=np.int64),
            "pending_body_age": float("nan") if pending is None else float(pending[0]),
            "pending_actuation_age": float("nan") if pending is None or pending[1] is None
            else float(pending[1]),
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a :meth:`get_state` dict (rebuilding the model if its ages differ)."""
        if int(state["n_envs"]) != self.num_envs:
            raise ValueError(f"state has n_envs={int(state['n_envs'])}; this env has "
                             f"{self.num_envs}")
        ages = (float(state["body_age"]), float(state["actuation_age"]))
        if ages != (self.config.body_age, self.config.resolved_actuation_age):
            self._pending_ages = ages
            self._apply_pending_ages()
        mj_state = np.asarray(state["mj_state"], dtype=np.float64)
        if mj_state.shape != (self.num_envs, self._nstate):
            raise ValueError(f"state mj_state has shape {mj_state.shape}; expected "
                             f"{(self.num_envs, self._nstate)}")
        for i, data in enumerate(self.worlds):
            mujoco.mj_setState(self.model, data, mj_state[i], STATE_SPEC)
        self.arrays.ctrl[:] = state["ctrl"]
        self.arrays.obs[:] = state["obs"]
        self.arrays.rho[:] = state["rho"]
        self.arrays.steps[:] = state["steps"]
        self.arrays.hold[:] = state.get("hold", 0)  # 0 in states saved before it existed
        self.arrays.episode_return[:] = state["episode_return"]
        self.arrays.episode_rho_max[:] = state["episode_rho_max"]
        self.arrays.episode_terms[:] = state["episode_terms"]
        self.divergences[:] = state["divergences"]
        now = time.time()
        self._ep_start[:] = now
        self._rngs = rngs_from_arrays(state, self.num_envs)
        self._seeds = [None if int(s) < 0 else int(s) for s in state["pending_seeds"]]
        body = float(state["pending_body_age"])
        act = float(state["pending_actuation_age"])
        self._pending_ages = None if np.isnan(body) else (body, None if np.isnan(act) else act)


def rng_arrays(rngs: Sequence[np.random.Generator | None]) -> dict[str, np.ndarray]:
    """Worlds' PCG64 generators as arrays for a state file (None: not seeded yet).

    The 128-bit state and increment are decimal strings (no integer dtype holds them);
    :func:`rngs_from_arrays` restores them.
    """
    states = [None if g is None else g.bit_generator.state for g in rngs]
    return {
        "rng_seeded": np.array([r is not None for r in states]),
        "rng_state": np.array(["0" if r is None else str(r["state"]["state"])
                               for r in states]),
        "rng_inc": np.array(["0" if r is None else str(r["state"]["inc"]) for r in states]),
        "rng_has_uint32": np.array([0 if r is None else r["has_uint32"] for r in states]),
        "rng_uinteger": np.array([0 if r is None else r["uinteger"] for r in states],
                                 dtype=np.int64),
    }


def rngs_from_arrays(state: dict[str, Any], n: int) -> list[np.random.Generator | None]:
    """The ``n`` generators :func:`rng_arrays` saved into ``state``."""
    out: list[np.random.Generator | None] = []
    for i in range(n):
        if not bool(state["rng_seeded"][i]):
            out.append(None)
            continue
        rng = np.random.Generator(np.random.PCG64())
        rng.bit_generator.state = {
            "bit_generator": "PCG64",
            "state": {"state": int(state["rng_state"][i]), "inc": int(state["rng_inc"][i])},
            "has_uint32": int(state["rng_has_uint32"][i]),
            "uinteger": int(state["rng_uinteger"][i])}
        out.append(rng)
    return out
