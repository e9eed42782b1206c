import numpy as np
import pytest

from infantroll.analysis.actuation import (
    BODY_PARTS,
    actuation_profiles,
    chain_actuators,
    ipsi_contra_profiles,
)
from infantroll.constants import ACTUATOR_NAMES

N = 120


def _column(name):
    return ACTUATOR_NAMES.index(name)


def test_chains_follow_the_authors_grouping():
    assert chain_actuators("torso") == ("act:chest_twist", "act:chest_lean")
    assert chain_actuators("left_arm") == (
        "act:left_shoulder_horizontal", "act:left_shoulder_abduction",
        "act:left_shoulder_internal", "act:left_elbow",
    )
    assert chain_actuators("right_leg") == (
        "act:right_hip_flex", "act:right_hip_abduction", "act:right_hip_rotation",
        "act:right_knee",
    )
    used = {n for part in BODY_PARTS for n in chain_actuators(part)}
    assert used <= set(ACTUATOR_NAMES)
    assert len(used) == 18


def test_profile_is_filtered_mean_of_absolute_controls():
    ctrl = np.zeros((N, len(ACTUATOR_NAMES)))
    ctrl[:, _column("act:chest_twist")] = -0.6
    ctrl[:, _column("act:chest_lean")] = 0.2
    ctrl[:, _column("act:left_knee")] = 0.8
    ctrl[:, _column("act:head_swivel")] = 1.0  # not in any chain
    prof = actuation_profiles(ctrl)
    assert set(prof) == set(BODY_PARTS)
    np.testing.assert_allclose(prof["torso"][10:-10], 0.4)
    np.testing.assert_allclose(prof["left_leg"][10:-10], 0.2)
    np.testing.assert_allclose(prof["right_leg"], 0.0)
    np.testing.assert_allclose(prof["left_arm"], 0.0)


def test_fast_alternation_is_smoothed_away():
    t = np.arange(N) / 100.0
    ctrl = np.zeros((N, len(ACTUATOR_NAMES)))
    wobble = 0.5 + 0.4 * np.sin(2 * np.pi * 20.0 * t)
    for name in chain_actuators("right_arm"):
        ctrl[:, _column(name)] = wobble
    out = actuation_profiles(ctrl)["right_arm"]
    assert np.abs(out[20:-20] - 0.5).max() < 0.04


def test_ipsi_contra_relabelling():
    prof = {p: np.full(3, i, dtype=float) for i, p in enumerate(BODY_PARTS)}
    left = ipsi_contra_profiles(prof, "left")
    right = ipsi_contra_profiles(prof, "right")
    assert left["IA"] is prof["left_arm"] and left["CL"] is prof["right_leg"]
    assert right["IL"] is prof["right_leg"] and right["CA"] is prof["left_arm"]
    with pytest.raises(ValueError, match="direction"):
        ipsi_contra_profiles(prof, "up")


@pytest.mark.parametrize(
    ("ctrl", "match"),
    [
        (np.zeros((N, 45)), "46 columns"),
        (np.zeros(N), "2-D"),
        (np.zeros((N, 46, 1)), "2-D"),
        (np.full((N, 46), np.nan), "NaN"),
        (np.zeros((3, 46)), "samples"),
    ],
)
def test_bad_shapes_raise(ctrl, match):
    with pytest.raises(ValueError, match=match):
        actuation_profiles(ctrl)


def test_bad_part_raises():
    with pytest.raises(ValueError, match="part"):
        chain_actuators("hip")


def test_pattern_traces_take_the_first_episode_of_each_pattern():
    import pandas as pd

    from infantroll.analysis.actuation import TRACE_COLUMNS, pattern_trace_rows
    from infantroll.analysis.synthetic import synthetic_evaluation

    record = synthetic_evaluation(["A", "C", "A"], directions=["left", "right", "left"])
    episodes = pd.DataFrame({"episode": [2, 0, 1], "movement": ["A", "A", "C"],
                             "support": ["TS", "TS", "IA"],
                             "direction": ["left", "left", "right"],
                             "t_side_lying": [0.4, 0.45, 0.5]})
    rows = pd.DataFrame(pattern_trace_rows(record, episodes), columns=TRACE_COLUMNS)
    assert list(rows.drop_duplicates("episode")["movement"]) == ["A", "C"]
    assert set(rows["episode"]) == {0, 1}
    assert set(rows["part"]) == {"TR", "IA", "CA", "IL", "CL"}
    right = rows[rows["episode"] == 1]
    ctrl = record.ctrl[1, record.episode_slice(1)]
    expected = ipsi_contra_profiles(actuation_profiles(ctrl, fs=1 / record.dt), "right")
    np.testing.assert_array_equal(right[right["part"] == "IA"]["actuation"], expected["IA"])
    assert pattern_trace_rows(record, episodes[episodes["movement"] == "F"]) == []
