"""Proprioception and vestibular sense as one flat float32 vector.

Layout (spec §5, §6; proprioceptive blocks in the reference model's alphabetical order)::

    actuation   0:92    46 clipped commands u, then 46 motor torques gear * u (N m)
    limits     92:141   per hinge: max(0, -min(q - (lo + th), (hi - th) - q) / th), th = 0.035
    qpos      141:190   hinge angles (rad), model joint order (no root pose)
    qvel      190:239   hinge velocities (rad/s)
    torques   239:305   22 torque sensors x 3 (N m, in the child body frame)
    vestibular 305:311  head accelerometer (m/s^2) then gyro (rad/s), head frame

Sub-blocks ``ctrl``, ``motor_torque``, ``accelerometer`` and ``gyro`` are named too. Every
block is copied from MuJoCo's arrays with whole-array numpy operations into one
preallocated buffer; :meth:`ObservationReader.read` returns a fresh copy so callers never
hold a view of simulator memory.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

import mujoco
import numpy as np

from infantroll import constants as C

#: Distance from a limit (rad) at which the limit signal starts to rise.
LIMIT_THRESHOLD = 0.035


def _layout(nu: int, nhinge: int, ntorque: int) -> Mapping[str, slice]:
    sizes = [("actuation", 2 * nu), ("limits", nhinge), ("qpos", nhinge), ("qvel", nhinge),
             ("torques", 3 * ntorque), ("vestibular", 6)]
    layout: dict[str, slice] = {}
    start = 0
    for name, size in sizes:
        layout[name] = slice(start, start + size)
        start += size
    layout["proprioception"] = slice(0, layout["torques"].stop)
    layout["ctrl"] = slice(0, nu)
    layout["motor_torque"] = slice(nu, 2 * nu)
    layout["accelerometer"] = slice(layout["vestibular"].start, layout["vestibular"].start + 3)
    layout["gyro"] = slice(layout["vestibular"].start + 3, layout["vestibular"].stop)
    return MappingProxyType(layout)


class ObservationReader:
    """Reads the observation of one ``(model, data)`` pair without per-sensor loops."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        root = model.joint(C.ROOT_JOINT)
        hinge_q = int(model.jnt_qposadr[root.id]) + 7
        hinge_v = int(model.jnt_dofadr[root.id]) + 6
        nhinge = model.njnt - 1
        self.layout = _layout(model.nu, nhinge, len(C.TORQUE_SENSORS))
        self.size = self.layout["vestibular"].stop
        self._qpos = slice(hinge_q, hinge_q + nhinge)
        self._qvel = slice(hinge_v, hinge_v + nhinge)
        self._gear = model.actuator_gear[:, 0].copy()
        ranges = model.jnt_range[1:]
        self._lo = ranges[:, 0] + LIMIT_THRESHOLD
        self._hi = ranges[:, 1] - LIMIT_THRESHOLD
        # Torque and vestibular sensors are the first sensors, contiguous in sensordata.
        first = model.sensor(C.TORQUE_SENSOR_PREFIX + C.TORQUE_SENSORS[0][0])
        gyro = model.sensor(C.VESTIBULAR_GYRO_SENSOR)
        self._sensors = slice(int(model.sensor_adr[first.id]), int(model.sensor_adr[gyro.id]) + 3)
        if self._sensors.stop - self._sensors.start != 3 * len(C.TORQUE_SENSORS) + 6:
            raise RuntimeError("torque and vestibular sensors are not contiguous in the model")
        self._buf = np.zeros(self.size, dtype=np.float32)
        lay = self.layout
        # Views of the buffer, made once so that read() only copies into them.
        self._out_ctrl = self._buf[lay["ctrl"]]
        self._out_torque = self._buf[lay["motor_torque"]]
        self._out_limits = self._buf[lay["limits"]]
        self._out_qpos = self._buf[lay["qpos"]]
        self._out_qvel = self._buf[lay["qvel"]]
        self._out_sensors = self._buf[lay["torques"].start: lay["vestibular"].stop]
        self._qpos_view = data.qpos[self._qpos]
        self._qvel_view = data.qvel[self._qvel]
        self._sensor_view = data.sensordata[self._sensors]
        self._torque = np.zeros(model.nu)
        self._a = np.zeros(nhinge)
        self._b = np.zeros(nhinge)

    def read(self, ctrl: np.ndarray) -> np.ndarray:
        """Fill the buffer from the current state and return a copy (float32)."""
        q = self._qpos_view
        self._out_ctrl[:] = ctrl
        np.multiply(self._gear, ctrl, out=self._torque)
        self._out_torque[:] = self._torque
        np.subtract(q, self._lo, out=self._a)
        np.subtract(self._hi, q, out=self._b)
        np.minimum(self._a, self._b, out=self._a)
        np.multiply(self._a, -1.0 / LIMIT_THRESHOLD, out=self._a)
        np.maximum(self._a, 0.0, out=self._a)
        self._out_limits[:] = self._a
        self._out_qpos[:] = q
        self._out_qvel[:] = self._qvel_view
        self._out_sensors[:] = self._sensor_view
        return self._buf.copy()
