"""The rolling task on the device: what the numpy worlds compute, on torch tensors.

The reward terms and flags are :func:`infantroll.env.task.step_outcome` and the roll
progress :func:`infantroll.env.task.roll_progress`, the numpy worlds' own functions, run
with ``xp=torch`` on the settings :func:`task_settings` makes. What differs is only how
the task reads a world: the belly axes from the body quaternions and the observation
from the device arrays, in :class:`~infantroll.env.observation.ObservationReader`'s
layout.
"""

from __future__ import annotations

from collections.abc import Sequence
from types import SimpleNamespace

import torch

from infantroll import constants as C
from infantroll.env.config import RollConfig
from infantroll.env.task import outcome_settings
from infantroll.env.warp.body import Body

#: RollConfig fields the CPU worlds implement but the Warp worlds do not (each only at its
#: default): MuJoCo's delay buffers and touch sensors are not ported to the device arrays.
WARP_UNSUPPORTED_FIELDS = ("motor_delay_ms", "sensor_delay_ms", "touch")


def task_support(config: RollConfig) -> str | None:
    """None if the Warp worlds implement ``config``'s task, else why not (one line).

    They compute the roll's rho and its immediate success rule (:func:`step_outcome`
    without a hold counter) on a body without delays or touch sensors
    (:data:`WARP_UNSUPPORTED_FIELDS`); the milestone tasks, a hold, the delays and touch
    need the CPU worlds.
    """
    default = RollConfig()
    changed = [name for name in WARP_UNSUPPORTED_FIELDS
               if getattr(config, name) != getattr(default, name)]
    if changed:
        return (f"ppo.backend='warp': the Warp worlds do not implement "
                f"env.{', env.'.join(changed)}; use ppo.backend='mujoco'")
    if config.task != "roll" or config.hold_s != 0:
        return (f"ppo.backend='warp' implements env.task='roll' with env.hold_s=0 only "
                f"(got env.task={config.task!r}, env.hold_s={config.hold_s!r}); use "
                "ppo.backend='mujoco'")
    return None


def task_settings(configs: Sequence[RollConfig], device: torch.device
                  ) -> tuple[torch.Tensor, SimpleNamespace]:
    """Per-model (K, 1) tensors: rho's sign (float64), and :func:`step_outcome`'s settings.

    The settings are :data:`infantroll.env.task.OUTCOME_FIELDS`, float64 (``max_steps``
    int64), so the torch step computes the numpy worlds' float64 numbers.
    """
    k = len(configs)
    sign = torch.tensor([-1.0 if c.start == "supine" else 1.0 for c in configs],
                        dtype=torch.float64, device=device).reshape(k, 1)
    settings = outcome_settings(configs, lambda values, integral: torch.tensor(
        values, dtype=torch.int64 if integral else torch.float64, device=device).reshape(k, 1))
    return sign, settings


def add_task_constants(body: Body, sign: torch.Tensor, n_envs: int,
                       device: torch.device) -> None:
    """Put what the task reads of ``body`` into ``body.views``.

    Its models' indices, the observation's gears and joint limits, the pelvis and torso
    body ids, and each row's rho sign (for the pool's start rho).
    """
    reader = body.reader
    body.views["members"] = torch.tensor(body.members, device=device)
    body.views["gear"] = torch.as_tensor(reader._gear, device=device)
    body.views["lo"] = torch.as_tensor(reader._lo, device=device)
    body.views["hi"] = torch.as_tensor(reader._hi, device=device)
    body.views["pelvis"] = torch.tensor(body.model.body(C.PELVIS_BODY).id)
    body.views["torso"] = torch.tensor(body.model.body(C.TORSO_BODY).id)
    body.views["sign"] = sign[body.views["members"]].expand(-1, n_envs).reshape(-1)


def body_axes(body: Body, views: dict[str, torch.Tensor]
              ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Per row of one body's arrays ``views`` (worlds or pool): the belly axes' world z.

    The world-z components of the pelvis and torso local x axes (float64) from their
    quaternions (``2 (x z - w y)``, as ``xmat[6]`` in :class:`RollEnv`), and whether the
    row went bad: Warp's ``BADQACC`` flag or a non-finite position.
    """
    from mujoco_warp import OverflowType

    quats = views["xquat"][:, [int(body.views["pelvis"]), int(body.views["torso"])]]
    w, x, y, z = quats.double().unbind(-1)
    axis_z = 2.0 * (x * z - w * y)  # R[2, 0] of mju_quat2Mat
    flag = (views["overflow"] & int(OverflowType.BADQACC)) != 0
    return axis_z[:, 0], axis_z[:, 1], flag | ~torch.isfinite(views["qpos"]).all(-1)


def body_obs(body: Body, views: dict[str, torch.Tensor]) -> torch.Tensor:
    """Observations (rows, obs) float32 of one body's arrays ``views`` (worlds or pool).

    :class:`~infantroll.env.observation.ObservationReader`'s layout from its index
    slices: commands, motor torques, joint-limit signals, hinge angles and velocities,
    vestibular sensors (no touch: refused by :func:`task_support`).
    """
    c, reader = body.views, body.reader
    ctrl = views["ctrl"].double()
    q = views["qpos"][:, reader._qpos].double()
    limits = torch.clamp(torch.minimum(q - c["lo"], c["hi"] - q) * (-1.0 / 0.035), min=0.0)
    return torch.cat([ctrl, c["gear"] * ctrl, limits, q,
                      views["qvel"][:, reader._qvel].double(),
                      views["sensordata"][:, reader._sensors].double()], -1).float()
