"""Start postures: the seated pose sits on the floor with nothing in it."""

import mujoco
import numpy as np
import pytest

from infantroll import constants as C
from infantroll.body import build_model
from infantroll.body.pose import (
    FLOOR_CLEARANCE,
    POSTURES,
    infant_geoms,
    lowest_point,
    place_lying,
    posture_quat,
)


def _lowest_of(model, data, bodies):
    ids = [model.body(b).id for b in bodies]
    return lowest_point(model, data, np.flatnonzero(np.isin(model.geom_bodyid, ids)))


@pytest.mark.parametrize("age", [1, 9])
def test_seated_pose_is_upright_on_pelvis_and_legs_above_the_floor(age):
    model = build_model(age, age)
    data = mujoco.MjData(model)
    place_lying(model, data, "seated")
    assert lowest_point(model, data, infant_geoms(model)) == pytest.approx(FLOOR_CLEARANCE)
    assert data.body(C.TORSO_BODY).xmat[8] == pytest.approx(1.0)  # trunk upright
    assert data.body(C.HEAD_BODY).xmat[8] == pytest.approx(1.0)
    seat = min(_lowest_of(model, data, ["hip"]), _lowest_of(model, data, ["left_upper_leg"]))
    assert seat == pytest.approx(FLOOR_CLEARANCE, abs=2e-3)  # sits on pelvis and thighs
    assert _lowest_of(model, data, C.SIT_HAND_BODIES) > 0.05  # hands off the floor
    assert _lowest_of(model, data, C.SIT_FALL_BODIES) > 0.05
    # legs forward along the belly direction (world +x)
    assert data.body("left_foot").xpos[0] > data.body("hip").xpos[0] + 0.1
    # every hinge within its range
    hinge = model.jnt_type == int(mujoco.mjtJoint.mjJNT_HINGE)
    q = data.qpos[model.jnt_qposadr[hinge]]
    lo, hi = model.jnt_range[hinge].T
    assert ((q >= lo) & (q <= hi)).all()


def test_every_posture_has_a_root_orientation():
    assert POSTURES == ("supine", "prone", "seated")
    np.testing.assert_allclose(posture_quat("seated"), [1.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="start='sitting' is not a posture"):
        posture_quat("sitting")
