"""Lying postures: the reset pose (docs/reference.md#scene-and-reset), placed on the floor."""

from __future__ import annotations

from typing import Literal

import mujoco
import numpy as np

from infantroll import constants as C

Posture = Literal["supine", "prone"]
POSTURES: tuple[str, ...] = ("supine", "prone")
#: Gap between the lowest point of the body and the floor when placed (m).
FLOOR_CLEARANCE = 0.001


def check_posture(posture: str) -> str:
    """Return ``posture`` or raise ``ValueError`` naming the allowed values."""
    if posture not in POSTURES:
        raise ValueError(f"start={posture!r} is not a posture; allowed: {POSTURES}")
    return posture


def posture_quat(posture: str) -> np.ndarray:
    """Root quaternion (w first): pitch -90 deg about y for supine, +90 deg for prone.

    Supine this way puts the belly axis up and the head towards world -x; the infant's
    left is world +y in both postures.
    """
    pitch = -90.0 if check_posture(posture) == "supine" else 90.0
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


def place_lying(model: mujoco.MjModel, data: mujoco.MjData, posture: str,
                hinge_offsets: np.ndarray | None = None,
                surface_quat: np.ndarray | None = None) -> None:
    """Reset ``data`` to lying in ``posture`` with hinges at ``hinge_offsets`` (rad).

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
