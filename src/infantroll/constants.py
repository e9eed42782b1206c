"""Every element name of the infant model, in model order.

Names follow the MIMo roll-over fork so that people who know MIMo find their way:
bodies by anatomical name, hinges ``robot:<name>``, motors ``act:<name>``, torque sensors
``proprio:<name>``, analysis velocity sensors ``kobayashi:<name>``. Tuples are in the
order the model and the observation use (docs/reference.md#joints and the next sections).
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

SIDES = ("right", "left")

ROOT_BODY = "mimo_location"
ROOT_JOINT = "mimo_location"
PELVIS_BODY = "hip"
TORSO_BODY = "chest"
HEAD_BODY = "head"
FLOOR_GEOM = "floor"

#: Bodies whose floor contact ends a sitting episode as a fall (``task = "sit"``): the
#: upper trunk and the head. The pelvis (``hip``), the lumbar segment and the legs may
#: touch the floor.
SIT_FALL_BODIES: tuple[str, ...] = ("upper_body", "chest", "head", "left_eye", "right_eye")
#: Bodies whose floor contact means support by the arms (sitting must be without it).
SIT_HAND_BODIES: tuple[str, ...] = tuple(f"{side}_{part}" for side in SIDES
                                         for part in ("hand", "fingers"))

JOINT_PREFIX = "robot:"
ACTUATOR_PREFIX = "act:"
TORQUE_SENSOR_PREFIX = "proprio:"
ANALYSIS_SENSOR_PREFIX = "kobayashi:"


def _arm(side: str) -> tuple[str, ...]:
    return tuple(
        f"{side}_{j}"
        for j in (
            "shoulder_horizontal",
            "shoulder_ad_ab",
            "shoulder_rotation",
            "elbow",
            "hand1",
            "hand2",
            "hand3",
            "fingers",
        )
    )


def _eye(side: str) -> tuple[str, ...]:
    return tuple(f"{side}_eye_{j}" for j in ("horizontal", "vertical", "torsional"))


def _leg(side: str) -> tuple[str, ...]:
    return tuple(
        f"{side}_{j}" for j in ("hip1", "hip2", "hip3", "knee", "foot1", "foot2", "foot3", "toes")
    )


#: The 49 hinges without prefix, in qpos order (body tree order of docs/reference.md#body-segments).
HINGES: tuple[str, ...] = (
    ("hip_lean1", "hip_rot1", "hip_bend1", "hip_lean2", "hip_rot2", "hip_bend2")
    + ("chest_lean", "chest_rot")
    + _arm("right")
    + _arm("left")
    + ("head_swivel", "head_tilt", "head_tilt_side")
    + _eye("left")
    + _eye("right")
    + _leg("right")
    + _leg("left")
)
JOINT_NAMES: tuple[str, ...] = tuple(JOINT_PREFIX + h for h in HINGES)

#: Passive lumbar hinges: no motor, coupled to the ``*1`` hinges by tendons.
PASSIVE_HINGES = ("hip_lean2", "hip_rot2", "hip_bend2")


def _arm_motors(side: str) -> tuple[str, ...]:
    return tuple(
        f"{side}_{m}"
        for m in (
            "shoulder_horizontal",
            "shoulder_abduction",
            "shoulder_internal",
            "elbow",
            "wrist_rotation",
            "wrist_flexion",
            "wrist_ulnar",
            "fingers",
        )
    )


def _leg_motors(side: str) -> tuple[str, ...]:
    return tuple(
        f"{side}_{m}"
        for m in (
            "hip_flex",
            "hip_abduction",
            "hip_rotation",
            "knee",
            "foot_flexion",
            "foot_inversion",
            "foot_rotation",
            "toes",
        )
    )


#: The 46 motors without prefix, in action order (docs/reference.md#motors-and-strength).
MOTORS: tuple[str, ...] = (
    ("hip_bend", "hip_twist", "hip_lean", "chest_twist", "chest_lean")
    + ("head_swivel", "head_tilt", "head_tilt_side")
    + _eye("left")
    + _eye("right")
    + _arm_motors("right")
    + _arm_motors("left")
    + _leg_motors("right")
    + _leg_motors("left")
)
ACTUATOR_NAMES: tuple[str, ...] = tuple(ACTUATOR_PREFIX + m for m in MOTORS)

#: Torque sensors (name without prefix, body whose joint to its parent is measured),
#: in observation order (docs/reference.md#proprioception).
TORQUE_SENSORS: tuple[tuple[str, str], ...] = (
    ("neck", "head"),
    ("left_eye", "left_eye"),
    ("right_eye", "right_eye"),
    ("chest", "chest"),
    ("trunk_upper", "upper_body"),
    ("trunk_lower", "lower_body"),
) + tuple(
    (f"{side}_{part}", f"{side}_{body}")
    for side in SIDES
    for part, body in (
        ("shoulder", "upper_arm"),
        ("elbow", "lower_arm"),
        ("wrist", "hand"),
        ("fingers", "fingers"),
    )
) + tuple(
    (f"{side}_{part}", f"{side}_{body}")
    for side in SIDES
    for part, body in (
        ("hip", "upper_leg"),
        ("knee", "lower_leg"),
        ("ankle", "foot"),
        ("toes", "toes"),
    )
)

VESTIBULAR_SITE = "vestibular"
VESTIBULAR_ACC_SENSOR = "vestibular_acc"
VESTIBULAR_GYRO_SENSOR = "vestibular_gyro"

#: Analysis markers (key used by the analysis, MuJoCo site name, body), as in
#: Kobayashi et al. (2016): torso, wrists, ankles.
ANALYSIS_SITES: tuple[tuple[str, str, str], ...] = (
    ("torso", "KOBAYASHI_Torso", "upper_body"),
    ("left_wrist", "KOBAYASHI_LWrist", "left_lower_arm"),
    ("right_wrist", "KOBAYASHI_RWrist", "right_lower_arm"),
    ("left_ankle", "KOBAYASHI_LAnkle", "left_lower_leg"),
    ("right_ankle", "KOBAYASHI_RAnkle", "right_lower_leg"),
)
ANALYSIS_SITE_KEYS: tuple[str, ...] = tuple(k for k, _, _ in ANALYSIS_SITES)

#: Actuators (without prefix, left side shown as ``{side}``) that form each body-part
#: chain in the actuation analysis (the authors' grouping, docs/reference.md#actuation-groups).
ACTUATION_CHAINS: Mapping[str, tuple[str, ...]] = MappingProxyType({
    "torso": ("chest_twist", "chest_lean"),
    "hip": ("hip_bend", "hip_twist", "hip_lean"),
    "arm": ("{side}_shoulder_horizontal", "{side}_shoulder_abduction",
            "{side}_shoulder_internal", "{side}_elbow"),
    "leg": ("{side}_hip_flex", "{side}_hip_abduction", "{side}_hip_rotation", "{side}_knee"),
})

CAMERAS = ("side", "top", "corner", "closeup")

#: Hinge angle / velocity sensors that exist only when a sensor delay is set: MuJoCo
#: delays sensors, not ``qpos``, so the delayed observation reads these instead.
SENSED_QPOS_PREFIX = "sensed_qpos:"
SENSED_QVEL_PREFIX = "sensed_qvel:"
TOUCH_SENSOR_PREFIX = "touch:"
#: Touch segments (``touch = "segments"``) in observation order, with their bodies.
#: Trunk bodies are split into belly (local +x, the belly direction) and back halves,
#: the floor-contact view of a pressure mat (Kobayashi et al. 2021).
TRUNK_TOUCH_BODIES: tuple[str, ...] = ("hip", "lower_body", "upper_body", "chest")
TOUCH_SEGMENTS: tuple[tuple[str, tuple[str, ...]], ...] = (
    (("head", ("head",)),)
    + tuple((f"{b}_{half}", (b,)) for b in TRUNK_TOUCH_BODIES for half in ("back", "belly"))
    + tuple((f"{side}_{part}", bodies)
            for side in SIDES
            for part, bodies in (("upper_arm", (f"{side}_upper_arm",)),
                                 ("lower_arm", (f"{side}_lower_arm",)),
                                 ("hand", (f"{side}_hand", f"{side}_fingers")),
                                 ("upper_leg", (f"{side}_upper_leg",)),
                                 ("lower_leg", (f"{side}_lower_leg",)),
                                 ("foot", (f"{side}_foot", f"{side}_toes"))))
)
TOUCH_SEGMENT_NAMES: tuple[str, ...] = tuple(name for name, _ in TOUCH_SEGMENTS)
