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
settings :func:`infantroll.env.batched.batched_support` accepts, no growth, no sensor or
motor delays, no touch.
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import itertools
import math
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
import torch
from gymnasium.utils import seeding

from infantroll import constants as C
from infantroll.body import build_model
from infantroll.body.pose import place_lying
from infantroll.env.batched import (
    SharedVecEnv,
    batched_support,
    rng_arrays,
    rngs_from_arrays,
)
from infantroll.env.config import RollConfig
from infantroll.env.observation import ObservationReader
from infantroll.env.task import (
    REWARD_TERMS,
    frame_skip,
    outcome_settings,
    roll_progress,
    step_outcome,
)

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
#: A body's pool is refilled when this fraction of its rows is stale. A refill settles the
#: whole pool (``settle_steps`` batched steps), so it costs ``settle_steps / (fraction x
#: mean episode length)`` batched steps per control step; a world whose episode is shorter
#: than about ``fraction`` x the mean ends before its next start is ready and forces a
#: refill at once. A quarter keeps both small (docs/gpu.md).
REFILL_FRACTION = 0.25
#: A world's integration state, in this order: what a reset writes and a checkpoint keeps.
_STATE = ("qpos", "qvel", "act", "qacc_warmstart")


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
    """One Warp model and its worlds: the ``n_envs`` worlds of each model in ``members``.

    ``views`` holds the worlds' arrays and the body's constants; ``pool_views`` the arrays
    of the pool of prepared starts (row r is world r's next start), whose observations and
    rho are ``pool_obs`` and ``pool_rho``. ``presettle`` keeps every row's state before the
    settling steps (so a refill can settle all rows again) and ``fresh`` which rows are
    still to be taken.
    """

    config: RollConfig
    members: list[int]
    model: mujoco.MjModel
    scratch: mujoco.MjData
    reader: ObservationReader
    skip: int
    settle_steps: int
    wmodel: Any = None
    wdata: Any = None
    views: dict[str, torch.Tensor] = field(default_factory=dict)
    graph: Any = None
    steps_run: int = 0
    pool: Any = None
    pool_views: dict[str, torch.Tensor] = field(default_factory=dict)
    pool_graph: Any = None
    pool_obs: torch.Tensor | None = None
    pool_rho: torch.Tensor | None = None
    presettle: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    fresh: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    #: Stale rows that trigger a refill (:data:`REFILL_FRACTION` of the rows).
    refill_at: int = 1
    #: True after a restore: ``presettle`` is set, the pool not yet settled from it.
    unsettled: bool = False
    #: Refills run, and of those the ones a world waited for (its row was stale).
    refills: int = 0
    sync_refills: int = 0


