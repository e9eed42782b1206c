"""Age-invariant parameters of the infant: joints, tendons and motors (docs/reference.md#joints).

Joint springs, dampers, friction loss, armature, ranges and motor force ranges do not
change with age; only motor gears do (by strength-geom volume, see
:func:`infantroll.body.layout.strength_ratio`). Hinges are listed in model order.
"""

from __future__ import annotations

from dataclasses import dataclass

from infantroll.constants import HINGES, MOTORS


@dataclass(frozen=True)
class HingeParams:
    """One hinge: body, axis (as authored, unnormalised), range (deg) and passive terms."""

    name: str
    body: str
    axis: tuple[float, float, float]
    range_deg: tuple[float, float]
    stiffness: float
    damping: float
    frictionloss: float
    armature: float
    springref_deg: float = 0.0


@dataclass(frozen=True)
class MotorParams:
    """One motor: driven hinge, force range, base (~18 month) gear, strength geom key."""

    name: str
    joint: str
    forcerange: tuple[float, float]
    base_gear: float
    strength_geom: str


def _h(name: str, body: str, axis: tuple[float, float, float], lo: float, hi: float,
       k: float, d: float, f: float, a: float, ref: float = 0.0) -> HingeParams:
    return HingeParams(name, body, axis, (lo, hi), k, d, f, a, ref)


def _arm(side: str, s: float) -> list[HingeParams]:
    """``s`` = +1 on the left, -1 on the right (where authored axes flip)."""
    ua, la, ha, fi = (f"{side}_{b}" for b in ("upper_arm", "lower_arm", "hand", "fingers"))
    return [
        _h(f"{side}_shoulder_horizontal", ua, (0, 1, 4 * s), -28, 118, 0.09, 0.05, 0.0009, 0.004),
        _h(f"{side}_shoulder_ad_ab", ua, (s, 0, 0), -84, 183, 0.11, 0.1, 0.0014, 0.004),
        _h(f"{side}_shoulder_rotation", ua, (0, 0, s), -99, 67, 0.12, 0.07, 0.0008, 0.004),
        _h(f"{side}_elbow", la, (0, -1, 0), -146, 5, 0.13, 0.11, 0.03, 0.002, -20),
        _h(f"{side}_hand1", ha, (0, 0, s), -90, 90, 0.22, 0.03, 0.007, 0.001, -20),
        _h(f"{side}_hand2", ha, (s, 0, 0), -92, 86, 0.33, 0.11, 0.007, 0.001),
        _h(f"{side}_hand3", ha, (0, 1, 0), -53, 48, 0.38, 0.11, 0.007, 0.001),
        _h(f"{side}_fingers", fi, (s, 0, 0), -160, 8, 0.017, 0.018, 0.0023, 0.0001, -40),
    ]


def _eye(side: str, s: float) -> list[HingeParams]:
    body = f"{side}_eye"
    return [
        _h(f"{side}_eye_horizontal", body, (0, 0, s), -45, 45, 0.00065, 0.00042, 5.4e-05, 0.0002),
        _h(f"{side}_eye_vertical", body, (0, -1, 0), -47, 33, 0.00065, 0.00042, 5.4e-05, 0.0002),
        _h(f"{side}_eye_torsional", body, (-s, 0, 0), -8, 8, 0.00267, 0.00042, 3.7e-05, 0.0002),
    ]


