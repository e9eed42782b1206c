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
    flags are :func:`infantroll.env.task.step_outcome`'s formulas in torch; the observation
    is :class:`~infantroll.env.observation.ObservationReader`'s layout, built from the
    same index slices.
Reset
    A finished world is reset by :func:`infantroll.env.task.reset_world` on CPU MuJoCo (the
    jitter from the world's own RNG, seeded as ``BatchedRollEnv`` seeds it, then the settling
    steps), and its integration state is copied to the device: the starts are bit for bit
    those of :class:`RollEnv` under the same seed. This is the one host-side part of the
    step (a few worlds per step, each ``settle_steps`` CPU physics steps, spread over a
    pool of threads: one per usable core by default).
Divergence
    Warp does not reset a world that blew up; a world whose ``qacc`` went bad (Warp's
    ``BADQACC`` flag) or whose command was not finite is truncated with zero reward terms,
    as ``RollEnv`` does after MuJoCo's own reset.
Buffers
    ``nconmax`` and ``njmax`` are sized from the model (:func:`buffer_sizes`); a contact or
    constraint overflow after a step raises with the sizes to raise.

Limits: float32 physics (see docs/gpu.md for the tolerances against CPU MuJoCo), only the
settings :func:`infantroll.env.batched.batched_support` accepts, no growth, no sensor or
motor delays, no touch.
"""

from __future__ import annotations

import importlib.util
import os
import time
import warnings
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
import torch
from gymnasium.utils import seeding

from infantroll import constants as C
from infantroll.body import build_model
from infantroll.env.batched import SharedVecEnv, batched_support
from infantroll.env.config import RollConfig
from infantroll.env.observation import ObservationReader
from infantroll.env.task import REWARD_TERMS, frame_skip, reset_world, roll_progress

#: How to get the optional extra; every "not installed" error names it.
INSTALL_HINT = 'pip install -e ".[gpu]"'
#: Devices ``ppo.warp_device`` accepts: ``cpu``, ``cuda`` or ``cuda:N``.
WARP_DEVICE_HELP = '"cuda", "cuda:N" or "cpu"'
#: Contacts allowed per infant geom (MuJoCo makes up to 4 for a box or cylinder on a plane).
CONTACTS_PER_GEOM = 4
#: Warp's overflow bits (``mjw.OverflowType``) that mean lost contacts or constraints:
#: NEFC, NJMAX_NNZ, BROADPHASE, NARROWPHASE, CCD and NVMAX. Solver iteration limits
#: (ITERATIONS, LS_ITERATIONS) are not errors, as in CPU MuJoCo.
_FATAL = (1 << 0) | (1 << 1) | (1 << 2) | (1 << 3) | (1 << 4) | (1 << 7)


def check_warp_device(device: str) -> str:
    """Return ``device`` or raise naming the allowed forms."""
    ok = isinstance(device, str) and (
        device in ("cpu", "cuda")
        or (device.startswith("cuda:") and device[5:].isdigit()))
    if not ok:
        raise ValueError(f"ppo.warp_device={device!r} is not allowed; expected "
                         f"{WARP_DEVICE_HELP}")
    return device


def warp_available() -> bool:
    """True if the ``gpu`` extra (``warp-lang`` and ``mujoco-warp``) is installed."""
    return all(importlib.util.find_spec(m) is not None for m in ("warp", "mujoco_warp"))


def require_warp() -> None:
    """Raise one line naming the install command if the ``gpu`` extra is missing."""
    if not warp_available():
        raise RuntimeError("ppo.backend='warp' needs MuJoCo Warp, which is not installed; "
                           f"run: {INSTALL_HINT}")


def buffer_sizes(model: mujoco.MjModel) -> tuple[int, int]:
    """(nconmax, njmax) per world for a lying or rolling infant, with a margin.

    Contacts: :data:`CONTACTS_PER_GEOM` for every geom that can collide plus every
    explicit pair (a lying infant has 3-9). Constraint rows: every equality row, every
    friction-loss dof and tendon, every joint and tendon limit, and each contact's rows
    (``condim`` for an elliptic cone, ``2 (condim - 1)`` for a pyramidal one).
    """
    colliding = int(np.count_nonzero((model.geom_contype != 0) | (model.geom_conaffinity != 0)))
    nconmax = CONTACTS_PER_GEOM * (colliding + model.npair)
    eq_rows = {int(mujoco.mjtEq.mjEQ_CONNECT): 3, int(mujoco.mjtEq.mjEQ_WELD): 6}
    ne = sum(eq_rows.get(int(t), 1) for t in model.eq_type)
    nf = int(np.count_nonzero(model.dof_frictionloss > 0)
             + np.count_nonzero(model.tendon_frictionloss > 0))
    nl = int(np.count_nonzero(model.jnt_limited) + np.count_nonzero(model.tendon_limited))
    condim = int(max(np.max(model.geom_condim, initial=1), np.max(model.pair_dim, initial=1)))
    rows = condim if model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC else max(1, 2 * (condim - 1))
    return nconmax, ne + nf + nl + nconmax * rows


def _host(tensor: torch.Tensor) -> np.ndarray:
    """A numpy copy (on the CPU device ``.cpu().numpy()`` would share the tensor's memory)."""
    return tensor.detach().cpu().numpy().copy()


def _quiet(wp: Any) -> None:
    """No start-up banner and no line per kernel module loaded (Warp's info logging)."""
    wp.config.quiet = True
    if hasattr(wp, "LOG_WARNING"):
        wp.config.log_level = wp.LOG_WARNING


def _warp() -> tuple[Any, Any]:
    """The optional modules ``(warp, mujoco_warp)``, or the one-line install error."""
    require_warp()
    import mujoco_warp as mjw
    import warp as wp

    return wp, mjw


@dataclass
class _Body:
    """One Warp model and its worlds: the ``n_envs`` worlds of each model in ``members``."""

    config: RollConfig
    members: list[int]
    model: mujoco.MjModel
    scratch: mujoco.MjData
    reader: ObservationReader
    skip: int
    wmodel: Any = None
    wdata: Any = None
    spares: dict[int, tuple[mujoco.MjData, ObservationReader]] = field(default_factory=dict)
    views: dict[str, torch.Tensor] = field(default_factory=dict)
    graph: Any = None
    steps_run: int = 0

    def spare(self, thread: int) -> tuple[mujoco.MjData, ObservationReader]:
        """Reset thread ``thread``'s own scratch data of this body, and its reader."""
        if thread == 0:
            return self.scratch, self.reader
        if thread not in self.spares:
            data = mujoco.MjData(self.model)
            self.spares[thread] = (data, ObservationReader(self.model, data))
        return self.spares[thread]


class WarpWorlds:
    """K models x N rolling worlds in MuJoCo Warp (see the module docstring).

    ``configs`` holds one :class:`RollConfig` per model; world ``i`` of model ``k`` is
    seeded ``seeds[k] + i`` at the first :meth:`reset` after :meth:`seed`.
    """

    def __init__(self, configs: Sequence[RollConfig], n_envs: int, device: str = "cuda", *,
                 reset_threads: int | None = None) -> None:
        wp, mjw = _warp()
        if not configs:
            raise ValueError("WarpWorlds needs at least one model's RollConfig")
        if isinstance(n_envs, bool) or int(n_envs) != n_envs or n_envs < 1:
            raise ValueError(f"n_envs={n_envs!r} is not allowed; expected an integer >= 1")
        for cfg in configs:
            reason = batched_support(cfg)
            if reason:
                raise ValueError(f"ppo.backend='warp': {reason}")
        check_warp_device(device)
        _quiet(wp)
        wp.init()
        try:
            self.wp_device = wp.get_device(device)
        except (RuntimeError, ValueError) as err:
            raise RuntimeError(f"ppo.warp_device={device!r}: Warp finds no such device here "
                               f"({err}); use ppo.warp_device=cpu without a GPU") from None
        if device.startswith("cuda") and not self.wp_device.is_cuda:
            raise RuntimeError(f"ppo.warp_device={device!r}: Warp finds no CUDA device here")
        self.device = torch.device(wp.device_to_torch(self.wp_device))
        self.configs = list(configs)
        self.num_models, self.num_envs = len(configs), int(n_envs)
        self._bodies = self._make_bodies()
        #: Model k's (body index, slot among that body's models).
        self._where = {k: (b, body.members.index(k)) for b, body in enumerate(self._bodies)
                       for k in body.members}
        threads = len(os.sched_getaffinity(0)) if reset_threads is None else int(reset_threads)
        if threads < 1:
            raise ValueError(f"reset_threads={reset_threads!r} is not allowed; expected >= 1")
        #: Threads that run the CPU resets (default: the usable cores).
        self.reset_threads = threads
        self._pool: ThreadPoolExecutor | None = None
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
                self._put(body, wp, mjw)
        self._init_task_tensors()
        self._rngs: list[list[np.random.Generator | None]] = [
            [None] * self.num_envs for _ in configs]
        self._seeds: list[int | None] = [None] * self.num_models
        self.divergences = np.zeros((self.num_models, self.num_envs), dtype=np.int64)
        #: Model ``k``'s worlds as an SB3 VecEnv (what its PPO object is built on).
        self.envs = [ModelWorlds(self, k) for k in range(self.num_models)]

    # -- construction ------------------------------------------------------------------
    def _make_bodies(self) -> list[_Body]:
        bodies: dict[tuple[Any, ...], _Body] = {}
        for k, cfg in enumerate(self.configs):
            key = (cfg.body_age, cfg.resolved_actuation_age, cfg.ctrl_dt,
                   tuple(sorted(cfg.scene().items())))
            if key not in bodies:
                model = build_model(cfg.body_age, cfg.resolved_actuation_age, **cfg.scene())
                scratch = mujoco.MjData(model)
                bodies[key] = _Body(cfg, [], model, scratch, ObservationReader(model, scratch),
                                    frame_skip(cfg.ctrl_dt, model.opt.timestep))
            bodies[key].members.append(k)
        return list(bodies.values())

    def _put(self, body: _Body, wp: Any, mjw: Any) -> None:
        nconmax, njmax = buffer_sizes(body.model)
        body.wmodel = mjw.put_model(body.model)
        nworld = len(body.members) * self.num_envs
        body.wdata = mjw.put_data(body.model, body.scratch, nworld=nworld, nconmax=nconmax,
                                  njmax=njmax)
        names = ("qpos", "qvel", "act", "qacc_warmstart", "ctrl", "time", "sensordata",
                 "xquat", "overflow", "qfrc_applied")
        body.views = {n: wp.to_torch(getattr(body.wdata, n)) for n in names}
        body.views["nconmax"] = torch.tensor(nconmax)
        body.views["njmax"] = torch.tensor(njmax)

    def _init_task_tensors(self) -> None:
        """Per-model task constants as (K, 1) float64 tensors, and the world buffers."""
        dev, k, n = self.device, self.num_models, self.num_envs

        def per_model(values: list[float]) -> torch.Tensor:
            return torch.tensor(values, dtype=torch.float64, device=dev).reshape(k, 1)

        cfgs = self.configs
        self._sign = per_model([-1.0 if c.start == "supine" else 1.0 for c in cfgs])
        self._alpha = per_model([c.alpha for c in cfgs])
        self._success_rho = per_model([c.success_rho for c in cfgs])
        self._progress_scale = per_model([c.progress_scale for c in cfgs])
        self._success_reward = per_model([c.success_reward for c in cfgs])
        self._max_steps = torch.tensor([c.max_steps for c in cfgs], device=dev).reshape(k, 1)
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
            reader = body.reader
            body.views["members"] = torch.tensor(body.members, device=dev)
            body.views["gear"] = torch.as_tensor(reader._gear, device=dev)
            body.views["lo"] = torch.as_tensor(reader._lo, device=dev)
            body.views["hi"] = torch.as_tensor(reader._hi, device=dev)
            body.views["pelvis"] = torch.tensor(body.model.body(C.PELVIS_BODY).id)
            body.views["torso"] = torch.tensor(body.model.body(C.TORSO_BODY).id)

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
        """Reset every world (seeded after :meth:`seed`); observations (K, N, obs)."""
        worlds = [(k, i) for k in range(self.num_models) for i in range(self.num_envs)]
        seeds = [None if (s := self._seeds[k]) is None else s + i for k, i in worlds]
        self._reset_worlds(worlds, seeds)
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
        diverged = bad | ~torch.isfinite(effort)
        rho: torch.Tensor = roll_progress(self._sign, pelvis_z, torso_z)[0]  # type: ignore[arg-type]
        success, truncated, terms = self._outcome(rho, effort, diverged)
        reward = terms[..., 0] + terms[..., 1] + terms[..., 2]
        self._rho = rho
        self._ep_return += reward
        torch.maximum(self._ep_rho_max, rho, out=self._ep_rho_max)
        self._ep_terms += terms
        self._observe()
        dones = success | truncated
        # The one host transfer of the step: which worlds ended, and any buffer overflow.
        overflow = torch.stack([((b.views["overflow"] & _FATAL) != 0).any()
                                for b in self._bodies])
        host = torch.cat([dones.flatten(), success.flatten(), diverged.flatten(),
                          overflow]).cpu().numpy()
        self._check_overflow(host[-len(self._bodies):])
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
            self._reset_worlds(ended, [None] * len(ended))
        return self._obs.clone(), reward.float(), dones, infos

    def close(self) -> None:
        """Stop the reset threads and release the device arrays."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None
        self._bodies = []

    # -- physics ---------------------------------------------------------------------------
    def _simulate(self) -> None:
        """Write the commands and run ``frame_skip`` Warp steps per body."""
        wp, mjw = _warp()
        cuda = self.wp_device.is_cuda
        for body in self._bodies:
            idx = body.views["members"]
            body.views["ctrl"].copy_(self._ctrl[idx].reshape(-1, self.nu))
            body.views["overflow"].zero_()
        if cuda:
            torch.cuda.synchronize(self.device)  # commands written before Warp reads them
        with wp.ScopedDevice(self.wp_device):
            for body in self._bodies:
                if body.graph:
                    wp.capture_launch(body.graph)
                else:
                    for _ in range(body.skip):
                        mjw.step(body.wmodel, body.wdata)
                    if cuda and body.graph is None:  # kernels compiled: capture the step
                        body.graph = self._capture(body, wp, mjw)
                body.steps_run += 1
            if cuda:
                wp.synchronize_device(self.wp_device)

    @staticmethod
    def _capture(body: _Body, wp: Any, mjw: Any) -> Any:
        """A CUDA graph of one control step, or False (direct launches) if capture fails."""
        try:
            with wp.ScopedCapture() as capture:
                for _ in range(body.skip):
                    mjw.step(body.wmodel, body.wdata)
        except Exception as err:  # noqa: BLE001 - any capture failure: run uncaptured
            warnings.warn(f"MuJoCo Warp: CUDA graph capture failed ({err}); launching the "
                          "kernels one by one (slower)", stacklevel=3)
            return False
        return capture.graph

    def _check_overflow(self, overflowed: np.ndarray) -> None:
        """Raise one line if a contact or constraint buffer overflowed in the last step."""
        from mujoco_warp import OverflowType

        for body, hit in zip(self._bodies, overflowed, strict=True):
            if hit:
                bits = int(np.bitwise_or.reduce(body.views["overflow"].cpu().numpy()))
                raise RuntimeError(
                    f"MuJoCo Warp buffer overflow ({OverflowType(bits & _FATAL)!r}) at body "
                    f"age {body.config.body_age}: nconmax={int(body.views['nconmax'])}, "
                    f"njmax={int(body.views['njmax'])} per world are too small; raise "
                    "infantroll.env.warp.CONTACTS_PER_GEOM")

    def _belly_axes(self) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """World z of the pelvis and torso local x axes (K, N) float64, and BADQACC flags."""
        from mujoco_warp import OverflowType

        k, n = self.num_models, self.num_envs
        pelvis = torch.empty((k, n), dtype=torch.float64, device=self.device)
        torso = torch.empty_like(pelvis)
        bad = torch.empty((k, n), dtype=torch.bool, device=self.device)
        for body in self._bodies:
            v, idx = body.views, body.views["members"]
            quats = v["xquat"][:, [int(v["pelvis"]), int(v["torso"])]].double()
            w, x, y, z = quats.unbind(-1)
            axis_z = 2.0 * (x * z - w * y)  # R[2, 0] of mju_quat2Mat
            pelvis[idx] = axis_z[:, 0].reshape(len(body.members), n)
            torso[idx] = axis_z[:, 1].reshape(len(body.members), n)
            flag = (v["overflow"] & int(OverflowType.BADQACC)) != 0
            finite = torch.isfinite(v["qpos"]).all(-1)
            bad[idx] = (flag | ~finite).reshape(len(body.members), n)
        return pelvis, torso, bad

    def _outcome(self, rho: torch.Tensor, effort: torch.Tensor, diverged: torch.Tensor
                 ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """:func:`infantroll.env.task.step_outcome` in torch: success, truncated, terms."""
        success = (rho >= self._success_rho) & ~diverged
        truncated = diverged | ((self._steps >= self._max_steps) & ~success)
        zero = torch.zeros_like(rho)
        terms = torch.stack([
            torch.where(success, self._success_reward.expand_as(rho), zero),
            torch.where(success | diverged, zero, self._progress_scale * (rho - self._rho)),
            torch.where(diverged, zero, -self._alpha * effort)], -1)
        return success, truncated, terms

    def _observe(self) -> None:
        """Write every world's observation (ObservationReader's layout) into ``_obs``."""
        lay = self.obs_layout
        for body in self._bodies:
            v, idx = body.views, body.views["members"]
            reader = body.reader
            ctrl = v["ctrl"].double()
            q = v["qpos"][:, reader._qpos].double()
            limits = torch.clamp(torch.minimum(q - v["lo"], v["hi"] - q)
                                 * (-1.0 / 0.035), min=0.0)
            obs = torch.cat([ctrl, v["gear"] * ctrl, limits, q,
                             v["qvel"][:, reader._qvel].double(),
                             v["sensordata"][:, reader._sensors].double()], -1)
            self._obs[idx] = obs.float().reshape(len(body.members), self.num_envs, -1)
        assert lay["vestibular"].stop == self.obs_dim  # no touch block (refused above)

    # -- resets ------------------------------------------------------------------------------
    def _body_of(self, k: int) -> tuple[_Body, int]:
        b, slot = self._where[k]
        return self._bodies[b], slot

    def _reset_worlds(self, worlds: list[tuple[int, int]], seeds: list[int | None]) -> None:
        """Reset these (model, world) pairs on CPU MuJoCo and copy their state to the device.

        The resets are spread over :attr:`reset_threads` threads (``mj_step`` releases the
        GIL), thread ``t`` using its own scratch ``MjData`` of each body; every world draws
        from its own RNG, so the result does not depend on the thread count.
        """
        jobs = []
        for (k, i), seed in zip(worlds, seeds, strict=True):
            if seed is not None or self._rngs[k][i] is None:
                self._rngs[k][i] = seeding.np_random(seed)[0]
            jobs.append((k, i))
        threads = min(self.reset_threads, len(jobs))
        shares = [jobs[t::threads] for t in range(threads)]
        if threads > 1:
            if self._pool is None:
                self._pool = ThreadPoolExecutor(self.reset_threads)
            done = list(self._pool.map(self._reset_share, range(threads), shares))
        else:
            done = [self._reset_share(0, shares[0])]
        results = {world: out for share, outs in zip(shares, done, strict=True)
                   for world, out in zip(share, outs, strict=True)}
        now = time.time()
        by_body: dict[int, list[tuple[int, np.ndarray]]] = {}
        obs = np.empty((len(jobs), self.obs_dim), dtype=np.float32)
        rho = np.empty(len(jobs))
        for j, (k, i) in enumerate(jobs):
            state, obs[j], rho[j] = results[(k, i)]
            b, slot = self._where[k]
            by_body.setdefault(b, []).append((slot * self.num_envs + i, state))
            self._ep_start[k, i] = now
        for b, rows in by_body.items():
            index = torch.tensor([r for r, _ in rows], device=self.device)
            self._write_state(self._bodies[b], index, np.stack([s for _, s in rows]))
        ks = torch.tensor([k for k, _ in jobs], device=self.device)
        iis = torch.tensor([i for _, i in jobs], device=self.device)
        self._obs[ks, iis] = torch.as_tensor(obs, device=self.device)
        self._rho[ks, iis] = torch.as_tensor(rho, device=self.device)
        self._ctrl[ks, iis] = 0.0
        for name in ("_steps", "_ep_return", "_ep_rho_max", "_ep_terms"):
            getattr(self, name)[ks, iis] = 0

    def _reset_share(self, thread: int, share: list[tuple[int, int]]
                     ) -> list[tuple[np.ndarray, np.ndarray, float]]:
        """Reset one thread's worlds: (integration state, observation, rho) of each."""
        out = []
        zero = np.zeros(self.nu)
        for k, i in share:
            body = self._bodies[self._where[k][0]]
            data, reader = body.spare(thread)
            cfg = self.configs[k]
            rng = self._rngs[k][i]
            assert rng is not None  # seeded by _reset_worlds
            reset_world(body.model, data, cfg, rng)
            sign = -1.0 if cfg.start == "supine" else 1.0
            rho = roll_progress(sign, float(data.body(C.PELVIS_BODY).xmat[6]),
                                float(data.body(C.TORSO_BODY).xmat[6]))[0]
            state = np.concatenate([data.qpos, data.qvel, data.act, data.qacc_warmstart,
                                    [data.time]])
            out.append((state, reader.fill(zero).copy(), rho))
        return out

    def _write_state(self, body: _Body, index: torch.Tensor, state: np.ndarray) -> None:
        """Copy integration states ``[qpos, qvel, act, qacc_warmstart, time]`` into worlds."""
        m, v = body.model, body.views
        values = torch.as_tensor(state, dtype=torch.float32, device=self.device)
        start = 0
        for name, size in (("qpos", m.nq), ("qvel", m.nv), ("act", m.na),
                           ("qacc_warmstart", m.nv)):
            if size:
                v[name][index] = values[:, start:start + size]
            start += size
        v["time"][index] = values[:, start]
        v["ctrl"][index] = 0.0
        v["qfrc_applied"][index] = 0.0

    def _read_state(self, body: _Body) -> np.ndarray:
        v = body.views
        parts = [v["qpos"], v["qvel"], v["act"], v["qacc_warmstart"], v["time"][:, None]]
        return _host(torch.cat([p.reshape(p.shape[0], -1) for p in parts], -1))

    # -- episode ends --------------------------------------------------------------------
    def _episode_stats(self, ended: list[tuple[int, int]]) -> list[dict[str, Any]]:
        ks = torch.tensor([k for k, _ in ended], device=self.device)
        iis = torch.tensor([i for _, i in ended], device=self.device)
        ret = _host(self._ep_return[ks, iis])
        steps = _host(self._steps[ks, iis])
        rho_max = _host(self._ep_rho_max[ks, iis])
        terms = _host(self._ep_terms[ks, iis])
        obs = _host(self._obs[ks, iis])
        return [{"r": ret[j], "l": steps[j], "rho_max": rho_max[j], "terms": terms[j],
                 "obs": obs[j]} for j in range(len(ended))]

    def _episode_info(self, k: int, i: int, stat: dict[str, Any], success: bool,
                      diverged: bool) -> dict[str, Any]:
        # The keys BatchedRollEnv gives (Monitor's, DummyVecEnv's and the callbacks').
        cfg = self.configs[k]
        truncated = not success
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
        each world's RNG (PCG64 state as decimal strings) and the pending reset seed.
        """
        body, slot = self._body_of(k)
        n = self.num_envs
        rows = slice(slot * n, (slot + 1) * n)
        rngs = [None if g is None else g.bit_generator.state for g in self._rngs[k]]
        return {
            "n_envs": n, "body_age": float(self.configs[k].body_age),
            "physics": self._read_state(body)[rows],
            "ctrl": _host(self._ctrl[k]), "obs": _host(self._obs[k]),
            "rho": _host(self._rho[k]), "steps": _host(self._steps[k]),
            "episode_return": _host(self._ep_return[k]),
            "episode_rho_max": _host(self._ep_rho_max[k]),
            "episode_terms": _host(self._ep_terms[k]),
            "divergences": self.divergences[k].copy(),
            "rng_seeded": np.array([r is not None for r in rngs]),
            "rng_state": np.array(["0" if r is None else str(r["state"]["state"])
                                   for r in rngs]),
            "rng_inc": np.array(["0" if r is None else str(r["state"]["inc"]) for r in rngs]),
            "rng_has_uint32": np.array([0 if r is None else r["has_uint32"] for r in rngs]),
            "rng_uinteger": np.array([0 if r is None else r["uinteger"] for r in rngs],
                                     dtype=np.int64),
            "pending_seed": -1 if (seed := self._seeds[k]) is None else int(seed),
        }

    def set_model_state(self, k: int, state: dict[str, Any]) -> None:
        """Restore :meth:`get_model_state` into model ``k``'s worlds."""
        n = self.num_envs
        if int(state["n_envs"]) != n or float(state["body_age"]) != self.configs[k].body_age:
            raise ValueError(f"state of {int(state['n_envs'])} worlds at "
                             f"{float(state['body_age'])} months; model {k} has {n} at "
                             f"{self.configs[k].body_age}")
        body, slot = self._body_of(k)
        dev = self.device
        index = torch.arange(slot * n, (slot + 1) * n, device=dev)
        self._write_state(body, index, np.asarray(state["physics"]))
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
        for i in range(n):
            if not bool(state["rng_seeded"][i]):
                self._rngs[k][i] = None
                continue
            rng = np.random.Generator(np.random.PCG64())
            rng.bit_generator.state = {
                "bit_generator": "PCG64",
                "state": {"state": int(state["rng_state"][i]), "inc": int(state["rng_inc"][i])},
                "has_uint32": int(state["rng_has_uint32"][i]),
                "uinteger": int(state["rng_uinteger"][i])}
            self._rngs[k][i] = rng
        seed = int(state["pending_seed"])
        self._seeds[k] = None if seed < 0 else seed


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

