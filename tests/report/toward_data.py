"""Synthetic ``toward_infants`` studies with a known answer, shared by its report tests.

Two synthetic results folders: a baseline study (named like the reproduction, 9- and
6-month models) and a ``toward_infants`` study whose condition ``same`` holds the
baseline's own 9-month episodes (both folders are drawn with one seed, and ``same``
comes first, as ``age9`` does in the baseline, so its runs draw the same numbers) and
whose condition ``slow`` rolls five times slower than the baseline (0.5 s -> about
2.4 s to side-lying, nearer the infants' 3.6 s). A third study trains its own
baselines (``age9``, ``age6``) beside a slowed condition at each age.
"""

from infantroll.experiments.spec import spec_from_dict

SEEDS = 8
SLOWER = 5.0
COMMON = {"seeds": SEEDS, "timesteps": 20_480,
          "evaluation": {"episodes": 10, "embodiments": "matched", "pattern_episodes": 20}}


def baseline_spec():
    return spec_from_dict({"name": "reproduction", **COMMON,
                           "conditions": [{"body_age": 9}, {"body_age": 6}]})


def toward_spec():
    return spec_from_dict({"name": "toward_infants", **COMMON, "conditions": [
        {"name": "same", "body_age": 9, "sensor_delay_ms": 10},
        {"name": "slow", "body_age": 9, "motor_delay_ms": 10},
        {"name": "young", "body_age": 6, "motor_delay_ms": 10},
    ]})


def own_spec():
    return spec_from_dict({"name": "toward_infants", **COMMON, "conditions": [
        {"body_age": 9},
        {"name": "slow", "body_age": 9, "motor_delay_ms": 10},
        {"body_age": 6},
        {"name": "young", "body_age": 6, "motor_delay_ms": 10},
    ]})


def slow(episodes):
    slowed = episodes["condition"] == "slow"
    for column in ("t_side_lying", "t_success"):
        episodes.loc[slowed, column] *= SLOWER
    return episodes
