"""One body on the device: a Warp model, its worlds' and its pool's arrays, their physics.

Every model of a cohort with the same body (body age, actuation age, scene, ``ctrl_dt``,
``settle_steps``) shares one :class:`Body`, which owns ``n_envs`` consecutive worlds of
its ``mjw.Data`` per model, and a second ``mjw.Data`` of as many rows, the pool of
prepared starts (:mod:`infantroll.env.warp.pool`). Here: building the bodies and their
device arrays, sizing the contact and constraint buffers, running physics steps (a
captured CUDA graph on a GPU), reporting buffer overflows, and copying integration
states in and out.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np
import torch

from infantroll.body import build_model
from infantroll.env.config import RollConfig
from infantroll.env.observation import ObservationReader
from infantroll.env.task import frame_skip
from infantroll.torchutil import host

#: Contacts allowed per infant geom (MuJoCo makes up to 4 for a box or cylinder on a plane).
CONTACTS_PER_GEOM = 4
#: Warp's overflow bits (``mjw.OverflowType``) that mean lost contacts or constraints:
#: NEFC, NJMAX_NNZ, BROADPHASE, NARROWPHASE, CCD and NVMAX. Solver iteration limits
#: (ITERATIONS, LS_ITERATIONS) are not errors, as in CPU MuJoCo.
FATAL_OVERFLOW = (1 << 0) | (1 << 1) | (1 << 2) | (1 << 3) | (1 << 4) | (1 << 7)
#: A world's integration state, in this order: what a reset writes and a checkpoint keeps.
STATE_FIELDS = ("qpos", "qvel", "act", "qacc_warmstart")
#: The ``mjw.Data`` arrays the worlds and the pool are read and written through.
_VIEWED = (*STATE_FIELDS, "ctrl", "time", "sensordata", "xquat", "overflow", "qfrc_applied")


@dataclass
class Body:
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
    #: Stale rows that trigger a refill (``REFILL_FRACTION`` of the rows, see
    #: :mod:`infantroll.env.warp.pool`).
    refill_at: int = 1
    #: True after a restore: ``presettle`` is set, the pool not yet settled from it.
    unsettled: bool = False
    #: Refills run, and of those the ones a world waited for (its row was stale).
    refills: int = 0
    sync_refills: int = 0


def make_bodies(configs: Sequence[RollConfig]) -> list[Body]:
    """One :class:`Body` per distinct body among ``configs``; ``members`` the models on it."""
    bodies: dict[tuple[Any, ...], Body] = {}
    for k, cfg in enumerate(configs):
        # settle_steps too: a body's pool is settled in one batch of that many steps
        key = (cfg.body_age, cfg.resolved_actuation_age, cfg.ctrl_dt, cfg.settle_steps,
               tuple(sorted(cfg.scene().items())))
        if key not in bodies:
            model = build_model(cfg.body_age, cfg.resolved_actuation_age, **cfg.scene())
            scratch = mujoco.MjData(model)
            bodies[key] = Body(cfg, [], model, scratch, ObservationReader(model, scratch),
                               frame_skip(cfg.ctrl_dt, model.opt.timestep),
                               cfg.settle_steps)
        bodies[key].members.append(k)
    return list(bodies.values())


def put(body: Body, n_envs: int, wp: Any, mjw: Any) -> None:
    """Put ``body``'s model and its worlds' and pool's data on Warp's current device.

    ``views`` and ``pool_views`` become torch views of the arrays the step reads and
    writes; ``views`` also keeps the buffer sizes (for the overflow message).
    """
    nconmax, njmax = buffer_sizes(body.model)
    body.wmodel = mjw.put_model(body.model)
    nworld = len(body.members) * n_envs
    body.wdata, body.pool = (
        mjw.put_data(body.model, body.scratch, nworld=nworld, nconmax=nconmax, njmax=njmax)
        for _ in range(2))
    body.views = {n: wp.to_torch(getattr(body.wdata, n)) for n in _VIEWED}
    body.pool_views = {n: wp.to_torch(getattr(body.pool, n)) for n in _VIEWED}
    body.views["nconmax"] = torch.tensor(nconmax)
    body.views["njmax"] = torch.tensor(njmax)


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


def run_steps(body: Body, wdata: Any, steps: int, graph: Any, cuda: bool, wp: Any,
              mjw: Any) -> Any:
    """``steps`` physics steps of ``wdata`` (the worlds or the pool); the graph to reuse.

    ``graph`` is the CUDA graph of these steps from an earlier call (None: none yet;
    False: capture failed, launch directly). On a GPU (``cuda``) the first call, which
    compiles the kernels, launches them directly and then captures the graph that later
    calls replay. Call it inside ``wp.ScopedDevice`` of the body's device.
    """
    if graph:
        wp.capture_launch(graph)
        return graph
    for _ in range(steps):
        mjw.step(body.wmodel, wdata)
    if cuda and graph is None:  # kernels compiled: capture the steps
        return capture(body.wmodel, wdata, steps, wp, mjw)
    return graph


def capture(wmodel: Any, wdata: Any, steps: int, wp: Any, mjw: Any) -> Any:
    """A CUDA graph of ``steps`` physics steps, or False (direct launches) if it fails."""
    try:
        with wp.ScopedCapture() as capture:
            for _ in range(steps):
                mjw.step(wmodel, wdata)
    except Exception as err:  # noqa: BLE001 - any capture failure: run uncaptured
        warnings.warn(f"MuJoCo Warp: CUDA graph capture failed ({err}); launching the "
                      "kernels one by one (slower)", stacklevel=4)
        return False
    return capture.graph


def check_overflow(bodies: Sequence[Body], overflowed: np.ndarray, pool: bool = False) -> None:
    """Raise one line if a buffer overflowed in the last step (``pool``: the settle)."""
    from mujoco_warp import OverflowType

    for body, hit in zip(bodies, overflowed, strict=True):
        if hit:
            views = body.pool_views if pool else body.views
            bits = int(np.bitwise_or.reduce(views["overflow"].cpu().numpy()))
            raise RuntimeError(
                f"MuJoCo Warp buffer overflow ({OverflowType(bits & FATAL_OVERFLOW)!r}) at body "
                f"age {body.config.body_age}: nconmax={int(body.views['nconmax'])}, "
                f"njmax={int(body.views['njmax'])} per world are too small; raise "
                "infantroll.env.warp.body.CONTACTS_PER_GEOM")


def write_state(body: Body, index: torch.Tensor | slice, state: np.ndarray,
                 views: dict[str, torch.Tensor] | None = None) -> None:
    """Copy integration states ``[qpos, qvel, act, qacc_warmstart, time]`` into rows.

    Rows ``index`` of the worlds (or of ``views``, the pool's arrays); their controls
    and applied forces are zeroed.
    """
    m, v = body.model, body.views if views is None else views
    values = torch.as_tensor(state, dtype=torch.float32, device=v["qpos"].device)
    start = 0
    for name, size in zip(STATE_FIELDS, (m.nq, m.nv, m.na, m.nv), strict=True):
        if size:
            v[name][index] = values[:, start:start + size]
        start += size
    v["time"][index] = values[:, start]
    v["ctrl"][index] = 0.0
    v["qfrc_applied"][index] = 0.0



def read_state(body: Body) -> np.ndarray:
    """Every world's ``[qpos, qvel, act, qacc_warmstart, time]`` (float32) on the host."""
    v = body.views
    parts = [v["qpos"], v["qvel"], v["act"], v["qacc_warmstart"], v["time"][:, None]]
    return host(torch.cat([p.reshape(p.shape[0], -1) for p in parts], -1))
