"""The device reset: a pool of prepared starts per body, refilled in batches.

Every body has a second ``mjw.Data`` (the pool) holding, for each of its worlds, the
settled start of that world's next episode with its observation and rho. A world that
ends takes its start by device-to-device copies and its pool row goes stale
(:meth:`~infantroll.env.warp.WarpWorlds.step`). A refill draws the stale rows' jitter
from each world's own RNG and places the lying pose on the host (:func:`draw_start`:
:func:`infantroll.env.task.reset_world`'s draws and :func:`place_lying`, in the same
order), writes every row's pre-settle state into the pool and runs the settling steps
once for the whole pool (:func:`settle`): fresh rows recompute their own start.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import torch

from infantroll.body.pose import place_lying
from infantroll.env.config import RollConfig
from infantroll.env.task import roll_progress
from infantroll.env.warp.body import (
    FATAL_OVERFLOW,
    Body,
    check_overflow,
    run_steps,
    write_state,
)
from infantroll.env.warp.ready import load_warp
from infantroll.env.warp.task import body_axes, body_obs

#: A body's pool is refilled when this fraction of its rows is stale. A refill settles the
#: whole pool (``settle_steps`` batched steps), so it costs ``settle_steps / (fraction x
#: mean episode length)`` batched steps per control step; a world whose episode is shorter
#: than about ``fraction`` x the mean ends before its next start is ready and forces a
#: refill at once. A quarter keeps both small (docs/gpu.md).
REFILL_FRACTION = 0.25


def prepare(body: Body, nworld: int) -> None:
    """An empty pool of ``nworld`` stale rows for ``body`` (see :data:`REFILL_FRACTION`)."""
    m = body.model
    body.presettle = np.zeros((nworld, m.nq + 2 * m.nv + m.na + 1))
    body.fresh = np.zeros(nworld, dtype=bool)
    body.refill_at = max(1, math.ceil(REFILL_FRACTION * nworld))


def draw_start(body: Body, config: RollConfig, rng: np.random.Generator) -> np.ndarray:
    """A world's next pre-settle state, drawn from its RNG as ``reset_world`` does.

    :func:`infantroll.env.task.reset_world` up to its settling steps: ``place_lying``
    resets the data (zero velocities, activations, warm start and time) and places the
    jittered pose; ``reset_world`` then zeroes the controls (the pool's are zero) and
    steps. The state is ``[qpos, qvel, act, qacc_warmstart, time]``.
    """
    data = body.scratch
    noise = rng.uniform(-config.hinge_noise, config.hinge_noise, body.model.njnt - 1)
    place_lying(body.model, data, config.start, noise)
    return np.concatenate([data.qpos, data.qvel, data.act, data.qacc_warmstart,
                           [data.time]])


def refill(body: Body, bodies: Sequence[Body], n_envs: int,
           draw: Callable[[int, int], np.ndarray], wp_device: Any) -> None:
    """Draw every stale row's next start and settle the whole pool; all rows fresh.

    ``draw(k, i)`` is world ``i`` of model ``k``'s next pre-settle state.
    """
    for r in np.flatnonzero(~body.fresh):
        body.presettle[r] = draw(body.members[r // n_envs], int(r % n_envs))
    settle(body, bodies, wp_device)
    body.fresh[:] = True
    body.refills += 1


def settle(body: Body, bodies: Sequence[Body], wp_device: Any) -> None:
    """Settle every pool row from its pre-settle state; observe the starts.

    ``settle_steps`` batched steps with zero controls, then each row's observation and
    rho by the same code as the worlds'. ``bodies`` are all the worlds' bodies (for the
    overflow message), ``wp_device`` the Warp device.
    """
    wp, mjw = load_warp()
    pool, cuda = body.pool_views, bool(getattr(wp_device, "is_cuda", False))
    write_state(body, slice(None), body.presettle, pool)
    pool["overflow"].zero_()
    if cuda:
        torch.cuda.synchronize(pool["qpos"].device)  # states written before Warp reads them
    with wp.ScopedDevice(wp_device):
        if not body.settle_steps:  # reset_world's start is place_lying's mj_forward
            mjw.forward(body.wmodel, body.pool)
        else:
            body.pool_graph = run_steps(body, body.pool, body.settle_steps, body.pool_graph,
                                        cuda, wp, mjw)
        if cuda:
            wp.synchronize_device(wp_device)
    hit = bool(((pool["overflow"] & FATAL_OVERFLOW) != 0).any())
    check_overflow(bodies, np.array([hit and b is body for b in bodies]), pool=True)
    body.pool_obs = body_obs(body, pool)
    pelvis, torso, _ = body_axes(body, pool)
    body.pool_rho = roll_progress(body.views["sign"], pelvis, torso)[0]
    body.unsettled = False
