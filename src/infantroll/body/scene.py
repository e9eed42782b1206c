"""Scene options: solver settings and the optional head-chest contact exclusion.

Two physics presets are offered. ``strict`` is the reference scene (Newton, 50
iterations, tolerance 1e-10, dense Jacobian, elliptic cones). ``fast`` is the default:
the same solver with a sparse constraint Jacobian, chosen by ``bench/physics.py``
because it is mathematically the same computation (deviation ~1e-13 rad over 5 s of
random actions) and markedly faster for this tree; see docs/benchmarks.md#physics-options.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, Literal

import mujoco

from infantroll.typed import check_fields

PhysicsPreset = Literal["fast", "strict"]
PHYSICS_PRESETS: tuple[str, ...] = ("fast", "strict")
TOUCH_MODES: tuple[str, ...] = ("off", "segments")


def check_delay_ms(value: float, name: str, timestep_ms: float = 5.0) -> float:
    """Return a delay (ms) or raise: it must be >= 0 and a whole number of physics steps.

    MuJoCo's delay buffers hold one sample per physics step, so a delay between two
    steps would silently round to the earlier sample (zero-order hold).
    """
    if isinstance(value, bool) or not isinstance(value, int | float) or not value >= 0:
        raise ValueError(f"{name}={value!r} is not allowed; expected a number of ms >= 0")
    steps = value / timestep_ms
    if abs(steps - round(steps)) > 1e-9 or value > 1000:
        raise ValueError(f"{name}={value!r} is not allowed; expected a multiple of the "
                         f"{timestep_ms:g} ms physics timestep, at most 1000 ms")
    return float(value)


@dataclass(frozen=True)
class SolverOptions:
    """MuJoCo solver settings applied to ``spec.option``."""

    timestep: float = 0.005
    solver: str = "newton"
    iterations: int = 50
    tolerance: float = 1e-10
    ls_iterations: int = 50
    jacobian: str = "dense"
    cone: str = "elliptic"
    integrator: str = "euler"
    impratio: float = 1.0

    def apply(self, option: Any) -> None:
        """Write these settings into an ``MjSpec.option``."""
        option.timestep = self.timestep
        option.solver = getattr(mujoco.mjtSolver, f"mjSOL_{self.solver.upper()}")
        option.iterations = self.iterations
        option.tolerance = self.tolerance
        option.ls_iterations = self.ls_iterations
        option.jacobian = getattr(mujoco.mjtJacobian, f"mjJAC_{self.jacobian.upper()}")
        option.cone = getattr(mujoco.mjtCone, f"mjCONE_{self.cone.upper()}")
        option.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{self.integrator.upper()}")
        option.impratio = self.impratio


def solver_options(preset: str) -> SolverOptions:
    """Solver settings of a named physics preset."""
    if preset == "strict":
        return SolverOptions()
    if preset == "fast":
        return SolverOptions(jacobian="sparse")
    raise ValueError(f"physics={preset!r} is not a physics preset; allowed: {PHYSICS_PRESETS}")


@dataclass(frozen=True)
class SceneOptions:
    """Everything about the scene that is not the infant's age.

    Attributes
    ----------
    physics
        ``"fast"`` (default, sparse Jacobian) or ``"strict"`` (the reference options).
    head_chest_contact
        Keep the head-sphere / shoulder-capsule (``ub3``) contact, as the paper's model
        does (True). When False that pair is excluded, which lets the neck flex forward
        from supine beyond ~9 degrees.
    floor_friction
        Sliding friction of the floor; contact friction is the element-wise maximum of
        the two geoms, so values below 1 do not lower the infant's own friction.
    motor_delay_ms, sensor_delay_ms
        MuJoCo-native delays (actuator / sensor ``delay`` with a history buffer) in
        milliseconds, whole multiples of the physics timestep; 0 adds nothing.
    touch
        ``"off"`` or ``"segments"``: native touch sensors covering each body segment.
    floor_tilt_deg
        Rotation of the floor plane about world x, then world y (degrees); (0, 0) is level.
    """

    physics: str = "fast"
    head_chest_contact: bool = True
    floor_friction: float = 1.0
    motor_delay_ms: float = 0.0
    sensor_delay_ms: float = 0.0
    touch: str = "off"
    floor_tilt_deg: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        check_fields(self)  # "a" is a type error here, not a TypeError from the comparison
        solver_options(self.physics)
        if not (self.floor_friction >= 0):
            raise ValueError(f"floor_friction={self.floor_friction!r}; allowed: >= 0")
        timestep_ms = 1000.0 * solver_options(self.physics).timestep
        for name in ("motor_delay_ms", "sensor_delay_ms"):
            check_delay_ms(getattr(self, name), name, timestep_ms)
        if self.touch not in TOUCH_MODES:
            raise ValueError(f"touch={self.touch!r} is not allowed; expected one of {TOUCH_MODES}")
        tilt = tuple(float(v) for v in self.floor_tilt_deg)
        if len(tilt) != 2 or not all(abs(v) < 90 for v in tilt):
            raise ValueError(f"floor_tilt_deg={self.floor_tilt_deg!r}; expected two angles "
                             "in (-90, 90) degrees")
        object.__setattr__(self, "floor_tilt_deg", tilt)

    @classmethod
    def from_kwargs(cls, **scene: Any) -> SceneOptions:
        """Build from keyword arguments, rejecting unknown keys by name."""
        allowed = {f.name for f in fields(cls)}
        unknown = sorted(set(scene) - allowed)
        if unknown:
            raise ValueError(f"unknown scene option(s) {unknown}; allowed: {sorted(allowed)}")
        return cls(**scene)
