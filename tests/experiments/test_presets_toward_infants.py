"""The built-in ``toward_infants`` specs and the body behind their delay."""

import mujoco
import numpy as np
import pytest

from infantroll.body import build_model
from infantroll.experiments.presets import (
    TOWARD_INFANTS_BASELINE,
    TOWARD_INFANTS_DELAY_MS,
    preset,
)
from infantroll.train.cohort import cohort_support

#: Newborn ulnar nerve conduction velocity (Thomas & Lambert 1960; docs/reference.md).
NEWBORN_M_PER_S = 28.0


def test_toward_infants_trains_every_ingredient_at_9_months_and_the_delays_at_6():
    spec = preset("toward_infants")
    names = [c.name for c in spec.conditions]
    assert names == [
        "age9", "age9_motor10ms", "age9_sensor10ms", "age9_motor10ms_sensor10ms",
        "age9_motor5ms_sensor5ms", "age9_infant", "age9_pink", "age9_rnd", "age9_grow6-9",
        "age9_touch", "age6", "age6_motor10ms", "age6_sensor10ms",
        "age6_motor10ms_sensor10ms", "age6_motor5ms_sensor5ms"]
    assert spec.n_runs == 120
    assert all(c.seeds == tuple(range(8)) and c.preset == "paper" and c.matched
               for c in spec.conditions)
    assert (spec.total_timesteps, spec.checkpoint_every) == (1_000_000, 100_000)
    plan = spec.evaluation
    assert (plan.episodes, plan.analysed_episodes, plan.actions, plan.embodiments) == (
        40, 100, "both", "matched")
    grow = spec.condition("age9_grow6-9")
    assert dict(grow.growth)["body_from"] == 6 and dict(grow.growth)["body_to"] == 9
    assert grow.body_age == 9  # evaluated at the final age
    assert dict(spec.condition("age9_pink").ppo) == {"noise_beta": 1.0}
    assert set(TOWARD_INFANTS_BASELINE.conditions) == {c.body_age for c in spec.conditions}


def test_growth_trains_alone_and_every_other_condition_in_cohorts():
    # docs/results.md states the cost: cohorts for all but growth, plain runs for it.
    spec = preset("toward_infants")
    alone = {"age9_grow6-9"}
    for c in spec.conditions:
        configs = [spec.train_config(c, seed) for seed in c.seeds]
        assert (cohort_support(configs) is not None) == (c.name in alone), c.name


def test_the_quick_variant_is_tiny_and_has_the_same_ingredients():
    quick, full = preset("toward_infants_quick"), preset("toward_infants")
    assert quick.n_runs == 12 and quick.total_timesteps <= 4096 and quick.preset == "fast"
    assert {c.name for c in quick.conditions} < {c.name for c in full.conditions}


def _body_paths(age: float) -> dict[str, tuple[float, float]]:
    """(cord to proximal joint, joint to tip) of the right arm and leg at the reset pose (m)."""
    m = build_model(age, age)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)

    def pos(body):
        return d.xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body)]

    def chain(*bodies):
        return sum(np.linalg.norm(pos(a) - pos(b)) for a, b in zip(bodies, bodies[1:]))

    def reach(body):  # farthest corner of the distal segment's geoms from its joint
        bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body)
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
        return max(np.linalg.norm(d.geom_xpos[g] + d.geom_xmat[g].reshape(3, 3)
                                  @ (c * m.geom_size[g]) - pos(body))
                   for g in range(m.ngeom) if m.geom_bodyid[g] == bid for c in corners)

    shoulder = pos("right_upper_arm")
    return {
        # The cord runs along the trunk's midline (y = 0) at the shoulder's level.
        "arm": (abs(shoulder[1]), chain("right_upper_arm", "right_lower_arm", "right_hand",
                                        "right_fingers") + reach("right_fingers")),
        "leg": (float(np.linalg.norm(pos("lower_body") - pos("right_upper_leg"))),
                chain("right_upper_leg", "right_lower_leg", "right_foot", "right_toes")
                + reach("right_toes")),
    }


def test_toward_infants_delay_is_the_bodys_conduction_time():
    paths = _body_paths(9)
    # The numbers docs/reference.md#sensorimotor-delays gives.
    assert paths["arm"] == pytest.approx((0.089, 0.259), abs=0.001)
    assert paths["leg"] == pytest.approx((0.092, 0.349), abs=0.001)
    newborn_ms = {k: 1000 * sum(v) / NEWBORN_M_PER_S for k, v in paths.items()}
    adult_ms = {k: t / 2 for k, t in newborn_ms.items()}  # adults: about twice as fast
    assert newborn_ms == pytest.approx({"arm": 12.4, "leg": 15.8}, abs=0.1)
    # 10 ms lies between the adult and the newborn conduction time of both limbs.
    assert all(adult_ms[k] < TOWARD_INFANTS_DELAY_MS < newborn_ms[k] for k in paths)
    assert TOWARD_INFANTS_DELAY_MS % 5 == 0  # a multiple of the 5 ms physics step
