"""Typed settings of the task (the roll, or a milestone task), saved next to every run."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from types import MappingProxyType
from typing import Any

from infantroll.body.growth import MAX_AGE_MONTHS, MIN_AGE_MONTHS, check_age
from infantroll.body.pose import POSTURES
from infantroll.body.scene import PHYSICS_PRESETS, TOUCH_MODES, check_delay_ms
from infantroll.typed import check_fields, reject_unknown, setting

#: Allowed values of ``RollConfig.incline_axis``.
INCLINE_AXES: tuple[str, ...] = ("lateral", "sagittal")
#: Allowed values of ``RollConfig.task`` (docs/tasks.md).
TASKS: tuple[str, ...] = ("roll", "head_lift", "sit")
#: The start postures each task allows.
TASK_STARTS: Mapping[str, tuple[str, ...]] = MappingProxyType({
    "roll": ("supine", "prone"), "head_lift": ("prone",), "sit": ("seated",)})
#: Each task's own settings (docs/tasks.md): its start, its hold and an episode long enough
#: for it. Switching a run's task (``--set env.task=...``, a spec condition's ``task``)
#: applies them unless they are set too (:meth:`infantroll.train.config.TrainConfig.
#: with_overrides`); the registered ids use the same (``infantroll.ENV_KWARGS``). The
#: dataclass defaults are the roll's, so a default config is the paper's task.
TASK_DEFAULTS: Mapping[str, Mapping[str, object]] = MappingProxyType({
    "roll": MappingProxyType({"start": "supine", "hold_s": 0.0, "max_steps": 500}),
    "head_lift": MappingProxyType({"start": "prone", "hold_s": 1.0, "max_steps": 500}),
    "sit": MappingProxyType({"start": "seated", "hold_s": 10.0, "max_steps": 1200}),
})



def with_task_defaults(settings: Mapping[str, Any], current_task: str = "roll",
                       prefix: str = "") -> dict[str, Any]:
    """``settings`` plus the :data:`TASK_DEFAULTS` of the task they switch to.

    ``settings`` maps field names (with ``prefix``, e.g. ``"env."``) to values; when its
    ``task`` differs from ``current_task``, that task's start, hold and episode length
    are added where ``settings`` does not give them.
    """
    out = dict(settings)
    task = out.get(f"{prefix}task", current_task)
    if task != current_task and task in TASK_DEFAULTS:
        for name, value in TASK_DEFAULTS[task].items():
            out.setdefault(f"{prefix}{name}", value)
    return out


@dataclass(frozen=True)
class RollConfig:
    """Everything that defines one rolling task (paper Methods; docs/reference.md#the-rolling-task).

    Each field's ``doc`` says what it means (``infantroll config --reference`` lists
    them all with types, defaults and allowed values).
    """

    body_age: float = setting(9.0, ge=MIN_AGE_MONTHS, le=MAX_AGE_MONTHS,
                              doc=f"Body age in months (size and mass), "
                                       f"{MIN_AGE_MONTHS:g}-{MAX_AGE_MONTHS:g} (the growth "
                                       "data's range).")
    actuation_age: float | None = setting(
        None, ge=MIN_AGE_MONTHS, le=MAX_AGE_MONTHS,
        doc="Actuation age in months (strength); none: the same as body_age.")
    start: str = setting("supine", choices=POSTURES,
                         doc="Starting posture: supine (the paper's task) or prone "
                             "(prone-to-supine, its future work) for the roll; prone "
                             "for head_lift; seated for sit.")
    alpha: float = setting(0.02, ge=0, doc="Weight of the effort penalty alpha * sum(u**2).")
    ctrl_dt: float = setting(0.01, gt=0,
                             doc="Control period (s); frame skip = ctrl_dt / physics timestep.")
    max_steps: int = setting(500, ge=1, doc="Control steps before truncation (500 = 5 s).")
    settle_steps: int = setting(30, ge=0, doc="Zero-action physics steps after placing the "
                                              "body (30 as in the paper's code).")
    hinge_noise: float = setting(0.01, ge=0, lt=1, doc="Half-width (rad) of the uniform "
                                                         "jitter added to every hinge at reset.")
    success_rho: float = setting(
        0.95, gt=0, le=1,
        doc="Roll progress rho in [0, 1] that counts as a roll (0 < side_lying_rho < "
            "success_rho <= 1).")
    side_lying_rho: float = setting(0.5, gt=0, lt=1,
                                    doc="Roll progress rho of side-lying (0.5 = 90 degrees).")
    progress_scale: float = setting(100.0, doc="Scale of the progress reward (the paper's 100).")
    success_reward: float = setting(500.0, doc="Reward of a successful roll (the paper's 500).")
    physics: str = setting("fast", choices=PHYSICS_PRESETS,
                           doc="Solver preset (see infantroll.body.scene.solver_options).")
    head_chest_contact: bool = setting(True, doc="Keep the head-chest contact of the scene.")
    motor_delay_ms: float = setting(
        0.0, ge=0, le=1000,
        doc="A command acts this much later (ms, a multiple of the 5 ms physics step; "
            "MuJoCo's native actuator delay buffer). 0 = off.")
    sensor_delay_ms: float = setting(
        0.0, ge=0, le=1000,
        doc="Every sensed observation block is this old (ms, a multiple of the 5 ms physics "
            "step; MuJoCo's native sensor delay buffer). 0 = off.")
    touch: str = setting("off", choices=TOUCH_MODES,
                         doc="off, or segments: native touch sensors per body segment, "
                             "appended to the observation as block touch.")
    incline_deg: float = setting(0.0, gt=-45, lt=45,
                                 doc="Floor tilt in degrees. The infant is laid flat on the "
                                     "tilted floor, and rho is measured against the surface "
                                     "normal.")
    incline_axis: str = setting("lateral", choices=INCLINE_AXES,
                                doc="lateral: a positive incline lowers the floor on the "
                                    "infant's left, so a roll to the left goes downhill; "
                                    "sagittal: a positive incline puts the head up.")
    task: str = setting("roll", choices=TASKS,
                        doc="roll (the paper's task), head_lift (prone head lift to "
                            "head_lift_deg) or sit (unsupported sitting); docs/tasks.md.")
    hold_s: float = setting(
        0.0, ge=0, le=600,
        doc="Seconds the success condition must hold continuously before the episode "
            "succeeds: ceil(hold_s / ctrl_dt) consecutive control steps (at least one). "
            "0 = at once (the roll's rule); switching env.task sets the task's own "
            "(head_lift 1.0, sit 10.0; docs/tasks.md).")
    head_lift_deg: float = setting(
        45.0, gt=0, lt=90,
        doc="head_lift: elevation (deg) of the head's long axis above the floor plane "
            "that counts as lifted.")

    def __post_init__(self) -> None:
        check_fields(self, "env.")  # types, bounds and choices first
        object.__setattr__(self, "body_age", check_age(self.body_age, "env.body_age"))
        if self.actuation_age is not None:
            object.__setattr__(self, "actuation_age",
                               check_age(self.actuation_age, "env.actuation_age"))
        if not 0 < self.side_lying_rho < self.success_rho <= 1:
            raise ValueError(f"env.success_rho={self.success_rho!r} is not allowed; expected "
                             "0 < side_lying_rho < success_rho <= 1")
        for name in ("motor_delay_ms", "sensor_delay_ms"):
            object.__setattr__(self, name, check_delay_ms(getattr(self, name), f"env.{name}"))
        self._check_task()

    def _check_task(self) -> None:
        """The task's start posture, incline and episode length fit it (one line each)."""
        starts = TASK_STARTS[self.task]
        if self.start not in starts:
            raise ValueError(f"env.start={self.start!r} is not allowed with "
                             f"env.task={self.task!r}; allowed: {', '.join(starts)}")
        if self.task != "roll" and self.incline_deg:
            raise ValueError(f"env.incline_deg={self.incline_deg!r} is not allowed with "
                             f"env.task={self.task!r}; an incline is implemented for the "
                             "roll only (0 otherwise)")
        if self.hold_steps > self.max_steps:
            raise ValueError(f"env.hold_s={self.hold_s!r} needs {self.hold_steps} control "
                             f"steps, more than env.max_steps={self.max_steps}; raise "
                             "env.max_steps or lower env.hold_s")

    @property
    def hold_steps(self) -> int:
        """Consecutive control steps the success condition must hold (at least 1)."""
        return max(1, math.ceil(self.hold_s / self.ctrl_dt - 1e-9))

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
        reject_unknown((f"env.{k}" for k in values), (f"env.{f.name}" for f in fields(cls)))
        return cls(**values)
