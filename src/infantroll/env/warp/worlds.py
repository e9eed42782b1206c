"""A cohort's rolling worlds in MuJoCo Warp (see :mod:`infantroll.env.warp`).

:class:`WarpWorlds`: K models x N worlds stepped on one device, with the interface of
:class:`~infantroll.env.cohort.CohortWorlds` (:class:`infantroll.env.worlds.Worlds`);
:class:`ModelWorlds`: one model's worlds as the SB3 ``VecEnv`` its PPO object is built on.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium.utils import seeding

from infantroll.env.batched import (
    SharedVecEnv,
    batched_support,
    rng_arrays,
    rngs_from_arrays,
)
from infantroll.env.config import RollConfig
from infantroll.env.task import REWARD_TERMS, roll_progress, step_outcome
from infantroll.env.warp import pool
from infantroll.env.warp.body import (
    FATAL_OVERFLOW,
    STATE_FIELDS,
    Body,
    check_overflow,
    make_bodies,
    put,
    read_state,
    run_steps,
    write_state,
)
from infantroll.env.warp.ready import (
    WarpUnavailable,
    check_versions,
    check_warp_device,
    load_warp,
    quiet_warp,
)
from infantroll.env.warp.task import (
    add_task_constants,
    body_axes,
    body_obs,
    task_settings,
    task_support,
)
from infantroll.torchutil import host


class WarpWorlds:
    """K models x N rolling worlds in MuJoCo Warp (see the module docstring).

    ``configs`` holds one :class:`RollConfig` per model; world ``i`` of model ``k`` is
    seeded ``seeds[k] + i`` at the first :meth:`reset` after :meth:`seed`.
    """

    def __init__(self, configs: Sequence[RollConfig], n_envs: int, device: str = "cuda"
                 ) -> None:
        wp, mjw = load_warp()
        check_versions()  # before put_model, which fails deep inside on a mismatched pair
        if not configs:
            raise ValueError("WarpWorlds needs at least one model's RollConfig")
        if isinstance(n_envs, bool) or int(n_envs) != n_envs or n_envs < 1:
            raise ValueError(f"n_envs={n_envs!r} is not allowed; expected an integer >= 1")
        for cfg in configs:
            reason = batched_support(cfg)
            if reason:
                raise ValueError(f"ppo.backend='warp': {reason}")
            reason = task_support(cfg)
            if reason:
                raise ValueError(reason)
        check_warp_device(device)
        quiet_warp(wp)
        wp.init()
        try:
            self.wp_device = wp.get_device(device)
        except (RuntimeError, ValueError) as err:
            raise WarpUnavailable(f"ppo.warp_device={device!r}: Warp finds no such device "
                                  f"here ({err}); use ppo.warp_device=cpu without a GPU"
                                  ) from None
        if device.startswith("cuda") and not self.wp_device.is_cuda:
            raise WarpUnavailable(f"ppo.warp_device={device!r}: Warp finds no CUDA device "
                                  "here")
        self.device = torch.device(wp.device_to_torch(self.wp_device))
        self.configs = list(configs)
        self.num_models, self.num_envs = len(configs), int(n_envs)
        self._bodies = make_bodies(self.configs)
        #: Model k's (body index, slot among that body's models).
        self._where = {k: (b, body.members.index(k)) for b, body in enumerate(self._bodies)
                       for k in body.members}
        first = self._bodies[0]
        self.nu = first.model.nu
        self.obs_dim = first.reader.size
        self.obs_layout = first.reader.layout
        for body in self._bodies:
            if body.reader.size != self.obs_dim or body.model.nu != self.nu:
                raise ValueError("every model of a cohort needs the same observation and "
                                 "action sizes")
        self.action_low = first.model.actuator_forcerange[:, 0].astype(np.float32)
        self.action_high = first.model.actuator_forcerange[:, 1].astype(np.float32)
        #: One world's spaces (the same for every model), as CohortWorlds has them.
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (self.obs_dim,), np.float32)
        self.action_space = gym.spaces.Box(self.action_low, self.action_high, dtype=np.float32)
        with wp.ScopedDevice(self.wp_device):
            for body in self._bodies:
                put(body, self.num_envs, wp, mjw)
                pool.prepare(body, len(body.members) * self.num_envs)
        self._init_task_tensors()
        self._rngs: list[list[np.random.Generator | None]] = [
            [None] * self.num_envs for _ in configs]
        self._seeds: list[int | None] = [None] * self.num_models
        self.divergences = np.zeros((self.num_models, self.num_envs), dtype=np.int64)
        #: Model ``k``'s worlds as an SB3 VecEnv (what its PPO object is built on).
        self.envs = [ModelWorlds(self, k) for k in range(self.num_models)]

    # -- construction ------------------------------------------------------------------
    def _init_task_tensors(self) -> None:
        """Per-model task constants as (K, 1) float64 tensors, and the world buffers."""
        dev, k, n = self.device, self.num_models, self.num_envs
        self._sign, self._task = task_settings(self.configs, dev)
        self._obs = torch.zeros((k, n, self.obs_dim), dtype=torch.float32, device=dev)
        self._ctrl = torch.zeros((k, n, self.nu), dtype=torch.float32, device=dev)
        self._rho = torch.zeros((k, n), dtype=torch.float64, device=dev)
        self._steps = torch.zeros((k, n), dtype=torch.int64, device=dev)
        self._ep_return = torch.zeros((k, n), dtype=torch.float64, device=dev)
        self._ep_rho_max = torch.zeros((k, n), dtype=torch.float64, device=dev)
        self._ep_terms = torch.zeros((k, n, len(REWARD_TERMS)), dtype=torch.float64, device=dev)
        self._ep_start = np.zeros((k, n))
        self._low = torch.as_tensor(self.action_low, device=dev)
        self._high = torch.as_tensor(self.action_high, device=dev)
        for body in self._bodies:
            add_task_constants(body, self._sign, n, dev)

    # -- public API ----------------------------------------------------------------------
    def seed(self, seeds: Sequence[int | None]) -> None:
        """Seed model ``k``'s worlds ``seeds[k] + i`` at the next :meth:`reset`."""
        if len(seeds) != self.num_models:
            raise ValueError(f"got {len(seeds)} seeds for {self.num_models} models")
        self._seeds = list(seeds)

    def set_ages(self, body_age: float, actuation_age: float | None = None) -> None:
        """Growth is not implemented by the Warp backend."""
        raise NotImplementedError("ppo.backend='warp' does not implement growth "
                                  "(a body that changes age during training)")

    def reset(self) -> torch.Tensor:
        """Reset every world (seeded after :meth:`seed`); observations (K, N, obs).

        Draws and settles every world's first start, which the worlds take, then fills the
        pool with their second.
        """
        for k in range(self.num_models):
            seed = self._seeds[k]
            for i in range(self.num_envs):
                if seed is not None or self._rngs[k][i] is None:
                    self._rngs[k][i] = seeding.np_random(None if seed is None else seed + i)[0]
        for body in self._bodies:
            body.fresh[:] = False
            self._refill(body)
        self._take([(k, i) for k in range(self.num_models) for i in range(self.num_envs)])
        for body in self._bodies:
            self._refill(body)
        self._seeds = [None] * self.num_models
        return self._obs.clone()

    def step(self, actions: Any) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor,
                                            list[list[dict[str, Any]]]]:
        """Step every world one control step; finished worlds are reset (see the module).

        ``actions`` (K, N, nu) is anything ``torch.as_tensor`` takes; returns observations
        (K, N, obs) float32, rewards (K, N) float32, dones (K, N) bool, and
        ``infos[k][i]`` (empty except where an episode ended).
        """
        act = torch.as_tensor(actions, dtype=torch.float32, device=self.device)
        act = act.reshape(self.num_models, self.num_envs, self.nu)
        ctrl = torch.minimum(torch.maximum(act, self._low), self._high)
        self._ctrl.copy_(ctrl)
        self._simulate()
        self._steps += 1
        ctrl64 = ctrl.double()
        effort = (ctrl64 * ctrl64).sum(-1)
        pelvis_z, torso_z, bad = self._belly_axes()
        rho: torch.Tensor = roll_progress(self._sign, pelvis_z, torso_z)[0]
        self._observe()
        # A world whose state is no longer finite anywhere the task reads it (velocities
        # and sensors as well as positions) has diverged, whatever Warp's flags say.
        diverged = (bad | ~torch.isfinite(effort) | ~torch.isfinite(rho)
                    | ~torch.isfinite(self._obs).all(-1))
        # Its rho stays the last finite one, so that no NaN reaches the episode's rho_max.
        rho = torch.where(diverged, self._rho, rho)
        out = step_outcome(self._task, rho, self._rho, effort, diverged, self._steps, xp=torch)
        success, truncated, reward = out.success, out.truncated, out.reward
        terms = torch.stack([out.success_term, out.progress_term, out.effort_term], -1)
        self._rho = rho
        self._ep_return += reward
        torch.maximum(self._ep_rho_max, rho, out=self._ep_rho_max)
        self._ep_terms += terms
        dones = success | truncated
        # The one host transfer of the step: which worlds ended, and any buffer overflow.
        overflow = torch.stack([((b.views["overflow"] & FATAL_OVERFLOW) != 0).any()
                                for b in self._bodies])
        host = torch.cat([dones.flatten(), success.flatten(), diverged.flatten(),
                          overflow]).cpu().numpy()
        check_overflow(self._bodies, host[-len(self._bodies):])
        kn = self.num_models * self.num_envs
        done_h, success_h, diverged_h = (host[j * kn:(j + 1) * kn].reshape(dones.shape)
                                         for j in range(3))
        self.divergences += diverged_h
        infos: list[list[dict[str, Any]]] = [[{} for _ in range(self.num_envs)]
                                              for _ in range(self.num_models)]
        ended = [(int(k), int(i)) for k, i in np.argwhere(done_h)]
        if ended:
            stats = self._episode_stats(ended)
            for (k, i), stat in zip(ended, stats, strict=True):
                infos[k][i] = self._episode_info(k, i, stat, bool(success_h[k, i]),
                                                 bool(diverged_h[k, i]))
            self._reset_worlds(ended)
        return self._obs.clone(), reward.float(), dones, infos

    def close(self) -> None:
        """Release the device arrays."""
        self._bodies = []

    # -- physics ---------------------------------------------------------------------------
    def _simulate(self) -> None:
        """Write the commands and run ``frame_skip`` Warp steps per body."""
        wp, mjw = load_warp()
        cuda = self.wp_device.is_cuda
        for body in self._bodies:
            idx = body.views["members"]
            body.views["ctrl"].copy_(self._ctrl[idx].reshape(-1, self.nu))
            body.views["overflow"].zero_()
        if cuda:
            torch.cuda.synchronize(self.device)  # commands written before Warp reads them
        with wp.ScopedDevice(self.wp_device):
            for body in self._bodies:
                body.graph = run_steps(body, body.wdata, body.skip, body.graph, cuda, wp, mjw)
                body.steps_run += 1
            if cuda:
                wp.synchronize_device(self.wp_device)

    def _belly_axes(self) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """World z of the pelvis and torso local x axes (K, N) float64, and BADQACC flags."""
        k, n = self.num_models, self.num_envs
        pelvis = torch.empty((k, n), dtype=torch.float64, device=self.device)
        torso = torch.empty_like(pelvis)
        bad = torch.empty((k, n), dtype=torch.bool, device=self.device)
        for body in self._bodies:
            idx, shape = body.views["members"], (len(body.members), n)
            rows = body_axes(body, body.views)
            pelvis[idx], torso[idx], bad[idx] = (r.reshape(shape) for r in rows)
        return pelvis, torso, bad

    def _observe(self) -> None:
        """Write every world's observation (ObservationReader's layout) into ``_obs``."""
        for body in self._bodies:
            obs = body_obs(body, body.views)
            self._obs[body.views["members"]] = obs.reshape(len(body.members), self.num_envs, -1)
        assert self.obs_layout["vestibular"].stop == self.obs_dim  # no touch (task_support)

    # -- resets ------------------------------------------------------------------------------
    def _body_of(self, k: int) -> tuple[Body, int]:
        b, slot = self._where[k]
        return self._bodies[b], slot

    def _rows(self, worlds: list[tuple[int, int]]) -> dict[int, list[int]]:
        """These (model, world) pairs as rows of their bodies: {body index: rows}."""
        rows: dict[int, list[int]] = {}
        for k, i in worlds:
            b, slot = self._where[k]
            rows.setdefault(b, []).append(slot * self.num_envs + i)
        return rows

    def _reset_worlds(self, worlds: list[tuple[int, int]]) -> None:
        """Start these (model, world) pairs' next episodes from their bodies' pools.

        A body whose pool row of one of them is still stale is refilled first (the world
        waits for its start); after the takes, a body with :attr:`Body.refill_at` stale
        rows is refilled.
        """
        rows = self._rows(worlds)
        for b, r in rows.items():
            body = self._bodies[b]
            if not body.fresh[r].all():
                body.sync_refills += 1
                self._refill(body)
            elif body.unsettled:
                pool.settle(body, self._bodies, self.wp_device)
        self._take(worlds)
        for b in rows:
            body = self._bodies[b]
            if np.count_nonzero(~body.fresh) >= body.refill_at:
                self._refill(body)

    def _take(self, worlds: list[tuple[int, int]]) -> None:
        """These worlds take their pool rows' starts (device copies); the rows go stale."""
        dev, n, now = self.device, self.num_envs, time.time()
        for b, r in self._rows(worlds).items():
            body = self._bodies[b]
            v, starts = body.views, body.pool_views
            assert body.pool_obs is not None and body.pool_rho is not None  # settled
            index = torch.tensor(r, device=dev)
            for name in (*STATE_FIELDS, "time"):
                v[name][index] = starts[name][index]
            v["ctrl"][index] = 0.0
            v["qfrc_applied"][index] = 0.0
            ks = torch.tensor([body.members[row // n] for row in r], device=dev)
            iis = torch.tensor([row % n for row in r], device=dev)
            self._obs[ks, iis] = body.pool_obs[index]
            self._rho[ks, iis] = body.pool_rho[index]
            body.fresh[r] = False
        ks = torch.tensor([k for k, _ in worlds], device=dev)
        iis = torch.tensor([i for _, i in worlds], device=dev)
        self._ctrl[ks, iis] = 0.0
        for name in ("_steps", "_ep_return", "_ep_rho_max", "_ep_terms"):
            getattr(self, name)[ks, iis] = 0
        for k, i in worlds:
            self._ep_start[k, i] = now

    def _refill(self, body: Body) -> None:
        """:func:`~infantroll.env.warp.pool.refill` of ``body`` from the worlds' RNGs."""
        pool.refill(body, self._bodies, self.num_envs, self._draw_start, self.wp_device)

    def _draw_start(self, k: int, i: int) -> np.ndarray:
        """World (k, i)'s next pre-settle state from its RNG (:func:`pool.draw_start`)."""
        rng = self._rngs[k][i]
        if rng is None:  # restored from worlds never reset: an unseeded RNG, as reset() gives
            rng = self._rngs[k][i] = seeding.np_random(None)[0]
        return pool.draw_start(self._bodies[self._where[k][0]], self.configs[k], rng)

    # -- episode ends --------------------------------------------------------------------
    def _episode_stats(self, ended: list[tuple[int, int]]) -> list[dict[str, Any]]:
        ks = torch.tensor([k for k, _ in ended], device=self.device)
        iis = torch.tensor([i for _, i in ended], device=self.device)
        ret = host(self._ep_return[ks, iis])
        steps = host(self._steps[ks, iis])
        rho_max = host(self._ep_rho_max[ks, iis])
        terms = host(self._ep_terms[ks, iis])
        obs = host(self._obs[ks, iis])
        return [{"r": ret[j], "l": steps[j], "rho_max": rho_max[j], "terms": terms[j],
                 "obs": obs[j]} for j in range(len(ended))]

    def _episode_info(self, k: int, i: int, stat: dict[str, Any], success: bool,
                      diverged: bool) -> dict[str, Any]:
        # The keys BatchedRollEnv gives (Monitor's, DummyVecEnv's and the callbacks').
        cfg = self.configs[k]
        # A diverged world is an episode's end, not a timeout: its state (the terminal
        # observation) is not finite, so the trainer must not bootstrap from its value.
        # A termination's value is 0: the world is reset from the pool like any other.
        truncated = not success and not diverged
        return {
            "episode": {"r": round(float(stat["r"]), 6), "l": int(stat["l"]),
                        "t": round(time.time() - self._ep_start[k, i], 6)},
            "episode_stats": {"rho_max": float(stat["rho_max"]),
                              **{f"reward_{name}": float(v)
                                 for name, v in zip(REWARD_TERMS, stat["terms"], strict=True)}},
            "is_success": success, "diverged": diverged,
            "body_age": cfg.body_age, "actuation_age": cfg.resolved_actuation_age,
            "TimeLimit.truncated": truncated,
            "terminal_observation": stat["obs"],
        }

    # -- exact resume --------------------------------------------------------------------------
    def get_state(self) -> dict[str, Any]:
        """Every model's :meth:`get_model_state`: ``{"n_models": K, "models": [...]}``."""
        return {"n_models": self.num_models,
                "models": [self.get_model_state(k) for k in range(self.num_models)]}

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a :meth:`get_state` dict of worlds with the same configs and sizes."""
        if int(state["n_models"]) != self.num_models:
            raise ValueError(f"state has {int(state['n_models'])} models; these worlds have "
                             f"{self.num_models}")
        for k, saved in enumerate(state["models"]):
            self.set_model_state(k, saved)

    def get_model_state(self, k: int) -> dict[str, Any]:
        """Model ``k``'s worlds: plain arrays, ints and strings (no pickles).

        ``physics`` is each world's ``[qpos, qvel, act, qacc_warmstart, time]`` as float32
        (Warp's precision), then the held commands, observations, counters, episode sums,
        each world's RNG (PCG64 state as decimal strings), the pending reset seed, and
        the pool: each world's next start before settling (``pool_start``, float64, the
        same layout) and whether it is still to be taken (``pool_fresh``).
        """
        body, slot = self._body_of(k)
        n = self.num_envs
        rows = slice(slot * n, (slot + 1) * n)
        return {
            "n_envs": n, "body_age": float(self.configs[k].body_age),
            "physics": read_state(body)[rows],
            "ctrl": host(self._ctrl[k]), "obs": host(self._obs[k]),
            "rho": host(self._rho[k]), "steps": host(self._steps[k]),
            "episode_return": host(self._ep_return[k]),
            "episode_rho_max": host(self._ep_rho_max[k]),
            "episode_terms": host(self._ep_terms[k]),
            "divergences": self.divergences[k].copy(),
            **rng_arrays(self._rngs[k]),
            "pending_seed": -1 if (seed := self._seeds[k]) is None else int(seed),
            "pool_start": body.presettle[rows].copy(), "pool_fresh": body.fresh[rows].copy(),
        }

    def set_model_state(self, k: int, state: dict[str, Any]) -> None:
        """Restore :meth:`get_model_state` into model ``k``'s worlds.

        The pool is settled again from the restored pre-settle states before a world next
        takes a start (fresh rows recompute their starts). A state saved before the pool
        existed has none: its rows are stale, so each world's next start is drawn from
        its restored RNG when it ends, as then.
        """
        n = self.num_envs
        if int(state["n_envs"]) != n or float(state["body_age"]) != self.configs[k].body_age:
            raise ValueError(f"state of {int(state['n_envs'])} worlds at "
                             f"{float(state['body_age'])} months; model {k} has {n} at "
                             f"{self.configs[k].body_age}")
        body, slot = self._body_of(k)
        dev = self.device
        index = torch.arange(slot * n, (slot + 1) * n, device=dev)
        write_state(body, index, np.asarray(state["physics"]))
        self._ctrl[k] = torch.as_tensor(state["ctrl"], device=dev)
        body.views["ctrl"][index] = self._ctrl[k]
        self._obs[k] = torch.as_tensor(state["obs"], device=dev)
        self._rho[k] = torch.as_tensor(state["rho"], device=dev)
        self._steps[k] = torch.as_tensor(state["steps"], device=dev)
        self._ep_return[k] = torch.as_tensor(state["episode_return"], device=dev)
        self._ep_rho_max[k] = torch.as_tensor(state["episode_rho_max"], device=dev)
        self._ep_terms[k] = torch.as_tensor(state["episode_terms"], device=dev)
        self.divergences[k] = state["divergences"]
        self._ep_start[k] = time.time()
        self._rngs[k] = rngs_from_arrays(state, n)
        seed = int(state["pending_seed"])
        self._seeds[k] = None if seed < 0 else seed
        rows = slice(slot * n, (slot + 1) * n)
        if "pool_start" in state:
            body.presettle[rows] = np.asarray(state["pool_start"], dtype=np.float64)
            body.fresh[rows] = np.asarray(state["pool_fresh"], dtype=bool)
        else:
            body.fresh[rows] = False
        body.unsettled = True


class ModelWorlds(SharedVecEnv):
    """Model ``k``'s worlds of a :class:`WarpWorlds` as an SB3 ``VecEnv``.

    What its PPO object is built on and saved with (spaces, ``num_envs``, and
    ``get_state``/``set_state`` for exact resume); the worlds are stepped through the
    :class:`WarpWorlds` only.
    """

    def __init__(self, worlds: WarpWorlds, k: int) -> None:
        self.render_mode = None
        self._worlds, self._k = worlds, k
        super().__init__(worlds.num_envs, worlds.observation_space, worlds.action_space)

    def seed(self, seed: int | None = None) -> list[int | None]:
        """Seed this model's worlds ``seed + i`` at the next reset (SB3 seeds a VecEnv so)."""
        self._worlds._seeds[self._k] = seed
        return [None if seed is None else seed + i for i in range(self.num_envs)]

    def get_state(self) -> dict[str, Any]:
        """:meth:`WarpWorlds.get_model_state` of this model."""
        return self._worlds.get_model_state(self._k)

    def set_state(self, state: dict[str, Any]) -> None:
        """:meth:`WarpWorlds.set_model_state` of this model."""
        self._worlds.set_model_state(self._k, state)

    def _refuse(self, *_: Any, **__: Any) -> Any:
        raise RuntimeError("a Warp cohort's worlds are stepped together: use WarpWorlds.step")

    reset = step_async = step_wait = _refuse

    def close(self) -> None:
        """Nothing of its own to release."""

