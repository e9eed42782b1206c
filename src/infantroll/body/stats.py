"""Whole-body numbers of a compiled infant: mass, height, strength per group."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import mujoco
import numpy as np

from infantroll import constants as C

#: Motor groups reported by ``infantroll body`` (prefix-free motor names).
STRENGTH_GROUPS: Mapping[str, tuple[str, ...]] = MappingProxyType({
    "trunk": ("hip_bend", "hip_twist", "hip_lean", "chest_twist", "chest_lean"),
    "neck": ("head_swivel", "head_tilt", "head_tilt_side"),
    "arms": tuple(m for m in C.MOTORS if "shoulder" in m or "elbow" in m),
    "hands": tuple(m for m in C.MOTORS if "wrist" in m or "fingers" in m),
    "legs": tuple(m for m in C.MOTORS if "hip_" in m and m.split("_")[0] in C.SIDES
                  or "knee" in m),
    "feet": tuple(m for m in C.MOTORS if "foot" in m or "toes" in m),
})


@dataclass(frozen=True)
class BodyStats:
    """Summary numbers of one model."""

    total_mass: float
    standing_height: float
    peak_torque: dict[str, float]


def standing_height(model: mujoco.MjModel) -> float:
    """Head-sphere top minus foot-box bottom (m) with every hinge at 0, standing upright."""
    data = mujoco.MjData(model)
    data.qpos[3:7] = (1.0, 0.0, 0.0, 0.0)
    mujoco.mj_kinematics(model, data)
    head = model.geom("head").id
    top = data.geom_xpos[head, 2] + model.geom_size[head, 0]
    bottom = min(data.geom_xpos[model.geom(f"geom:{s}_foot2").id, 2]
                 - model.geom_size[model.geom(f"geom:{s}_foot2").id, 2] for s in C.SIDES)
    return float(top - bottom)


def body_stats(model: mujoco.MjModel) -> BodyStats:
    """Mass, standing height and summed peak torque (N m, at |u| = 1) per motor group."""
    root = model.body(C.ROOT_BODY).id
    gear = model.actuator_gear[:, 0]
    names = [model.actuator(i).name.removeprefix(C.ACTUATOR_PREFIX) for i in range(model.nu)]
    peak = {group: float(np.sum([gear[names.index(m)] for m in members]))
            for group, members in STRENGTH_GROUPS.items()}
    return BodyStats(float(model.body_subtreemass[root]), standing_height(model), peak)
