"""Proprioception and vestibular sense as one flat float32 vector.

Layout (docs/reference.md#proprioception; blocks in the reference model's alphabetical order)::

    actuation   0:92    46 clipped commands u, then 46 motor torques gear * u (N m)
    limits     92:141   per hinge: max(0, -min(q - (lo + th), (hi - th) - q) / th), th = 0.035
    qpos      141:190   hinge angles (rad), model joint order (no root pose)
    qvel      190:239   hinge velocities (rad/s)
    torques   239:305   22 torque sensors x 3 (N m, in the child body frame)
    vestibular 305:311  head accelerometer (m/s^2) then gyro (rad/s), head frame
    touch     311:332   only with ``touch = "segments"``: normal force (N) per segment of
                        ``constants.TOUCH_SEGMENTS`` (trunk parts split belly / back)

With a sensor delay (``sensor_delay_ms``) the hinge angles and velocities come from
delayed MuJoCo joint sensors instead of ``qpos``/``qvel``, so every sensed block
(limits to touch) is equally old. The ``actuation`` block is never delayed: it is the
command the policy just sent (an efference copy), which keeps the delayed task closer
to Markov.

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


def _layout(nu: int, nhinge: int, ntorque: int, ntouch: int = 0) -> Mapping[str, slice]:
    sizes = [("actuation", 2 * nu), ("limits", nhinge), ("qpos", nhinge), ("qvel", nhinge),
             ("torques", 3 * ntorque), ("vestibular", 6)]
    if ntouch:
        sizes.append(("touch", ntouch))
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
        touch_starts = _touch_segments(model)
        ntouch = 0 if touch_starts is None else len(C.TOUCH_SEGMENTS)
        self.layout = _layout(model.nu, nhinge, len(C.TORQUE_SENSORS), ntouch)
        self.size = self.layout["touch" if ntouch else "vestibular"].stop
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
        sensed = _sensed_hinges(model)
        if sensed is None:
            self._qpos_view = data.qpos[self._qpos]
            self._qvel_view = data.qvel[self._qvel]
        else:
            self._qpos_view = data.sensordata[sensed[0]]
            self._qvel_view = data.sensordata[sensed[1]]
        self._sensor_view = data.sensordata[self._sensors]
        self._touch: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        if touch_starts is not None:
            first, starts = touch_starts
            view = data.sensordata[first: first + int(model.nsensordata - first)]
            self._touch = (view, starts, self._buf[lay["touch"]])
        self._torque = np.zeros(model.nu)
        self._a = np.zeros(nhinge)
        self._b = np.zeros(nhinge)

    def read(self, ctrl: np.ndarray) -> np.ndarray:
        """Fill the buffer from the current state and return a copy (float32)."""
        return self.fill(ctrl).copy()

    def fill(self, ctrl: np.ndarray) -> np.ndarray:
        """Fill the reader's own buffer and return it (a view: copy before keeping it)."""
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
        if self._touch is not None:
            view, starts, out = self._touch
            out[:] = np.add.reduceat(view[: starts[-1]], starts[:-1])
        return self._buf


def _block(model: mujoco.MjModel, names: list[str]) -> slice:
    """The sensordata slice of scalar sensors ``names``, which must be contiguous."""
    adr = [int(model.sensor_adr[model.sensor(n).id]) for n in names]
    if adr != list(range(adr[0], adr[0] + len(adr))):
        raise RuntimeError(f"sensors {names[0]}... are not contiguous in the model")
    return slice(adr[0], adr[0] + len(adr))


def _sensed_hinges(model: mujoco.MjModel) -> tuple[slice, slice] | None:
    """The ``sensordata`` slices of the delayed hinge sensors, or None if the model has none."""
    try:
        model.sensor(C.SENSED_QPOS_PREFIX + C.HINGES[0])
    except KeyError:
        return None
    return (_block(model, [C.SENSED_QPOS_PREFIX + h for h in C.HINGES]),
            _block(model, [C.SENSED_QVEL_PREFIX + h for h in C.HINGES]))


def _touch_segments(model: mujoco.MjModel) -> tuple[int, np.ndarray] | None:
    """(first sensordata index, segment start offsets + end) of the touch sensors."""
    names = [model.sensor(i).name for i in range(model.nsensor)]
    touch = [i for i, n in enumerate(names) if n.startswith(C.TOUCH_SENSOR_PREFIX)]
    if not touch:
        return None
    if touch != list(range(touch[0], touch[0] + len(touch))):
        raise RuntimeError("touch sensors are not contiguous in the model")
    first = int(model.sensor_adr[touch[0]])
    starts, offset = [], 0
    for segment in C.TOUCH_SEGMENT_NAMES:
        starts.append(offset)
        prefix = f"{C.TOUCH_SENSOR_PREFIX}{segment}_"
        offset += sum(1 for i in touch if names[i].startswith(prefix)
                      and names[i][len(prefix):].isdigit())
    starts.append(offset)
    if offset != len(touch) or len(set(starts)) != len(starts):
        raise RuntimeError("every touch segment needs at least one sensor")
    return first, np.array(starts)
