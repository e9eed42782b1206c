import math
import time
from concurrent.futures import ProcessPoolExecutor

import mujoco
import numpy as np
import pytest

from infantroll import constants as C
from infantroll.body import body_stats, build_model, build_spec
from infantroll.body.pose import place_lying

AGES = (1, 3, 6, 9)
SPEC_MASS = {1: 4.96126, 3: 6.52359, 6: 7.92070, 9: 8.95753}
SPEC_HEIGHT = {1: 0.58376, 3: 0.63326, 6: 0.67700, 9: 0.70992}
# Gears per actuation age from docs/reference.md#motors-and-strength.
SPEC_GEAR = {
    "act:right_knee": {1: 4.119054, 3: 5.5819439, 6: 7.0838696, 9: 8.2718426},
    "act:hip_bend": {1: 4.7928499, 3: 6.6050439, 6: 8.0088595, 9: 8.9255696},
    "act:left_hip_flex": {1: 2.938788, 3: 3.5663109, 6: 4.5209161, 9: 5.4982254},
    "act:head_tilt": {1: 1.8428272, 3: 2.3062191, 6: 2.683229, 9: 2.9319908},
    "act:left_shoulder_abduction": {1: 1.8730244, 3: 2.3976132, 6: 2.912328, 9: 3.3214179},
    "act:right_elbow": {1: 1.7555587, 3: 2.1836138, 6: 2.6251716, 9: 2.9922513},
    "act:left_wrist_flexion": {1: 0.52608589, 3: 0.66926219, 6: 0.83571226, 9: 0.96967037},
    "act:chest_twist": {1: 0.16308374, 3: 0.2247463, 6: 0.27251318, 9: 0.30370558},
    "act:right_toes": {1: 0.12257104, 3: 0.14769637, 6: 0.1872929, 9: 0.22866526},
    "act:left_eye_torsional": {1: 0.0020662002, 3: 0.0025857608, 6: 0.0030084688,
                               9: 0.0032873837},
}


@pytest.mark.parametrize("body_age", AGES)
@pytest.mark.parametrize("actuation_age", AGES)
def test_every_age_pair_compiles_with_the_reference_counts(body_age, actuation_age):
    model = build_model(body_age, actuation_age)
    hinges = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    assert (model.nu, len(hinges), model.nq, model.nv) == (46, 49, 56, 55)
    assert model.nbody == 25
    assert [model.actuator(i).name for i in range(model.nu)] == list(C.ACTUATOR_NAMES)
    assert [model.joint(j).name for j in hinges] == list(C.JOINT_NAMES)


@pytest.mark.parametrize("age", AGES)
def test_mass_and_height_match_the_spec(age):
    stats = body_stats(build_model(age))
    assert stats.total_mass == pytest.approx(SPEC_MASS[age], rel=0.02)
    assert stats.standing_height == pytest.approx(SPEC_HEIGHT[age], rel=0.02)
    # The rules reproduce the reference bodies exactly, so the match is far tighter.
    assert stats.total_mass == pytest.approx(SPEC_MASS[age], rel=1e-4)


@pytest.mark.parametrize("age", AGES)
def test_gears_match_the_spec_table(age):
    model = build_model(body_age=6, actuation_age=age)
    for name, per_age in SPEC_GEAR.items():
        assert model.actuator(name).gear[0] == pytest.approx(per_age[age], rel=0.01)
        assert model.actuator(name).gear[0] == pytest.approx(per_age[age], rel=1e-4)


def test_force_ranges_are_asymmetric_as_specified():
    model = build_model(9)
    fr = model.actuator_forcerange
    assert model.actuator("act:right_knee").forcerange.tolist() == [-0.65, 1.0]
    assert model.actuator("act:hip_bend").forcerange.tolist() == [-1.0, 0.765]
    assert int(np.sum((fr[:, 0] != -1) | (fr[:, 1] != 1))) == 24


def test_actuation_age_changes_gears_only():
    weak, strong = build_model(6, 1), build_model(6, 9)
    assert not np.allclose(weak.actuator_gear, strong.actuator_gear)
    for field in ("geom_size", "geom_pos", "body_pos", "body_mass", "jnt_stiffness",
                  "jnt_range", "actuator_forcerange"):
        np.testing.assert_array_equal(getattr(weak, field), getattr(strong, field))


def test_body_age_changes_geometry_and_leaves_gears_alone():
    small, big = build_model(1, 6), build_model(9, 6)
    np.testing.assert_array_equal(small.actuator_gear, big.actuator_gear)
    assert not np.allclose(small.geom_size, big.geom_size)
    assert small.body_subtreemass[1] < big.body_subtreemass[1]
    np.testing.assert_array_equal(small.jnt_stiffness, big.jnt_stiffness)


