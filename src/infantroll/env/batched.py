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
from dataclasses import fields, replace
from typing import Any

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
    frame_skip,
    has_diverged,
    reset_world,
    roll_progress,
    simulate,
    step_outcome,
)

#: RollConfig fields the batched env implements. A field added later (by a new task
#: switch) is supported only at its default until it is implemented here too.
BATCHED_FIELDS = frozenset({
    "body_age", "actuation_age", "start", "alpha", "ctrl_dt", "max_steps", "settle_steps",
    "hinge_noise", "success_rho", "side_lying_rho", "progress_scale", "success_reward",
    "physics", "head_chest_contact"})


def batched_support(config: RollConfig) -> str | None:
    """None if :class:`BatchedRollEnv` implements ``config``, else why not (one line)."""
    default = RollConfig()
    changed = [f.name for f in fields(RollConfig) if f.name not in BATCHED_FIELDS
               and getattr(config, f.name) != getattr(default, f.name)]
    if changed:
        return f"the batched env does not implement env.{', env.'.join(changed)}"
    return None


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
        super().__init__(int(n_envs),
                         gym.spaces.Box(-np.inf, np.inf, (self.readers[0].size,), np.float32),
                         gym.spaces.Box(low=low, high=high, dtype=np.float32))
        n, nu = self.num_envs, self.model.nu
        self._ctrl = np.zeros((n, nu))
        self._obs = np.zeros((n, self.readers[0].size), dtype=np.float32)
        self._actions = np.zeros((n, nu), dtype=np.float32)
        self._rho = np.zeros(n)
        self._steps = np.zeros(n, dtype=np.int64)
        self._ep_return = np.zeros(n)
        self._ep_rho_max = np.zeros(n)
        self._ep_terms = np.zeros((n, len(REWARD_TERMS)))
        self._ep_start = np.zeros(n)
        self.divergences = np.zeros(n, dtype=np.int64)

    # -- model ---------------------------------------------------------------------------
    def _build(self, n: int) -> None:
        cfg = self.config
        self.model = build_model(cfg.body_age, cfg.resolved_actuation_age, **cfg.scene())
        self.worlds = [mujoco.MjData(self.model) for _ in range(n)]
        self.readers = [ObservationReader(self.model, d) for d in self.worlds]
        self.frame_skip = frame_skip(cfg.ctrl_dt, self.model.opt.timestep)
        self._step_dt = self.frame_skip * self.model.opt.timestep
        self._low = self.model.actuator_forcerange[:, 0].copy()
        self._high = self.model.actuator_forcerange[:, 1].copy()
        self._sign = -1.0 if cfg.start == "supine" else 1.0
        self._hip = [d.body(C.PELVIS_BODY).xmat for d in self.worlds]
        self._chest = [d.body(C.TORSO_BODY).xmat for d in self.worlds]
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
        if self.readers[0].size != self._obs.shape[1]:  # the observation space's size
            raise RuntimeError("the new body changed the observation layout")

    # -- VecEnv API --------------------------------------------------------------------
    def reset(self) -> np.ndarray:
        """Reset every world (seeded ``seed + i`` after :meth:`seed`)."""
        self._apply_pending_ages()
        for i in range(self.num_envs):
            self._reset_world(i, self._seeds[i])
        self._reset_seeds()
        self._reset_options()
        return self._obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        """Store the actions of all worlds (``(n_envs, nu)``)."""
        self._actions = np.asarray(actions, dtype=np.float32).reshape(self._ctrl.shape)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """Step every world; finished episodes are reset, their last observation kept."""
        start_time = self.begin_step()
        simulate(self.model, self.worlds, self.frame_skip)
        return self.end_step(start_time)

    def begin_step(self) -> np.ndarray:
        """Clip the stored actions into every world's controls; the worlds' start times.

        :meth:`step_wait` is ``begin_step``, the physics (``simulate``), ``end_step``; a
        caller that advances the physics of many envs at once
        (:class:`~infantroll.env.cohort.CohortWorlds`) calls the two halves itself.
        """
        ctrl = self._ctrl
        # As RollEnv.step: float32 actions cast to float64 by maximum/minimum.
        np.maximum(self._actions, self._low, out=ctrl)
        np.minimum(ctrl, self._high, out=ctrl)
        start_time = np.empty(self.num_envs)
        for i, data in enumerate(self.worlds):
            data.ctrl[:] = ctrl[i]
            start_time[i] = data.time
        return start_time

    def end_step(self, start_time: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """Observe, reward and reset after the physics of a step (see :meth:`begin_step`)."""
        cfg, ctrl, worlds = self.config, self._ctrl, self.worlds
        n = self.num_envs
        self._steps += 1
        effort = np.empty(n)
        diverged = np.empty(n, dtype=bool)
        pelvis_z = np.empty(n)
        torso_z = np.empty(n)
        for i, data in enumerate(worlds):
            row = ctrl[i]
            effort[i] = row @ row  # one dot per world, as RollEnv sums it
            diverged[i] = has_diverged(data.time, start_time[i], self._step_dt, effort[i])
            pelvis_z[i] = self._hip[i][6]
            torso_z[i] = self._chest[i][6]
            self._obs[i] = self.readers[i].fill(row)
        rho = roll_progress(self._sign, pelvis_z, torso_z)[0]
        out = step_outcome(cfg, rho, self._rho, effort, diverged, self._steps)
        reward = out.reward
        self._rho[:] = rho  # in place: CohortWorlds holds views of these arrays
        self.divergences += diverged
        self._ep_return += reward
        np.maximum(self._ep_rho_max, rho, out=self._ep_rho_max)
        self._ep_terms += np.stack([out.success_term, out.progress_term, out.effort_term], 1)
        truncated = out.truncated
        growing = self._pending_ages is not None
        if growing:  # every episode ends here; the next ones start on the new body
            truncated = np.logical_or(truncated, np.logical_not(out.success))
        dones = np.logical_or(out.success, truncated)
        infos: list[dict[str, Any]] = [{} for _ in range(n)]
        for i in np.flatnonzero(dones).tolist():
            infos[i] = self._episode_info(i, bool(out.success[i]), bool(truncated[i]),
                                          bool(diverged[i]))
            if not growing:
                self._reset_world(i, None)
        if growing:
            self._apply_pending_ages()
            for i in range(n):
                self._reset_world(i, None)
        return self._obs.copy(), reward.astype(np.float32), dones, infos

    def _episode_info(self, i: int, success: bool, truncated: bool,
                      diverged: bool) -> dict[str, Any]:
        # The keys Monitor, DummyVecEnv and EpisodeMetricsCallback provide or read.
        return {
            "episode": {"r": round(float(self._ep_return[i]), 6), "l": int(self._steps[i]),
                        "t": round(time.time() - self._ep_start[i], 6)},
            "episode_stats": {"rho_max": float(self._ep_rho_max[i]),
                              **{f"reward_{name}": float(v)
                                 for name, v in zip(REWARD_TERMS, self._ep_terms[i], strict=True)}},
            "is_success": success, "diverged": diverged,
            "body_age": self.config.body_age,
            "actuation_age": self.config.resolved_actuation_age,
            "TimeLimit.truncated": truncated and not success,
            "terminal_observation": self._obs[i].copy(),
        }

    def _reset_world(self, i: int, seed: int | None) -> None:
        rng = self._rngs[i]
        if seed is not None or rng is None:
            # gymnasium's own seeding, as RollEnv.reset(seed=...) does it
            rng = self._rngs[i] = seeding.np_random(seed)[0]
        data = self.worlds[i]
        reset_world(self.model, data, self.config, rng)
        self._ctrl[i] = 0.0
        self._steps[i] = 0
        self._rho[i] = roll_progress(self._sign, float(self._hip[i][6]),
                                     float(self._chest[i][6]))[0]
        self._obs[i] = self.readers[i].fill(self._ctrl[i])
        self._ep_return[i] = 0.0
        self._ep_rho_max[i] = 0.0
        self._ep_terms[i] = 0.0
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
            "mj_state": states, "ctrl": self._ctrl.copy(), "obs": self._obs.copy(),
            "rho": self._rho.copy(), "steps": self._steps.copy(),
            "episode_return": self._ep_return.copy(),
            "episode_rho_max": self._ep_rho_max.copy(),
            "episode_terms": self._ep_terms.copy(),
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
        self._ctrl[:] = state["ctrl"]
        self._obs[:] = state["obs"]
        self._rho[:] = state["rho"]
        self._steps[:] = state["steps"]
        self._ep_return[:] = state["episode_return"]
        self._ep_rho_max[:] = state["episode_rho_max"]
        self._ep_terms[:] = state["episode_terms"]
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
