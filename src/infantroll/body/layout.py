"""Grow the infant's segments: sizes, positions and masses at one body age.

The rules are those that generate the MIMo roll-over fork's age bodies from the growth
functions (docs/reference.md#growth-rules); they reproduce the 1/3/6/9-month bodies exactly and
extend to any age in [0.5, 24] months. Everything is computed for the left side
(+y); :mod:`infantroll.body.builder` mirrors it for the right.

Notation: M is a measurement in cm; ``_radius(M) = M / (200 pi)`` turns a circumference
into a radius in m, ``_half(M) = M / 200`` a length into a half-length in m.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Literal

from infantroll.body.growth import measurements_at

GeomType = Literal["capsule", "sphere", "box", "cylinder"]
Vec3 = tuple[float, float, float]

#: Torso capsules of the base model: (radius, half-length, z offset) in m; they scale
#: with s_t. x offsets never scale.
_TORSO_BASE = {
    "lb": (0.048, 0.043, 0.005, -0.002),
    "cb": (0.053, 0.035, -0.008, 0.005),
    "ub1": (0.052, 0.035, -0.032, 0.007),
    "ub2": (0.048, 0.039, 0.03, 0.004),
    "ub3": (0.041, 0.047, 0.0, 0.0),
}
#: Densities (kg/m^3) of the base geoms: every age keeps them, so mass follows volume.
DENSITY = MappingProxyType({
    "lb": 1066.93, "cb": 1066.99, "ub1": 919.38, "ub2": 924.18, "ub3": 919.23,
    "head": 1067.08, "eye": 1052.13, "uarm": 1065.54, "larm": 1065.27,
    "hand1": 922.83, "hand2": 881.53, "fingers1": 925.40, "fingers2": 879.94,
    "upper_leg": 1066.71, "lower_leg1": 998.32, "lower_leg2": 996.76,
    "foot1": 834.66, "foot2": 835.71, "foot3": 830.27, "toes1": 785.25, "toes2": 780.50,
})
#: Sizes of the base (~18 month) strength geoms; gear scales by volume relative to these.
BASE_STRENGTH_SIZES: Mapping[str, tuple[GeomType, tuple[float, ...]]] = MappingProxyType({
    "cb": ("capsule", (0.053, 0.035)),
    "ub3": ("capsule", (0.041, 0.047)),
    "head": ("sphere", (0.0735,)),
    "eye": ("sphere", (0.01125,)),
    "uarm": ("capsule", (0.024, 0.0536)),
    "larm": ("capsule", (0.023, 0.037)),
    "hand1": ("box", (0.0281, 0.01, 0.0208)),
    "upper_leg": ("capsule", (0.037, 0.0625)),
    "lower_leg1": ("capsule", (0.029, 0.044)),
    "foot2": ("box", (0.035, 0.025, 0.01)),
})

#: Kobayashi marker positions typed by hand per age in the fork's files
#: (docs/reference.md#analysis-sites; left side shown). At these ages we use them
#: verbatim, elsewhere the ratio rule.
_TABULATED_WRIST = {1.0: (0.021, 0.04984), 3.0: (0.02244, 0.05192), 6.0: (0.02366, 0.056),
                    9.0: (0.0244, 0.0606)}
_TABULATED_ANKLE_Z = {1.0: -0.09796, 3.0: -0.10437, 6.0: -0.1131, 9.0: -0.1213}


#: Base reference measurements (cm): the base MIMo's, which are the Snyder et al. (1977)
#: 16-19-month group means (docs/reference.md#anthropometry). Every ratio rule below
#: divides a measurement at the grown age by its base value.
BASE_CM: Mapping[str, float] = MappingProxyType({
    "hip_breadth": 17.1, "head_circumference": 46.8, "upper_arm_circumference": 14.7,
    "forearm_circumference": 14.5, "maximum_fist_breadth": 5.5, "hand_length": 9.3,
    "hand_breadth": 4.6, "mid_thigh_circumference": 24.4, "knee_sole_length": 21.6,
    "foot_length": 11.9, "foot_breadth": 5.0,
})

# Calibration factors of the fork's growth rules (docs/reference.md#growth-rules). Each
# is the base model's value divided by what its rule gives at the base measurements
# (shoulder-elbow 15.4, elbow-hand 20.7, rump-knee 21.3 cm and BASE_CM), rounded to 8
# significant digits: the fork's generator calibrates every limb rule on the base
# model. With them the rules reproduce the fork's 1/3/6/9-month bodies to 1e-12 m
# (tests/body/test_builder.py). Notation as in the module docstring.
#: Upper-arm capsule half-length: base 0.0536 m / (_half(15.4) - _radius(14.7)).
UPPER_ARM_LENGTH_FACTOR = 0.99992121
#: Forearm capsule half-length: base 0.037 m / (_half(20.7) - _half(9.3) - _radius(14.5)).
FOREARM_LENGTH_FACTOR = 1.0907204
#: Hand body (wrist joint) along the lower arm: base 0.087 m / (0.023 + 2 x 0.037), the
#: base forearm radius plus twice its half-length.
HAND_POSITION_FACTOR = 0.89690722
#: Thigh capsule half-length: base 0.0625 m / (_half(21.3) - _radius(24.4)).
THIGH_LENGTH_FACTOR = 0.92365177
#: Thigh capsule centre below the upper-leg body, in thigh half-lengths: base 0.0645 m /
#: 0.0625 m (exact).
THIGH_CENTRE_FACTOR = 1.032
#: Neck collider radius as a share of the head radius (the fork's age bodies).
NECK_RADIUS_SHARE = 0.25
# Kobayashi markers away from the tabulated ages: the ratios the hand-typed values follow
# (rounded; at 1 month they deviate by up to 0.4 mm), docs/reference.md#analysis-sites.
#: Wrist marker's outward offset, in forearm radii.
WRIST_OUT_RATIO = 1.09
#: Wrist marker's height along the lower arm, as a share of the hand body's.
WRIST_HEIGHT_RATIO = 0.8
#: Ankle marker's depth along the lower leg, as a share of the foot body's.
ANKLE_DEPTH_RATIO = 0.79

def volume(kind: GeomType, size: tuple[float, ...]) -> float:
    """Exact volume (m^3) of a MuJoCo primitive with MuJoCo-convention ``size``."""
    if kind == "sphere":
        return 4.0 / 3.0 * math.pi * size[0] ** 3
    if kind == "capsule":
        r, h = size[0], size[1]
        return 4.0 / 3.0 * math.pi * r**3 + 2.0 * math.pi * r**2 * h
    if kind == "cylinder":
        return 2.0 * math.pi * size[0] ** 2 * size[1]
    if kind == "box":
        return 8.0 * size[0] * size[1] * size[2]
    raise ValueError(f"unknown geom type {kind!r}; allowed: sphere, capsule, cylinder, box")


@dataclass(frozen=True)
class GeomLayout:
    """One geom of the grown body, left side for paired geoms."""

    name: str
    body: str
    kind: GeomType
    size: tuple[float, ...]
    pos: Vec3
    density_key: str | None
    euler_deg: Vec3 | None = None

    @property
    def mass(self) -> float:
        """Mass (kg) = base density x volume; 0 for a massless collider."""
        if self.density_key is None:
            return 0.0
        return DENSITY[self.density_key] * volume(self.kind, self.size)


@dataclass(frozen=True)
class BodyLayout:
    """Positions (in parent frame, m) of bodies, joint anchors, sites, and all geoms."""

    age_months: float
    body_pos: Mapping[str, Vec3]
    joint_anchor: Mapping[str, Vec3]
    site_pos: Mapping[str, Vec3]
    geoms: tuple[GeomLayout, ...]
    strength_volume: Mapping[str, float] = field(repr=False)
    torso_scale: float = 0.0
    head_scale: float = 0.0


def _radius(circumference_cm: float) -> float:
    return circumference_cm / (200.0 * math.pi)


def _half(length_cm: float) -> float:
    return length_cm / 200.0


@dataclass
class _Parts:
    """What the growth steps fill in, in the order the builder reads it."""

    geoms: list[GeomLayout] = field(default_factory=list)
    body_pos: dict[str, Vec3] = field(default_factory=dict)
    anchors: dict[str, Vec3] = field(default_factory=dict)
    sites: dict[str, Vec3] = field(default_factory=dict)


@dataclass(frozen=True)
class _Scales:
    """Scale factors of one age: torso, head, and the hand's and foot's half-heights."""

    torso: float
    head: float
    hand_hh: float
    foot_fh: float


def _scales(m: Mapping[str, float]) -> _Scales:
    """s_t, s_h and the hand and foot half-heights (m), which have no measurement."""
    b = BASE_CM
    return _Scales(
        torso=m["hip_breadth"] / b["hip_breadth"],
        head=m["head_circumference"] / b["head_circumference"],
        hand_hh=0.01 * (m["hand_length"] + m["hand_breadth"])
        / (b["hand_length"] + b["hand_breadth"]),
        foot_fh=0.01 * (m["foot_length"] + m["foot_breadth"])
        / (b["foot_length"] + b["foot_breadth"]))


def grow(age_months: float) -> BodyLayout:
    """Apply the growth rules at ``age_months`` (validated; see :func:`check_age`)."""
    m = measurements_at(age_months)
    age = float(age_months)
    scales = _scales(m)
    parts = _Parts()
    _grow_trunk(parts, scales.torso)
    _grow_head(parts, scales)
    _grow_arm(parts, m, scales, age)
    _grow_leg(parts, m, scales, age)
    by_density = {g.density_key: g for g in parts.geoms}
    strength = {key: volume(by_density[key].kind, by_density[key].size)
                for key in BASE_STRENGTH_SIZES}
    return BodyLayout(age, MappingProxyType(parts.body_pos), MappingProxyType(parts.anchors),
                      MappingProxyType(parts.sites), tuple(parts.geoms),
                      MappingProxyType(strength), scales.torso, scales.head)


def _grow_trunk(parts: _Parts, s_t: float) -> None:
    """Five transverse capsules (axis along y), all scaled by hip breadth."""
    torso_body = {"lb": "hip", "cb": "lower_body", "ub1": "upper_body", "ub2": "upper_body",
                  "ub3": "chest"}
    torso: dict[str, tuple[float, float]] = {}
    for name, (r, h, z, x) in _TORSO_BASE.items():
        torso[name] = (r * s_t, h * s_t)
        parts.geoms.append(GeomLayout(name, torso_body[name], "capsule", torso[name],
                                      (x, 0.0, z * s_t), name, (90.0, 0.0, 0.0)))
    parts.body_pos["lower_body"] = (0.002, 0.0, 0.076 * s_t)
    parts.body_pos["upper_body"] = (-0.002, 0.0, 0.091 * s_t)
    parts.body_pos["chest"] = (0.0, 0.0, 0.09 * s_t)
    for j in ("hip_lean1", "hip_rot1", "hip_bend1"):
        parts.anchors[j] = (0.0, 0.0, -torso["cb"][0])
    for j in ("hip_lean2", "hip_rot2", "hip_bend2"):
        parts.anchors[j] = (0.0, 0.0, -torso["ub1"][0])
    r_ub1 = torso["ub1"][0]
    parts.sites["KOBAYASHI_Torso"] = (r_ub1, 0.0, r_ub1)


def _grow_head(parts: _Parts, scales: _Scales) -> None:
    """Head, eyes and the neck collider."""
    s_h = scales.head
    r_head = 0.0735 * s_h
    head_z = 0.131 * scales.torso + 2e-6
    parts.body_pos["head"] = (0.0, 0.0, head_z)
    parts.geoms.append(GeomLayout("head", "head", "sphere", (r_head,),
                                  (0.01 * s_h, 0.0, r_head), "head"))
    # A massless ball at the head pivot keeps the head from sinking into the trunk.
    parts.geoms.append(GeomLayout("neck", "upper_body", "capsule",
                                  (NECK_RADIUS_SHARE * r_head, 1e-6),
                                  (0.0, 0.0, head_z - 1e-6), None))
    parts.body_pos["left_eye"] = (0.07 * s_h, 0.0245 * s_h, 0.067375 * s_h)
    parts.geoms.append(GeomLayout("geom:left_eye1", "left_eye", "sphere", (0.01125 * s_h,),
                                  (0.0, 0.0, 0.0), "eye"))
    parts.anchors["head_tilt"] = (0.0, 0.0, 0.01225 * s_h)
    parts.anchors["head_tilt_side"] = (0.0, 0.0, 0.0245 * s_h)
    parts.sites["vestibular"] = (0.01, 0.0, r_head)


def _grow_arm(parts: _Parts, m: Mapping[str, float], scales: _Scales, age: float) -> None:
    """Upper arm, forearm, hand and the wrist marker."""
    b = BASE_CM
    r_uarm = 0.024 * m["upper_arm_circumference"] / b["upper_arm_circumference"]
    h_uarm = UPPER_ARM_LENGTH_FACTOR * (_half(m["shoulder_elbow_length"])
                                        - _radius(m["upper_arm_circumference"]))
    parts.body_pos["left_upper_arm"] = (0.0, 0.088 * scales.torso + 0.25 * r_uarm, 0.0)
    parts.geoms.append(GeomLayout("left_uarm1", "left_upper_arm", "capsule", (r_uarm, h_uarm),
                                  (0.0, 0.0, h_uarm), "uarm"))
    parts.body_pos["left_lower_arm"] = (0.0, 0.0, 2.0 * h_uarm)
    r_larm = 0.023 * m["forearm_circumference"] / b["forearm_circumference"]
    h_larm = FOREARM_LENGTH_FACTOR * (_half(m["elbow_hand_length"]) - _half(m["hand_length"])
                                      - _radius(m["forearm_circumference"]))
    parts.geoms.append(GeomLayout("left_larm", "left_lower_arm", "capsule", (r_larm, h_larm),
                                  (0.0, 0.0, h_larm), "larm"))
    hand_z = HAND_POSITION_FACTOR * (r_larm + 2.0 * h_larm)
    parts.body_pos["left_hand"] = (0.0, 0.0, hand_z)
    _grow_hand(parts, m, scales.hand_hh)
    wrist = _TABULATED_WRIST.get(age, (WRIST_OUT_RATIO * r_larm, WRIST_HEIGHT_RATIO * hand_z))
    # The arm hangs rotated by -170 deg about x, so the outer side is local -y on the left.
    parts.sites["KOBAYASHI_LWrist"] = (0.0, -wrist[0], wrist[1])


def _grow_hand(parts: _Parts, m: Mapping[str, float], hand_hh: float) -> None:
    """Palm box and knuckle cylinder, finger box and finger-tip cylinder."""
    b = BASE_CM
    hand1 = (0.0281 * m["maximum_fist_breadth"] / b["maximum_fist_breadth"], hand_hh,
             0.0208 * m["hand_length"] / b["hand_length"])
    parts.geoms.append(GeomLayout("geom:left_hand1", "left_hand", "box", hand1,
                                  (hand_hh / 2, 0.0, hand1[2]), "hand1"))
    parts.geoms.append(GeomLayout("geom:left_hand2", "left_hand", "cylinder",
                                  (hand_hh + 0.0002, hand1[0]),
                                  (hand_hh / 2, 0.0, 2 * hand1[2]), "hand2", (0.0, 90.0, 0.0)))
    parts.body_pos["left_fingers"] = (0.0, 0.0, 2.0 * hand1[2])
    fingers1 = (_half(m["hand_breadth"]) - 0.0002, hand_hh,
                0.0207 * m["hand_length"] / b["hand_length"])
    parts.geoms.append(GeomLayout("geom:left_fingers1", "left_fingers", "box", fingers1,
                                  (0.0, 0.0, fingers1[2]), "fingers1"))
    parts.geoms.append(GeomLayout("geom:left_fingers2", "left_fingers", "cylinder",
                                  (hand_hh + 0.0002, _half(m["hand_breadth"])),
                                  (0.0, 0.0, 2 * fingers1[2]), "fingers2", (0.0, 90.0, 0.0)))


def _grow_leg(parts: _Parts, m: Mapping[str, float], scales: _Scales, age: float) -> None:
    """Thigh, the two shank capsules, the ankle marker and the foot."""
    b = BASE_CM
    parts.body_pos["left_upper_leg"] = (0.005, 0.051 * scales.torso, -0.007)
    r_thigh = 0.037 * m["mid_thigh_circumference"] / b["mid_thigh_circumference"]
    h_thigh = THIGH_LENGTH_FACTOR * (_half(m["rump_knee_length"])
                                     - _radius(m["mid_thigh_circumference"]))
    parts.geoms.append(GeomLayout("geom:left_upper_leg1", "left_upper_leg", "capsule",
                                  (r_thigh, h_thigh), (0.0, 0.0, -THIGH_CENTRE_FACTOR * h_thigh),
                                  "upper_leg"))
    parts.body_pos["left_lower_leg"] = (0.0, 0.0, -(2.0 * r_thigh + h_thigh))
    h1 = 0.044 * m["knee_sole_length"] / b["knee_sole_length"]
    r_ankle = _radius(m["ankle_circumference"])
    parts.geoms.append(GeomLayout("geom:left_lower_leg1", "left_lower_leg", "capsule",
                                  (_radius(m["calf_circumference"]), h1), (0.0, 0.0, -h1),
                                  "lower_leg1"))
    parts.geoms.append(GeomLayout("geom:left_lower_leg2", "left_lower_leg", "capsule",
                                  (r_ankle, 0.028 * m["knee_sole_length"] / b["knee_sole_length"]),
                                  (0.0, 0.0, -3.0 * h1), "lower_leg2"))
    parts.body_pos["left_foot"] = (0.0, 0.0, -4.0 * h1)
    ankle_z = _TABULATED_ANKLE_Z.get(age, -ANKLE_DEPTH_RATIO * 4.0 * h1)
    parts.sites["KOBAYASHI_LAnkle"] = (r_ankle, 0.0, ankle_z)
    _grow_foot(parts, m, scales.foot_fh)


def _grow_foot(parts: _Parts, m: Mapping[str, float], foot_fh: float) -> None:
    """Heel and ball cylinders around the sole box, then the toes."""
    b = BASE_CM
    for j in ("foot1", "foot2", "foot3"):
        parts.anchors[f"left_{j}"] = (0.0, 0.0, 1.5 * foot_fh)
    fx = 0.035 * m["foot_length"] / b["foot_length"]
    fb = _half(m["foot_breadth"])
    tx = 0.007 * m["foot_length"] / b["foot_length"]
    parts.geoms += [
        GeomLayout("geom:left_foot1", "left_foot", "cylinder", (fb - 0.0001, foot_fh - 0.0001),
                   (-fx * 16 / 35, 0.0, 0.0), "foot1"),
        GeomLayout("geom:left_foot2", "left_foot", "box", (fx, fb, foot_fh),
                   (fx * 19 / 35, 0.0, 0.0), "foot2"),
        GeomLayout("geom:left_foot3", "left_foot", "cylinder", (foot_fh - 0.0001, fb - 0.0002),
                   (fx * 54 / 35, 0.0, 0.0), "foot3", (90.0, 0.0, 0.0)),
    ]
    parts.body_pos["left_toes"] = (fx * 54 / 35, 0.0, 0.0)
    parts.geoms += [
        GeomLayout("geom:left_toes1", "left_toes", "box", (tx, fb - 0.0001, foot_fh - 0.0001),
                   (tx, 0.0, 0.0), "toes1"),
        GeomLayout("geom:left_toes2", "left_toes", "cylinder", (foot_fh, fb),
                   (2 * tx, 0.0, 0.0), "toes2", (90.0, 0.0, 0.0)),
    ]


def strength_ratio(age_months: float) -> Mapping[str, float]:
    """Volume of each strength geom at ``age_months`` relative to the base model."""
    grown = grow(age_months).strength_volume
    return MappingProxyType({key: grown[key] / volume(*BASE_STRENGTH_SIZES[key])
                             for key in BASE_STRENGTH_SIZES})
