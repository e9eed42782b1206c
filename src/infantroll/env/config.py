"""Typed settings of the rolling task, saved next to every run."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any

from infantroll.body.growth import check_age
from infantroll.body.pose import check_posture
from infantroll.body.scene import TOUCH_MODES, check_delay_ms, solver_options
from infantroll.typed import check_fields

INCLINE_AXES: tuple[str, ...] = ("lateral", "sagittal")


@dataclass(frozen=True)
class RollConfig:
    """Everything that defines one rolling task (paper Methods; spec §4-§8).

    Attributes
    ----------
    body_age, actuation_age
        Months. ``actuation_age`` None means "same as body_age".
    start
        ``"supine"`` (the paper's task) or ``"prone"`` (prone-to-supine, its future work).
    alpha
        Weight of the effort penalty ``alpha * sum(u**2)``.
    ctrl_dt
        Control period (s); frame skip = ctrl_dt / physics timestep.
    max_steps
        Control steps before truncation (500 = 5 s).
    settle_steps
        Zero-action physics steps after placing the body (30 as in the paper's code).
    hinge_noise
        Half-width (rad) of the uniform jitter added to every hinge at reset.
    success_rho, side_lying_rho
        Thresholds on roll progress rho in [0, 1] (0.95 and 0.5 = 90 degrees).
    progress_scale, success_reward
        100 and 500 in the paper's reward.
    physics, head_chest_contact
        Scene options (see :class:`infantroll.body.scene.SceneOptions`).
    motor_delay_ms, sensor_delay_ms
        Sensorimotor delays (ms, multiples of the 5 ms physics step) with MuJoCo's
        native actuator and sensor delay buffers: a command acts ``motor_delay_ms``
        later; every sensed observation block is ``sensor_delay_ms`` old. 0 = off.
    touch
        ``"off"`` or ``"segments"`` (native touch sensors per body segment, appended
        to the observation as block ``touch``).
    incline_deg, incline_axis
        Floor tilt (degrees, |value| < 45). ``"lateral"``: positive lowers the floor on
        the infant's left, so a roll to the left goes downhill. ``"sagittal"``: positive
        puts the head up. The infant is laid flat on the tilted floor, and rho is
        measured against the surface normal.
    """

    body_age: float = 9.0
    actuation_age: float | None = None
    start: str = "supine"
    alpha: float = 0.02
    ctrl_dt: float = 0.01
    max_steps: int = 500
    settle_steps: int = 30
    hinge_noise: float = 0.01
    success_rho: float = 0.95
    side_lying_rho: float = 0.5
    progress_scale: float = 100.0
    success_reward: float = 500.0
    physics: str = "fast"
    head_chest_contact: bool = True
    motor_delay_ms: float = 0.0
    sensor_delay_ms: float = 0.0
    touch: str = "off"
    incline_deg: float = 0.0
    incline_axis: str = "lateral"

    def __post_init__(self) -> None:
        check_fields(self, "env.")  # types first, so the range checks compare numbers
        object.__setattr__(self, "body_age", check_age(self.body_age, "env.body_age"))
        if self.actuation_age is not None:
            object.__setattr__(self, "actuation_age",
                               check_age(self.actuation_age, "env.actuation_age"))
        check_posture(self.start)
        solver_options(self.physics)
        _check(self.alpha >= 0 and math.isfinite(self.alpha), "alpha", self.alpha, ">= 0")
        _check(self.ctrl_dt > 0, "ctrl_dt", self.ctrl_dt, "> 0 s")
        _check(int(self.max_steps) == self.max_steps and self.max_steps > 0, "max_steps",
               self.max_steps, "a positive integer")
        _check(int(self.settle_steps) == self.settle_steps and self.settle_steps >= 0,
               "settle_steps", self.settle_steps, "an integer >= 0")
        _check(0 <= self.hinge_noise < 1, "hinge_noise", self.hinge_noise, "in [0, 1) rad")
        _check(0 < self.side_lying_rho < self.success_rho <= 1, "success_rho",
               self.success_rho, "0 < side_lying_rho < success_rho <= 1")
        for name in ("motor_delay_ms", "sensor_delay_ms"):
            object.__setattr__(self, name, check_delay_ms(getattr(self, name), name))
        _check(self.touch in TOUCH_MODES, "touch", self.touch, f"one of {TOUCH_MODES}")
        _check(not isinstance(self.incline_deg, bool) and isinstance(self.incline_deg, int | float)
               and abs(self.incline_deg) < 45, "incline_deg", self.incline_deg,
               "a number of degrees in (-45, 45)")
        object.__setattr__(self, "incline_deg", float(self.incline_deg))
        _check(self.incline_axis in INCLINE_AXES, "incline_axis", self.incline_axis,
               f"one of {INCLINE_AXES}")

    @property
    def resolved_actuation_age(self) -> float:
        """Actuation age with the default applied."""
        return self.body_age if self.actuation_age is None else float(self.actuation_age)

    @property
    def floor_tilt_deg(self) -> tuple[float, float]:
        """Floor rotation (about world x, about world y) in degrees for this incline.

        The infant's left is world +y and, lying supine, its head points to world -x
        (prone: +x); see :func:`infantroll.body.pose.posture_quat`.
        """
        if self.incline_deg == 0:
            return (0.0, 0.0)
        if self.incline_axis == "lateral":
            return (-self.incline_deg, 0.0)  # +y (left) side goes down
        head_at_minus_x = self.start == "supine"
        return (0.0, self.incline_deg if head_at_minus_x else -self.incline_deg)

    def scene(self) -> dict[str, Any]:
        """Keyword arguments for :func:`infantroll.body.build_model`."""
        out: dict[str, Any] = {"physics": self.physics,
                               "head_chest_contact": self.head_chest_contact}
        # Only switches that are on, so that a default task builds exactly today's scene.
        if self.motor_delay_ms:
            out["motor_delay_ms"] = self.motor_delay_ms
        if self.sensor_delay_ms:
            out["sensor_delay_ms"] = self.sensor_delay_ms
        if self.touch != "off":
            out["touch"] = self.touch
        if self.incline_deg:
            out["floor_tilt_deg"] = self.floor_tilt_deg
        return out

    def to_dict(self) -> dict[str, Any]:
        """Plain dict with the actuation-age default resolved."""
        out = asdict(self)
        out["actuation_age"] = self.resolved_actuation_age
        return out

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> RollConfig:
        """Inverse of :meth:`to_dict`; unknown keys are errors."""
        allowed = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - allowed)
        if unknown:
            raise ValueError(f"unknown setting(s) {['env.' + u for u in unknown]}; allowed: "
                             f"{sorted('env.' + a for a in allowed)}")
        return cls(**values)


def _check(ok: bool, name: str, value: Any, allowed: str) -> None:
    if not ok:
        raise ValueError(f"env.{name}={value!r} is not allowed; expected {allowed}")