class WarpWorlds:
    """K models x N rolling worlds in MuJoCo Warp (see the module docstring).

    ``configs`` holds one :class:`RollConfig` per model; world ``i`` of model ``k`` is
    seeded ``seeds[k] + i`` at the first :meth:`reset` after :meth:`seed`.
    """

    def __init__(self, configs: Sequence[RollConfig], n_envs: int, device: str = "cuda"
                 ) -> None:
        wp, mjw = _warp()
        check_versions()  # before put_model, which fails deep inside on a mismatched pair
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
            raise WarpUnavailable(f"ppo.warp_device={device!r}: Warp finds no such device "
                                  f"here ({err}); use ppo.warp_device=cpu without a GPU"
                                  ) from None
        if device.startswith("cuda") and not self.wp_device.is_cuda:
            raise WarpUnavailable(f"ppo.warp_device={device!r}: Warp finds no CUDA device "
                                  "here")
        self.device = torch.device(wp.device_to_torch(self.wp_device))
        self.configs = list(configs)
        self.num_models, self.num_envs = len(configs), int(n_envs)
        self._bodies = self._make_bodies()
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
            # settle_steps too: a body's pool is settled in one batch of that many steps
            key = (cfg.body_age, cfg.resolved_actuation_age, cfg.ctrl_dt, cfg.settle_steps,
                   tuple(sorted(cfg.scene().items())))
            if key not in bodies:
                model = build_model(cfg.body_age, cfg.resolved_actuation_age, **cfg.scene())
                scratch = mujoco.MjData(model)
                bodies[key] = _Body(cfg, [], model, scratch, ObservationReader(model, scratch),
                                    frame_skip(cfg.ctrl_dt, model.opt.timestep),
                                    cfg.settle_steps)
            bodies[key].members.append(k)
        return list(bodies.values())

    def _put(self, body: _Body, wp: Any, mjw: Any) -> None:
        nconmax, njmax = buffer_sizes(body.model)
        body.wmodel = mjw.put_model(body.model)
        nworld = len(body.members) * self.num_envs
        names = (*_STATE, "ctrl", "time", "sensordata", "xquat", "overflow", "qfrc_applied")
        body.wdata, body.pool = (
            mjw.put_data(body.model, body.scratch, nworld=nworld, nconmax=nconmax, njmax=njmax)
            for _ in range(2))
        body.views = {n: wp.to_torch(getattr(body.wdata, n)) for n in names}
        body.pool_views = {n: wp.to_torch(getattr(body.pool, n)) for n in names}
        m = body.model
        body.presettle = np.zeros((nworld, m.nq + 2 * m.nv + m.na + 1))
        body.fresh = np.zeros(nworld, dtype=bool)
        body.refill_at = max(1, math.ceil(REFILL_FRACTION * nworld))
        body.views["nconmax"] = torch.tensor(nconmax)
        body.views["njmax"] = torch.tensor(njmax)

    def _init_task_tensors(self) -> None:
        """Per-model task constants as (K, 1) float64 tensors, and the world buffers."""
        dev, k, n = self.device, self.num_models, self.num_envs

        def per_model(values: list[float]) -> torch.Tensor:
            return torch.tensor(values, dtype=torch.float64, device=dev).reshape(k, 1)

        cfgs = self.configs
        self._sign = per_model([-1.0 if c.start == "supine" else 1.0 for c in cfgs])
        self._task = outcome_settings(cfgs, lambda values, integral: torch.tensor(
            values, dtype=torch.int64 if integral else torch.float64, device=dev).reshape(k, 1))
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
            # each row's rho sign (supine or prone), for the pool's start rho
            body.views["sign"] = self._sign[body.views["members"]].expand(-1, n).reshape(-1)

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
            self._reset_worlds(ended)
        return self._obs.clone(), reward.float(), dones, infos

    def close(self) -> None:
        """Release the device arrays."""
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
                        body.graph = self._capture(body.wmodel, body.wdata, body.skip, wp, mjw)
                body.steps_run += 1
            if cuda:
                wp.synchronize_device(self.wp_device)

    @staticmethod
    def _capture(wmodel: Any, wdata: Any, steps: int, wp: Any, mjw: Any) -> Any:
        """A CUDA graph of ``steps`` physics steps, or False (direct launches) if it fails."""
        try:
            with wp.ScopedCapture() as capture:
                for _ in range(steps):
                    mjw.step(wmodel, wdata)
        except Exception as err:  # noqa: BLE001 - any capture failure: run uncaptured
            warnings.warn(f"MuJoCo Warp: CUDA graph capture failed ({err}); launching the "
                          "kernels one by one (slower)", stacklevel=3)
            return False
        return capture.graph

    def _check_overflow(self, overflowed: np.ndarray, pool: bool = False) -> None:
        """Raise one line if a buffer overflowed in the last step (``pool``: the settle)."""
        from mujoco_warp import OverflowType

        for body, hit in zip(self._bodies, overflowed, strict=True):
            if hit:
                views = body.pool_views if pool else body.views
                bits = int(np.bitwise_or.reduce(views["overflow"].cpu().numpy()))
                raise RuntimeError(
                    f"MuJoCo Warp buffer overflow ({OverflowType(bits & _FATAL)!r}) at body "
                    f"age {body.config.body_age}: nconmax={int(body.views['nconmax'])}, "
                    f"njmax={int(body.views['njmax'])} per world are too small; raise "
                    "infantroll.env.warp.CONTACTS_PER_GEOM")

    def _belly_axes(self) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """World z of the pelvis and torso local x axes (K, N) float64, and BADQACC flags."""
        k, n = self.num_models, self.num_envs
        pelvis = torch.empty((k, n), dtype=torch.float64, device=self.device)
        torso = torch.empty_like(pelvis)
        bad = torch.empty((k, n), dtype=torch.bool, device=self.device)
        for body in self._bodies:
            idx, shape = body.views["members"], (len(body.members), n)
            rows = self._body_axes(body, body.views)
            pelvis[idx], torso[idx], bad[idx] = (r.reshape(shape) for r in rows)
        return pelvis, torso, bad

    @staticmethod
    def _body_axes(body: _Body, views: dict[str, torch.Tensor]
                   ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """:meth:`_belly_axes` per row of one body's arrays ``views`` (worlds or pool)."""
        from mujoco_warp import OverflowType

        quats = views["xquat"][:, [int(body.views["pelvis"]), int(body.views["torso"])]]
        w, x, y, z = quats.double().unbind(-1)
        axis_z = 2.0 * (x * z - w * y)  # R[2, 0] of mju_quat2Mat
        flag = (views["overflow"] & int(OverflowType.BADQACC)) != 0
        return axis_z[:, 0], axis_z[:, 1], flag | ~torch.isfinite(views["qpos"]).all(-1)

    def _observe(self) -> None:
        """Write every world's observation (ObservationReader's layout) into ``_obs``."""
        for body in self._bodies:
            obs = self._body_obs(body, body.views)
            self._obs[body.views["members"]] = obs.reshape(len(body.members), self.num_envs, -1)
        assert self.obs_layout["vestibular"].stop == self.obs_dim  # no touch (refused above)

    @staticmethod
    def _body_obs(body: _Body, views: dict[str, torch.Tensor]) -> torch.Tensor:
        """Observations (rows, obs) float32 of one body's arrays ``views`` (worlds or pool)."""
        c, reader = body.views, body.reader
        ctrl = views["ctrl"].double()
        q = views["qpos"][:, reader._qpos].double()
        limits = torch.clamp(torch.minimum(q - c["lo"], c["hi"] - q) * (-1.0 / 0.035), min=0.0)
        return torch.cat([ctrl, c["gear"] * ctrl, limits, q,
                          views["qvel"][:, reader._qvel].double(),
                          views["sensordata"][:, reader._sensors].double()], -1).float()

    # -- resets ------------------------------------------------------------------------------
    def _body_of(self, k: int) -> tuple[_Body, int]:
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
        waits for its start); after the takes, a body with :attr:`_Body.refill_at` stale
        rows is refilled.
        """
        rows = self._rows(worlds)
        for b, r in rows.items():
            body = self._bodies[b]
            if not body.fresh[r].all():
                body.sync_refills += 1
                self._refill(body)
            elif body.unsettled:
                self._settle(body)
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
            v, pool = body.views, body.pool_views
            assert body.pool_obs is not None and body.pool_rho is not None  # settled
            index = torch.tensor(r, device=dev)
            for name in (*_STATE, "time"):
                v[name][index] = pool[name][index]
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

    def _refill(self, body: _Body) -> None:
        """Draw every stale row's next start and settle the whole pool; all rows fresh."""
        n = self.num_envs
        for r in np.flatnonzero(~body.fresh):
            body.presettle[r] = self._draw_start(body, body.members[r // n], int(r % n))
        self._settle(body)
        body.fresh[:] = True
        body.refills += 1

    def _draw_start(self, body: _Body, k: int, i: int) -> np.ndarray:
        """World (k, i)'s next pre-settle state, drawn from its RNG as ``reset_world`` does.

        :func:`infantroll.env.task.reset_world` up to its settling steps:
        ``place_lying`` resets the data (zero velocities, activations, warm start and time)
        and places the jittered pose; ``reset_world`` then zeroes the controls (the pool's
        are zero) and steps.
        """
        cfg, rng, data = self.configs[k], self._rngs[k][i], body.scratch
        if rng is None:  # restored from worlds never reset: an unseeded RNG, as reset() gives
            rng = self._rngs[k][i] = seeding.np_random(None)[0]
        noise = rng.uniform(-cfg.hinge_noise, cfg.hinge_noise, body.model.njnt - 1)
        place_lying(body.model, data, cfg.start, noise)
        return np.concatenate([data.qpos, data.qvel, data.act, data.qacc_warmstart,
                               [data.time]])

    def _settle(self, body: _Body) -> None:
        """Settle every pool row from its pre-settle state; observe the starts.

        ``settle_steps`` batched steps with zero controls, then each row's observation and
        rho by the same code as the worlds'.
        """
        wp, mjw = _warp()
        pool, cuda = body.pool_views, self.wp_device.is_cuda
        self._write_state(body, slice(None), body.presettle, pool)
        pool["overflow"].zero_()
        if cuda:
            torch.cuda.synchronize(self.device)  # states written before Warp reads them
        with wp.ScopedDevice(self.wp_device):
            if not body.settle_steps:  # reset_world's start is place_lying's mj_forward
                mjw.forward(body.wmodel, body.pool)
            elif body.pool_graph:
                wp.capture_launch(body.pool_graph)
            else:
                for _ in range(body.settle_steps):
                    mjw.step(body.wmodel, body.pool)
                if cuda and body.pool_graph is None:
                    body.pool_graph = self._capture(body.wmodel, body.pool, body.settle_steps,
                                                    wp, mjw)
            if cuda:
                wp.synchronize_device(self.wp_device)
        hit = bool(((pool["overflow"] & _FATAL) != 0).any())
        self._check_overflow(np.array([hit and b is body for b in self._bodies]), pool=True)
        body.pool_obs = self._body_obs(body, pool)
        pelvis, torso, _ = self._body_axes(body, pool)
        body.pool_rho = roll_progress(body.views["sign"], pelvis, torso)[0]
        body.unsettled = False

    def _write_state(self, body: _Body, index: torch.Tensor | slice, state: np.ndarray,
                     views: dict[str, torch.Tensor] | None = None) -> None:
        """Copy integration states ``[qpos, qvel, act, qacc_warmstart, time]`` into rows.

        Rows ``index`` of the worlds (or of ``views``, the pool's arrays); their controls
        and applied forces are zeroed.
        """
        m, v = body.model, body.views if views is None else views
        values = torch.as_tensor(state, dtype=torch.float32, device=self.device)
        start = 0
        for name, size in zip(_STATE, (m.nq, m.nv, m.na, m.nv), strict=True):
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
            "physics": self._read_state(body)[rows],
            "ctrl": _host(self._ctrl[k]), "obs": _host(self._obs[k]),
            "rho": _host(self._rho[k]), "steps": _host(self._steps[k]),
            "episode_return": _host(self._ep_return[k]),
            "episode_rho_max": _host(self._ep_rho_max[k]),
            "episode_terms": _host(self._ep_terms[k]),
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