def _leg(side: str, s: float) -> list[HingeParams]:
    ul, ll, ft, to = (f"{side}_{b}" for b in ("upper_leg", "lower_leg", "foot", "toes"))
    return [
        _h(f"{side}_hip1", ul, (0, 1, 0), -133, 20, 1.72, 1.27, 0.08, 0.005, -10),
        _h(f"{side}_hip2", ul, (-s, 0, 0), -51, 17, 3.51, 1.99, 0.062, 0.005),
        _h(f"{side}_hip3", ul, (0, 0, s), -32, 41, 2.16, 0.75, 0.027, 0.005),
        _h(f"{side}_knee", ll, (0, -1, 0), -145, 4, 1.63, 0.53, 0.065, 0.003, -30),
        _h(f"{side}_foot1", ft, (0, -1, 0), -63, 32, 1.29, 0.6, 0.019, 0.003, -10),
        _h(f"{side}_foot2", ft, (-s, 0, 0), -33, 31, 0.96, 0.37, 0.011, 0.0025),
        _h(f"{side}_foot3", ft, (0, 0, -s), -20, 30, 1.15, 0.38, 0.012, 0.002),
        _h(f"{side}_toes", to, (0, -1, 0), -60, 80, 0.106, 0.04, 0.005, 0.0005),
    ]


HINGE_TABLE: tuple[HingeParams, ...] = tuple(
    [
        _h("hip_lean1", "lower_body", (1, 0, 0), -14, 14, 3.38, 0.77, 0.049, 0.01),
        _h("hip_rot1", "lower_body", (0, 0, 1), -18, 18, 1.45, 0.29, 0.018, 0.01),
        _h("hip_bend1", "lower_body", (0, 1, 0), -17, 30.5, 2.2, 0.84, 0.04, 0.01),
        _h("hip_lean2", "upper_body", (1, 0, 0), -27, 27, 1.69, 0.38, 0.024, 0.01),
        _h("hip_rot2", "upper_body", (0, 0, 1), -18, 18, 1.45, 0.29, 0.018, 0.01),
        _h("hip_bend2", "upper_body", (0, 1, 0), -17, 30.5, 2.2, 0.84, 0.04, 0.01),
        _h("chest_lean", "chest", (1, 0, 0), -9, 9, 1.69, 0.38, 0.024, 0.01),
        _h("chest_rot", "chest", (0, 0, 1), -18, 18, 1.45, 0.29, 0.018, 0.01),
    ]
    + _arm("right", -1.0)
    + _arm("left", 1.0)
    + [
        _h("head_swivel", "head", (0, 0, 1), -111, 111, 0.23, 0.29, 0.018, 0.005),
        _h("head_tilt", "head", (0, 1, 0), -70, 81, 0.45, 0.53, 0.018, 0.005),
        _h("head_tilt_side", "head", (1, 0, 0), -70, 70, 0.37, 0.29, 0.018, 0.005),
    ]
    + _eye("left", 1.0)
    + _eye("right", -1.0)
    + _leg("right", -1.0)
    + _leg("left", 1.0)
)
assert tuple(h.name for h in HINGE_TABLE) == HINGES


def _m(name: str, joint: str, lo: float, hi: float, gear: float, geom: str) -> MotorParams:
    return MotorParams(name, joint, (lo, hi), gear, geom)


def _arm_motors(side: str) -> list[MotorParams]:
    return [
        _m(f"{side}_shoulder_horizontal", f"{side}_shoulder_horizontal", -1, 1, 1.8, "uarm"),
        _m(f"{side}_shoulder_abduction", f"{side}_shoulder_ad_ab", -0.6875, 1, 4.0, "uarm"),
        _m(f"{side}_shoulder_internal", f"{side}_shoulder_rotation", -1, 0.64, 2.5, "uarm"),
        _m(f"{side}_elbow", f"{side}_elbow", -1, 0.83, 3.6, "larm"),
        _m(f"{side}_wrist_rotation", f"{side}_hand1", -1, 1, 0.7, "hand1"),
        _m(f"{side}_wrist_flexion", f"{side}_hand2", -1, 0.57, 1.24, "hand1"),
        _m(f"{side}_wrist_ulnar", f"{side}_hand3", -0.87, 1, 0.95, "hand1"),
        _m(f"{side}_fingers", f"{side}_fingers", -1, 0.33, 0.69, "hand1"),
    ]


