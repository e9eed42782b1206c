"""Start postures (lying supine or prone, or seated), placed on the floor.

The reset pose of docs/reference.md#scene-and-reset; the seated one in docs/tasks.md.
"""

from __future__ import annotations

from typing import Literal

import mujoco
import numpy as np

from infantroll import constants as C

Posture = Literal["supine", "prone", "seated"]
POSTURES: tuple[str, ...] = ("supine", "prone", "seated")
#: Hinge angles (deg, hinge names without prefix, ``{side}`` for both sides) of the seated
#: posture, on top of the model's zero pose (trunk and head upright): hips flexed 90 deg
#: (of their -133..20 deg range), so the thighs and legs lie forward on the floor; ankles
#: at 30 deg (of -63..32), so the toes point up and not into the floor; elbows at -90 deg
#: (of -146..5), so the forearms point forward and the hands stay off the floor.
SEATED_HINGES_DEG: dict[str, float] = {"{side}_hip1": -90.0, "{side}_foot1": 30.0,
                                       "{side}_elbow": -90.0}
#: Gap between the lowest point of the body and the floor when placed (m).
FLOOR_CLEARANCE = 0.001


def check_posture(posture: str) -> str:
    """Return ``posture`` or raise ``ValueError`` naming the allowed values."""
    if posture not in POSTURES:
        raise ValueError(f"start={posture!r} is not a posture; allowed: {POSTURES}")
    return posture


def posture_quat(posture: str) -> np.ndarray:
    """Root quaternion (w first): pitch -90 deg about y supine, +90 deg prone, none seated.

    Supine this way puts the belly axis up and the head towards world -x; the infant's
    left is world +y in every posture (seated: the trunk's long axis is world z, the belly
    faces world +x).
    """
    check_posture(posture)
    pitch = {"supine": -90.0, "prone": 90.0, "seated": 0.0}[posture]
    quat = np.zeros(4)
    mujoco.mju_euler2Quat(quat, np.deg2rad([0.0, pitch, 0.0]), "xyz")
    return quat


def lowest_point(model: mujoco.MjModel, data: mujoco.MjData, geoms: np.ndarray) -> float:
    """Exact lowest world z over ``geoms`` (ids), from their types, sizes and frames."""
    xmat = data.geom_xmat[geoms].reshape(-1, 3, 3)
    up = xmat[:, 2, :]  # world-z row: how each local axis projects on world z
    size = model.geom_size[geoms]
    kind = model.geom_type[geoms]
    extent = np.zeros(len(geoms))
    # int(): comparing an array with a pybind enum member costs ~30 us, with an int ~1 us
    sphere = kind == int(mujoco.mjtGeom.mjGEOM_SPHERE)
    capsule = kind == int(mujoco.mjtGeom.mjGEOM_CAPSULE)
    cylinder = kind == int(mujoco.mjtGeom.mjGEOM_CYLINDER)
    box = kind == int(mujoco.mjtGeom.mjGEOM_BOX)
    extent[sphere] = size[sphere, 0]
    extent[capsule] = size[capsule, 0] + size[capsule, 1] * np.abs(up[capsule, 2])
    axial = np.abs(up[cylinder, 2])
    extent[cylinder] = (size[cylinder, 1] * axial
                        + size[cylinder, 0] * np.sqrt(np.clip(1.0 - axial**2, 0.0, 1.0)))
    extent[box] = (np.abs(up[box]) * size[box]).sum(axis=1)
    return float(np.min(data.geom_xpos[geoms, 2] - extent))


def infant_geoms(model: mujoco.MjModel) -> np.ndarray:
    """Ids of every geom on the infant (everything except the floor)."""
    root = model.body(C.ROOT_BODY).id
    return np.flatnonzero(model.body_rootid[model.geom_bodyid] == root)


def seated_hinges(model: mujoco.MjModel) -> dict[int, float]:
    """Qpos address -> angle (rad) of every hinge :data:`SEATED_HINGES_DEG` sets."""
    out: dict[int, float] = {}
    for pattern, deg in SEATED_HINGES_DEG.items():
        for side in C.SIDES:
            joint = model.joint(C.JOINT_PREFIX + pattern.format(side=side)).id
            out[int(model.jnt_qposadr[joint])] = float(np.deg2rad(deg))
    return out


def place_lying(model: mujoco.MjModel, data: mujoco.MjData, posture: str,
                hinge_offsets: np.ndarray | None = None,
                surface_quat: np.ndarray | None = None) -> None:
    """Reset ``data`` to ``posture`` (lying, or seated) with hinges at ``hinge_offsets`` (rad).

    Seated, the hinges of :data:`SEATED_HINGES_DEG` start at those angles and the
    offsets are added to them.

    The root is lifted so that the lowest geom point sits :data:`FLOOR_CLEARANCE`
    above the floor, and all velocities are zero. ``surface_quat`` is the rotation of
    an inclined floor plane through the origin: the infant is placed as on level
    ground and then turned with the floor, so it lies flat on the slope at the same
    clearance.
    """
    mujoco.mj_resetData(model, data)
    root_adr = model.jnt_qposadr[model.joint(C.ROOT_JOINT).id]
    data.qpos[root_adr + 3: root_adr + 7] = posture_quat(posture)
    data.qpos[root_adr: root_adr + 3] = 0.0
    if posture == "seated":
        for adr, angle in seated_hinges(model).items():
            data.qpos[adr] = angle
    if hinge_offsets is not None:
        data.qpos[root_adr + 7:] += hinge_offsets
    mujoco.mj_kinematics(model, data)
    data.qpos[root_adr + 2] = FLOOR_CLEARANCE - lowest_point(model, data, infant_geoms(model))
    if surface_quat is not None:
        pos = data.qpos[root_adr: root_adr + 3].copy()
        quat = data.qpos[root_adr + 3: root_adr + 7].copy()
        mujoco.mju_rotVecQuat(data.qpos[root_adr: root_adr + 3], pos, surface_quat)
        mujoco.mju_mulQuat(data.qpos[root_adr + 3: root_adr + 7], surface_quat, quat)
    mujoco.mj_forward(model, data)
