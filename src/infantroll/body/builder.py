"""Assemble the infant and its scene as an in-memory ``mujoco.MjSpec``.

No XML or temporary files are involved, so any number of processes can build bodies
at once. Body age sets geometry and mass (:func:`infantroll.body.layout.grow`);
actuation age sets only the motor gears (volume ratio; docs/reference.md#motors-and-strength).
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from infantroll import constants as C
from infantroll.body.growth import check_age
from infantroll.body.layout import BodyLayout, GeomLayout, grow, strength_ratio
from infantroll.body.scene import SceneOptions, solver_options
from infantroll.body.tables import (
    HINGE_TABLE,
    LOCKABLE_HINGES,
    MOTOR_TABLE,
    TENDON_TABLE,
)

_GEOM_TYPE = {
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
}
#: Contact properties of the infant's skin (class defaults of the reference model).
_SKIN_FRICTION = (1.0, 0.005, 0.0002)
_GRIP_FRICTION = {"fingers": (5.0, 0.02, 0.01), "foot2": (2.0, 0.02, 0.01),
                  "foot3": (2.0, 0.02, 0.01), "toes": (2.0, 0.02, 0.01)}
_SKIN_SOLREF = (0.005, 1.0)
_SKIN_SOLIMP = (0.95, 0.99, 0.001, 0.5, 1.0)
_LIMIT_SOLREF = (0.02, 1.0)
_LIMIT_SOLIMP = (0.98, 0.99, 0.001, 0.5, 1.0)
_SKIN_RGBA = (0.94, 0.78, 0.66, 1.0)
_SUIT_RGBA = (0.33, 0.55, 0.82, 1.0)
_SUIT_GEOMS = {"lb", "cb", "ub1", "ub2", "ub3", "upper_leg1"}
_EYE_RGBA = (0.15, 0.12, 0.1, 1.0)
#: Initial root pose of the scene file: prone at 0.35 m (every reset overrides it).
_ROOT_POS = (0.0, 0.0, 0.35)
_ROOT_EULER_DEG = (0.0, 90.0, 0.0)


def _quat(euler_deg: tuple[float, float, float]) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_euler2Quat(quat, np.deg2rad(euler_deg), "xyz")
    return quat


def _mirror(vec: tuple[float, float, float], side: str) -> list[float]:
    return [vec[0], -vec[1] if side == "right" else vec[1], vec[2]]


def _side_name(left_name: str, side: str) -> str:
    return left_name.replace("left", side, 1)


def _friction(name: str) -> tuple[float, float, float]:
    for key, value in _GRIP_FRICTION.items():
        if key in name:
            return value
    return _SKIN_FRICTION


def _add_geom(body: Any, geom: GeomLayout, name: str, side: str) -> None:
    g = body.add_geom(name=name, type=_GEOM_TYPE[geom.kind], pos=_mirror(geom.pos, side))
    g.size[: len(geom.size)] = geom.size
    if geom.euler_deg is not None:
        g.quat = _quat(geom.euler_deg)
    g.mass = geom.mass
    g.condim = 3
    g.friction = _friction(name)
    g.solref = _SKIN_SOLREF
    g.solimp = _SKIN_SOLIMP
    g.rgba = _EYE_RGBA if "eye" in name else (
        _SUIT_RGBA if any(name.endswith(s) for s in _SUIT_GEOMS) else _SKIN_RGBA)
    if name == "cb":
        g.contype, g.conaffinity = 0, 1  # belly does not push into the thighs
    elif "upper_leg" in name:
        g.contype, g.conaffinity = 2, 3


def _add_hinges(body: Any, body_name: str, layout: BodyLayout) -> None:
    for hinge in HINGE_TABLE:
        if hinge.body != body_name:
            continue
        anchor_key = hinge.name if hinge.name in layout.joint_anchor else (
            hinge.name.replace("right", "left", 1))
        anchor = layout.joint_anchor.get(anchor_key, (0.0, 0.0, 0.0))
        body.add_joint(
            name=C.JOINT_PREFIX + hinge.name,
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=np.asarray(hinge.axis, float) / np.linalg.norm(hinge.axis),
            pos=list(anchor),
            range=np.deg2rad(hinge.range_deg),
            limited=mujoco.mjtLimited.mjLIMITED_TRUE,
            stiffness=hinge.stiffness,
            damping=hinge.damping,
            frictionloss=hinge.frictionloss,
            armature=hinge.armature,
            springref=math.radians(hinge.springref_deg),
            solref_limit=_LIMIT_SOLREF,
            solimp_limit=_LIMIT_SOLIMP,
        )


#: Kinematic tree (body, parent), children in model order; ``{side}`` bodies are built
#: right then left, which fixes the joint order of docs/reference.md#joints.
_TRUNK_TREE = (("lower_body", "hip"), ("upper_body", "lower_body"), ("chest", "upper_body"))
_ARM_TREE = (("upper_arm", "chest"), ("lower_arm", "upper_arm"), ("hand", "lower_arm"),
             ("fingers", "hand"))
_HEAD_TREE = (("head", "upper_body"), ("left_eye", "head"), ("right_eye", "head"))
_LEG_TREE = (("upper_leg", "hip"), ("lower_leg", "upper_leg"), ("foot", "lower_leg"),
             ("toes", "foot"))


def _tree_order() -> list[tuple[str, str, str]]:
    """(body, parent, side) in the depth-first order MuJoCo will number them."""
    order = [(b, p, "left") for b, p in _TRUNK_TREE]
    for side in C.SIDES:
        order += [(f"{side}_{b}", p if p in ("chest", "hip") else f"{side}_{p}", side)
                  for b, p in _ARM_TREE]
    order += [(b, p, "right" if b.startswith("right") else "left") for b, p in _HEAD_TREE]
    for side in C.SIDES:
        order += [(f"{side}_{b}", p if p in ("chest", "hip") else f"{side}_{p}", side)
                  for b, p in _LEG_TREE]
    return order


def _add_infant(spec: mujoco.MjSpec, layout: BodyLayout) -> None:
    root = spec.worldbody.add_body(name=C.ROOT_BODY, pos=list(_ROOT_POS),
                                   quat=_quat(_ROOT_EULER_DEG))
    root.add_freejoint(name=C.ROOT_JOINT)
    bodies = {"hip": root.add_body(name="hip")}
    for name, parent, side in _tree_order():
        left_name = name.replace("right", "left", 1)
        pos = _mirror(layout.body_pos.get(left_name, (0.0, 0.0, 0.0)), side)
        body = bodies[parent].add_body(name=name, pos=pos)
        if name.endswith("upper_arm"):
            # The arms hang along local +z, 10 degrees outwards.
            body.quat = _quat((170.0 if side == "right" else -170.0, 0.0, 0.0))
        bodies[name] = body
    for geom in layout.geoms:
        for side in (C.SIDES if "left" in geom.body else ("left",)):
            body_name = _side_name(geom.body, side)
            _add_geom(bodies[body_name], geom, _side_name(geom.name, side), side)
    for name, body in bodies.items():
        _add_hinges(body, name, layout)
    _add_sites(bodies, layout)


def _add_sites(bodies: dict[str, Any], layout: BodyLayout) -> None:
    for sensor, body in C.TORQUE_SENSORS:
        bodies[body].add_site(name=f"torque_{sensor}", size=[0.01, 0, 0])
    bodies["head"].add_site(name=C.VESTIBULAR_SITE, pos=list(layout.site_pos["vestibular"]),
                            size=[0.01, 0, 0])
    for _, site, body in C.ANALYSIS_SITES:
        side = "right" if body.startswith("right") else "left"
        left_site = site.replace("KOBAYASHI_R", "KOBAYASHI_L")
        bodies[body].add_site(name=site, pos=_mirror(layout.site_pos[left_site], side),
                              size=[0.008, 0, 0], rgba=[0.9, 0.1, 0.1, 1])


def _add_sensors(spec: mujoco.MjSpec) -> None:
    site = mujoco.mjtObj.mjOBJ_SITE
    for sensor, _ in C.TORQUE_SENSORS:
        spec.add_sensor(name=C.TORQUE_SENSOR_PREFIX + sensor, type=mujoco.mjtSensor.mjSENS_TORQUE,
                        objtype=site, objname=f"torque_{sensor}")
    spec.add_sensor(name=C.VESTIBULAR_ACC_SENSOR, type=mujoco.mjtSensor.mjSENS_ACCELEROMETER,
                    objtype=site, objname=C.VESTIBULAR_SITE)
    spec.add_sensor(name=C.VESTIBULAR_GYRO_SENSOR, type=mujoco.mjtSensor.mjSENS_GYRO,
                    objtype=site, objname=C.VESTIBULAR_SITE)
    for key, site_name, _ in C.ANALYSIS_SITES:
        spec.add_sensor(name=C.ANALYSIS_SENSOR_PREFIX + key,
                        type=mujoco.mjtSensor.mjSENS_FRAMELINVEL, objtype=site, objname=site_name)


def _delay(element: Any, delay_ms: float, timestep: float) -> None:
    """Give a sensor or actuator a native delay buffer (zero-order hold)."""
    if delay_ms <= 0:
        return
    delay = delay_ms / 1000.0
    # The simulation clock accumulates rounding error (t += timestep), so "now - delay"
    # can land a hair before the sample it means, and zero-order hold would then return
    # the sample one step older. Shortening the delay by far less than a step makes the
    # lookup land just after the intended sample instead.
    element.delay = delay - DELAY_GUARD_S
    # One sample per physics step spans the delay; two spare samples for the edges.
    element.nsample = int(round(delay / timestep)) + 2
    element.interp = 0


def _add_sensed_hinges(spec: mujoco.MjSpec, delay_ms: float, timestep: float) -> None:
    """Hinge angle and velocity sensors, delayed one physics step less than the others.

    MuJoCo evaluates sensors at the start of a physics step, so the torque and vestibular
    sensors the env reads after a control step already describe the state one step
    before ``qpos``; for the hinge blocks to be as old as the rest, their buffer is one
    step shorter. With ``delay_ms`` equal to one step they are read undelayed.
    """
    joint = mujoco.mjtObj.mjOBJ_JOINT
    for prefix, kind in ((C.SENSED_QPOS_PREFIX, mujoco.mjtSensor.mjSENS_JOINTPOS),
                         (C.SENSED_QVEL_PREFIX, mujoco.mjtSensor.mjSENS_JOINTVEL)):
        for name in C.JOINT_NAMES:
            sensor = spec.add_sensor(name=prefix + name.removeprefix(C.JOINT_PREFIX),
                                     type=kind, objtype=joint, objname=name)
            _delay(sensor, delay_ms - 1000.0 * timestep, timestep)


def _body_frame_extent(geom: Any) -> np.ndarray:
    """Half-extents (3,) of a geom's bounding box in its body's frame."""
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, np.asarray(geom.quat, float))
    rot = np.abs(rot.reshape(3, 3))
    size = np.asarray(geom.size, float)
    if geom.type == mujoco.mjtGeom.mjGEOM_SPHERE:
        return np.full(3, size[0])
    if geom.type == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return size[0] + size[1] * rot[:, 2]
    if geom.type == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return size[1] * rot[:, 2] + size[0] * np.sqrt(np.clip(1.0 - rot[:, 2] ** 2, 0, 1))
    return rot @ size[:3]


#: Seconds by which native delays are shortened against clock rounding (see _delay).
DELAY_GUARD_S = 1e-7
#: Touch sites extend this far (m) beyond their geom, so that contact points, which lie
#: inside the penetration, fall within them.
TOUCH_MARGIN = 0.01


def _add_touch(spec: mujoco.MjSpec, delay_ms: float, timestep: float) -> None:
    """One box site per geom (per half for trunk geoms) and a touch sensor on each.

    Sensors are added in :data:`~infantroll.constants.TOUCH_SEGMENTS` order, so each
    segment's sensors are contiguous in ``sensordata``; a touch sensor sums the normal
    force of contacts of its body's geoms whose point lies inside the site.
    """
    bodies = {b.name: b for b in spec.bodies}
    site_type = mujoco.mjtObj.mjOBJ_SITE
    for segment, body_names in C.TOUCH_SEGMENTS:
        half = segment.rsplit("_", 1)[-1] if body_names[0] in C.TRUNK_TOUCH_BODIES else ""
        k = 0
        for body_name in body_names:
            body = bodies[body_name]
            for geom in body.geoms:
                extent = _body_frame_extent(geom) + TOUCH_MARGIN
                centre = np.asarray(geom.pos, float).copy()
                if half:  # split the box at the geom centre along the belly axis
                    extent[0] *= 0.5
                    centre[0] += extent[0] if half == "belly" else -extent[0]
                site = body.add_site(name=f"touch_{segment}_{k}", pos=list(centre),
                                     type=mujoco.mjtGeom.mjGEOM_BOX, size=list(extent),
                                     group=4, rgba=[0.2, 0.8, 0.2, 0.3])
                sensor = spec.add_sensor(name=f"{C.TOUCH_SENSOR_PREFIX}{segment}_{k}",
                                         type=mujoco.mjtSensor.mjSENS_TOUCH, objtype=site_type,
                                         objname=site.name)
                _delay(sensor, delay_ms, timestep)
                k += 1


def _delay_observed_sensors(spec: mujoco.MjSpec, delay_ms: float, timestep: float) -> None:
    for sensor in spec.sensors:
        if sensor.name.startswith(C.TORQUE_SENSOR_PREFIX) or sensor.name in (
                C.VESTIBULAR_ACC_SENSOR, C.VESTIBULAR_GYRO_SENSOR):
            _delay(sensor, delay_ms, timestep)


def _add_actuators(spec: mujoco.MjSpec, actuation_age: float, delay_ms: float = 0.0) -> None:
    ratio = strength_ratio(actuation_age)
    timestep = spec.option.timestep
    for motor in MOTOR_TABLE:
        actuator = spec.add_actuator(
            name=C.ACTUATOR_PREFIX + motor.name,
            target=C.JOINT_PREFIX + motor.joint,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gear=[motor.base_gear * ratio[motor.strength_geom], 0, 0, 0, 0, 0],
            ctrlrange=[-1.0, 1.0],
            ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE,
            forcerange=list(motor.forcerange),
            forcelimited=mujoco.mjtLimited.mjLIMITED_TRUE,
        )
        _delay(actuator, delay_ms, timestep)


def _add_constraints(spec: mujoco.MjSpec, options: SceneOptions) -> None:
    for name, coefs, limits in TENDON_TABLE:
        tendon = spec.add_tendon(name=name, limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                                 range=list(limits))
        for hinge, coef in coefs:
            tendon.wrap_joint(C.JOINT_PREFIX + hinge, coef)
    for eye in ("left_eye", "right_eye"):
        spec.add_equality(type=mujoco.mjtEq.mjEQ_WELD, objtype=mujoco.mjtObj.mjOBJ_BODY,
                          name1=eye, name2="head")
        spec.add_exclude(bodyname1=eye, bodyname2="upper_body")
    for hinge in LOCKABLE_HINGES:
        spec.add_equality(name=f"lock:{hinge}", type=mujoco.mjtEq.mjEQ_JOINT,
                          objtype=mujoco.mjtObj.mjOBJ_JOINT, name1=C.JOINT_PREFIX + hinge,
                          active=False, data=[0, 1, 0, 0, 0] + [0] * 7)
    # Frictionless pelvis-abdomen contact keeps the infant from sticking to himself.
    spec.add_pair(geomname1="lb", geomname2="ub1", condim=1)
    if not options.head_chest_contact:
        spec.add_exclude(bodyname1="head", bodyname2="chest")


def _add_arena(spec: mujoco.MjSpec, layout: BodyLayout, options: SceneOptions) -> None:
    spec.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, width=512, height=512,
                     rgb1=[0.82, 0.84, 0.86], rgb2=[0.72, 0.75, 0.78])
    mat = spec.add_material(name="grid", texrepeat=[8, 8], reflectance=0.05, specular=0.1,
                            shininess=0.1)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    floor = spec.worldbody.add_geom(
        name=C.FLOOR_GEOM, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.25], material="grid",
        condim=3, friction=[options.floor_friction, 0.005, 0.0001], solref=[0.02, 1.0],
        solimp=[0.9, 0.95, 0.001, 0.5, 2.0])
    if options.floor_tilt_deg != (0.0, 0.0):
        floor.quat = floor_quat(options.floor_tilt_deg)
    spec.worldbody.add_light(name="key", pos=[0.5, -0.5, 2.0], dir=[-0.25, 0.25, -1],
                             diffuse=[0.5, 0.5, 0.5], castshadow=True)
    spec.worldbody.add_light(name="fill", pos=[-0.5, 0.5, 2.0], dir=[0.25, -0.25, -1],
                             diffuse=[0.2, 0.2, 0.2], castshadow=False)
    # Cameras keep the infant's centre of mass in view; distances scale with body size.
    size = 0.1 + layout.body_pos["upper_body"][2] + layout.body_pos["lower_body"][2] * 4
    tracking = {"side": (0.0, -2.0 * size, 0.7 * size),
                "corner": (1.8 * size, -1.8 * size, 1.4 * size),
                "closeup": (0.6 * size, -1.2 * size, 0.7 * size)}
    for name in C.CAMERAS:
        if name in tracking:
            spec.worldbody.add_camera(name=name, pos=list(tracking[name]), targetbody="hip",
                                      fovy=45.0, mode=mujoco.mjtCamLight.mjCAMLIGHT_TARGETBODYCOM)
            continue
        # Looking straight down, a tracking camera spins with tiny hip offsets; a fixed
        # one with the head to the left frames the whole roll.
        top = spec.worldbody.add_camera(name=name, pos=[-0.2 * size, 0.0, 2.3 * size + 0.05],
                                        fovy=45.0, mode=mujoco.mjtCamLight.mjCAMLIGHT_FIXED)
        top.alt.type = mujoco.mjtOrientation.mjORIENTATION_XYAXES
        top.alt.xyaxes = [1, 0, 0, 0, 1, 0]
    spec.visual.headlight.ambient = [0.15, 0.15, 0.15]
    spec.visual.headlight.diffuse = [0.3, 0.3, 0.3]
    spec.visual.headlight.specular = [0.1, 0.1, 0.1]
    spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, width=256, height=256,
                     rgb1=[0.95, 0.96, 0.98], rgb2=[0.6, 0.7, 0.8])
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960


def floor_quat(tilt_deg: tuple[float, float]) -> np.ndarray:
    """Quaternion of the floor tilted about world x, then world y (degrees)."""
    qx, qy, out = np.zeros(4), np.zeros(4), np.zeros(4)
    mujoco.mju_axisAngle2Quat(qx, np.array([1.0, 0.0, 0.0]), math.radians(tilt_deg[0]))
    mujoco.mju_axisAngle2Quat(qy, np.array([0.0, 1.0, 0.0]), math.radians(tilt_deg[1]))
    mujoco.mju_mulQuat(out, qy, qx)
    return out


def build_spec(body_age: float = 9, actuation_age: float | None = None,
               **scene: Any) -> mujoco.MjSpec:
    """Grow the infant in its scene as an editable ``MjSpec``.

    Parameters
    ----------
    body_age
        Months; sets sizes and masses (0.5 to 24).
    actuation_age
        Months; sets motor strength only. Defaults to ``body_age``.
    **scene
        Fields of :class:`infantroll.body.scene.SceneOptions` (``physics``,
        ``head_chest_contact``, ``floor_friction``, ``motor_delay_ms``,
        ``sensor_delay_ms``, ``touch``, ``floor_tilt_deg``).

    Raises
    ------
    ValueError
        For an age outside [0.5, 24] months, NaN, or an unknown scene option.
    """
    body_age = check_age(body_age, "body_age")
    actuation_age = body_age if actuation_age is None else check_age(actuation_age,
                                                                     "actuation_age")
    options = SceneOptions.from_kwargs(**scene)
    layout = grow(body_age)
    spec = mujoco.MjSpec()
    spec.modelname = f"infantroll_body{body_age:g}_act{actuation_age:g}"
    spec.compiler.degree = False
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_TRUE
    solver_options(options.physics).apply(spec.option)
    _add_arena(spec, layout, options)
    _add_infant(spec, layout)
    _add_sensors(spec)
    timestep = spec.option.timestep
    if options.sensor_delay_ms > 0:
        _delay_observed_sensors(spec, options.sensor_delay_ms, timestep)
        _add_sensed_hinges(spec, options.sensor_delay_ms, timestep)
    if options.touch == "segments":
        _add_touch(spec, options.sensor_delay_ms, timestep)
    _add_actuators(spec, actuation_age, options.motor_delay_ms)
    _add_constraints(spec, options)
    return spec


def build_model(body_age: float = 9, actuation_age: float | None = None,
                **scene: Any) -> mujoco.MjModel:
    """Compile :func:`build_spec` into an ``MjModel`` (same arguments)."""
    return build_spec(body_age, actuation_age, **scene).compile()