def test_nine_month_geometry_reproduces_reference_numbers():
    # Our growth fit agrees with the reference fit to ~1e-6 relative, i.e. < 1 um here.
    model = build_model(9)
    expected_size = {"lb": (0.045354947, 0.040630473), "head": (0.070659446,),
                     "left_uarm1": (0.023210154, 0.046319555),
                     "geom:right_upper_leg1": (0.033544736, 0.050521762),
                     "geom:left_foot2": (0.030817901, 0.022267521, 0.0088352607),
                     "neck": (0.017664862, 1e-06)}
    for name, size in expected_size.items():
        np.testing.assert_allclose(model.geom(name).size[: len(size)], size, atol=1e-6)
    assert model.body("left_lower_leg").pos[2] == pytest.approx(-0.11761123, abs=1e-6)
    assert model.body("right_hand").pos[2] == pytest.approx(0.075798602, abs=1e-6)
    assert model.body("left_upper_arm").pos[1] == pytest.approx(0.088953274, abs=1e-6)
    assert model.body("right_upper_arm").pos[1] == pytest.approx(-0.088953274, abs=1e-6)
    np.testing.assert_allclose(model.site("KOBAYASHI_RWrist").pos, (0, 0.0244, 0.0606), atol=1e-12)
    np.testing.assert_allclose(model.site("KOBAYASHI_LWrist").pos, (0, -0.0244, 0.0606), atol=1e-12)
    np.testing.assert_allclose(model.site("KOBAYASHI_LAnkle").pos,
                               (0.020192929, 0, -0.1213), atol=1e-6)
    assert model.joint("robot:hip_lean1").pos[2] == pytest.approx(-0.05007942, abs=1e-6)
    assert model.joint("robot:left_foot2").pos[2] == pytest.approx(0.013252891, abs=1e-6)
    assert model.geom("head").size[0] == pytest.approx(0.070659446, abs=1e-6)
    assert model.body("head").mass[0] == pytest.approx(1.576878, rel=1e-5)


def test_sensors_tendons_and_constraints():
    model = build_model(9)
    assert model.nsensordata == 22 * 3 + 6 + 5 * 3
    assert model.ntendon == 9
    assert model.neq == 2 + 47
    assert int(model.eq_active0.sum()) == 2  # only the eye welds are on
    assert model.npair == 1 and model.pair_dim[0] == 1
    for camera in C.CAMERAS:
        assert model.camera(camera).id >= 0


def test_head_chest_contact_can_be_excluded():
    default = build_model(9)
    free = build_model(9, head_chest_contact=False)
    assert free.nexclude == default.nexclude + 1


def _settled(model):
    data = mujoco.MjData(model)
    place_lying(model, data, "supine", np.random.default_rng(0).uniform(-0.01, 0.01, 49))
    mujoco.mj_step(model, data, nstep=1000)  # 5 s with zero control
    return data


@pytest.mark.parametrize("age", (1, 9))
def test_lying_supine_without_control_settles_and_stays_supine(age):
    model = build_model(age)
    data = _settled(model)
    assert np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all()
    assert sum(w.number for w in data.warning) == 0
    mujoco.mj_energyVel(model, data)
    assert data.energy[1] < 1e-3  # J
    # Belly axis (local x) of pelvis and chest still points up.
    assert data.body("hip").xmat[6] > 0.95
    assert data.body("chest").xmat[6] > 0.95
    # At rest the vestibular accelerometer reads gravity out of the face (head +x).
    assert data.sensor("vestibular_acc").data[0] == pytest.approx(9.7, abs=0.3)


def test_building_a_model_is_fast():
    build_model(9)  # warm caches
    times = []
    for _ in range(3):
        start = time.perf_counter()
        build_model(6, 3)
        times.append(time.perf_counter() - start)
    assert min(times) < 0.3


def _xml(ages):
    return build_spec(*ages).to_xml()


def test_parallel_builds_do_not_interfere():
    jobs = [(1, 9), (9, 1), (3, 6), (6, 3)] * 2
    with ProcessPoolExecutor(max_workers=2) as pool:
        parallel = list(pool.map(_xml, jobs))
    assert parallel == [_xml(j) for j in jobs]


@pytest.mark.parametrize("bad", [0, -1, float("nan"), 30, "nine"])
def test_bad_ages_raise_value_error_naming_the_value(bad):
    with pytest.raises(ValueError, match="body_age"):
        build_model(bad)
    with pytest.raises(ValueError, match="actuation_age"):
        build_model(9, bad)


def test_unknown_scene_options_raise():
    with pytest.raises(ValueError, match="floor_colour"):
        build_model(9, floor_colour="red")
    with pytest.raises(ValueError, match="physics='turbo'"):
        build_model(9, physics="turbo")


def test_any_age_in_range_builds_and_grows_monotonically():
    masses = [body_stats(build_model(a)).total_mass for a in (0.5, 2, 4.5, 12, 18, 24)]
    assert all(a < b for a, b in zip(masses, masses[1:]))
    assert math.isfinite(masses[-1])


def test_a_bool_is_not_an_age_and_a_string_is_not_a_friction():
    with pytest.raises(ValueError, match="body_age=True is not a number of months"):
        build_model(True)
    with pytest.raises(ValueError, match="floor_friction='a' is not allowed; expected a finite"):
        build_model(9, floor_friction="a")