def _leg_motors(side: str) -> list[MotorParams]:
    return [
        _m(f"{side}_hip_flex", f"{side}_hip1", -1, 1, 8.0, "upper_leg"),
        _m(f"{side}_hip_abduction", f"{side}_hip2", -1, 1, 6.24, "upper_leg"),
        _m(f"{side}_hip_rotation", f"{side}_hip3", -0.75, 1, 3.54, "upper_leg"),
        _m(f"{side}_knee", f"{side}_knee", -0.65, 1, 10.0, "lower_leg1"),
        _m(f"{side}_foot_flexion", f"{side}_foot1", -1, 0.5, 3.78, "foot2"),
        _m(f"{side}_foot_inversion", f"{side}_foot2", -0.91, 1, 1.16, "foot2"),
        _m(f"{side}_foot_rotation", f"{side}_foot3", -1, 1, 1.2, "foot2"),
        _m(f"{side}_toes", f"{side}_toes", -1, 0.3, 0.33, "foot2"),
    ]


def _eye_motors(side: str) -> list[MotorParams]:
    return [
        _m(f"{side}_eye_horizontal", f"{side}_eye_horizontal", -1, 1, 0.0054, "eye"),
        _m(f"{side}_eye_vertical", f"{side}_eye_vertical", -1, 1, 0.0054, "eye"),
        _m(f"{side}_eye_torsional", f"{side}_eye_torsional", -1, 1, 0.0037, "eye"),
    ]


MOTOR_TABLE: tuple[MotorParams, ...] = tuple(
    [
        _m("hip_bend", "hip_bend1", -1, 0.765, 10.58, "cb"),
        _m("hip_twist", "hip_rot1", -1, 1, 3.63, "cb"),
        _m("hip_lean", "hip_lean1", -1, 1, 7.25, "cb"),
        _m("chest_twist", "chest_rot", -1, 1, 0.36, "ub3"),
        _m("chest_lean", "chest_lean", -1, 1, 0.72, "ub3"),
        _m("head_swivel", "head_swivel", -1, 1, 1.8, "head"),
        _m("head_tilt", "head_tilt", -1, 0.55, 3.3, "head"),
        _m("head_tilt_side", "head_tilt_side", -1, 1, 1.8, "head"),
    ]
    + _eye_motors("left")
    + _eye_motors("right")
    + _arm_motors("right")
    + _arm_motors("left")
    + _leg_motors("right")
    + _leg_motors("left")
)
assert tuple(m.name for m in MOTOR_TABLE) == MOTORS

#: Fixed tendons: (name, ((hinge, coef), ...), range in rad). The lumbar pair bends as
#: one; the head tendons bound combined head rotations.
TENDON_TABLE: tuple[tuple[str, tuple[tuple[str, float], ...], tuple[float, float]], ...] = (
    ("hip_bend", (("hip_bend1", 1.0), ("hip_bend2", -1.0)), (-0.01, 0.01)),
    ("hip_rotation", (("hip_rot1", 1.0), ("hip_rot2", -1.0)), (-0.01, 0.01)),
    ("hip_lean", (("hip_lean1", 1.0), ("hip_lean2", -0.5)), (-0.01, 0.01)),
    ("head_limits1", (("head_swivel", 1.0), ("head_tilt_side", 1.0)), (-2.1, 2.1)),
    ("head_limits1_sym", (("head_swivel", 1.0), ("head_tilt_side", -1.0)), (-2.1, 2.1)),
    ("head_limits2", (("head_tilt", 1.0), ("head_tilt_side", 1.0)), (-2.1, 2.1)),
    ("head_limits2_sym", (("head_tilt", 1.0), ("head_tilt_side", -1.0)), (-2.1, 2.1)),
    ("head_limits3", (("head_swivel", 1.0), ("head_tilt", 1.0)), (-2.1, 2.1)),
    ("head_limits3_sym", (("head_swivel", 1.0), ("head_tilt", -1.0)), (-2.1, 2.1)),
)

#: Hinges that get an inactive joint-lock equality (every hinge but the chest pair, as
#: in the reference model); switch one on at run time to lock that joint at 0.
LOCKABLE_HINGES: tuple[str, ...] = tuple(h for h in HINGES if not h.startswith("chest_"))
