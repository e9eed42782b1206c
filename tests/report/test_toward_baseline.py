"""Which baseline each ``toward_infants`` condition gets, and the changes against it.

On the synthetic studies of :mod:`tests.report.toward_data`, whose answer is known.
"""

import pytest

from infantroll.experiments.presets import TOWARD_INFANTS_BASELINE, preset
from infantroll.experiments.spec import read_spec_file, spec_from_dict
from infantroll.report.toward_baseline import (
    compare,
    own_baseline,
    settings_differences,
    trainer_kind,
    version_differences,
)
from infantroll.report.toward_measures import NOT_COMPARED
from infantroll.report.verdicts import AWAY, TOWARD

from .toward_data import COMMON, SEEDS, SLOWER


def _change(toward_comparisons, condition, key):
    c = next(c for c in toward_comparisons if c.condition.name == condition)
    return next(ch for ch in c.changes if ch.measure.key == key)


def test_a_slower_condition_nearer_the_infants_moves_toward_them_on_duration(toward_comparisons):
    ch = _change(toward_comparisons, "slow", "t_side_lying")
    assert ch.value == pytest.approx(SLOWER * ch.base_value, rel=0.25)
    assert ch.distance_high < 0  # the whole interval: nearer S24's 3.6 s
    assert ch.verdict == TOWARD


def test_a_condition_identical_to_the_baseline_shows_no_detectable_change(toward_comparisons):
    ch = _change(toward_comparisons, "same", "t_side_lying")
    assert ch.value == ch.base_value  # the same rolls
    assert ch.distance_low < 0 < ch.distance_high
    assert ch.verdict == f"no detectable change at {SEEDS} seeds"
    # Its patterns are drawn from the same distributions: no JSD moves either way.
    jsd = _change(toward_comparisons, "same", "jsd_support_K16")
    assert jsd.verdict not in (TOWARD, AWAY)


def test_each_condition_is_compared_with_the_baseline_of_its_age(toward_comparisons):
    assert [(c.condition.name, c.baseline.name) for c in toward_comparisons] == [
        ("same", "age9"), ("slow", "age9"), ("young", "age6")]
    assert all(c.comparable for c in toward_comparisons)
    young = {ch.measure.key for ch in toward_comparisons[2].changes}
    assert "jsd_movement_S24" in young and "jsd_support_K21" not in young


def test_settings_that_differ_beyond_the_switch_withhold_every_verdict(toward_loaded):
    spec, tables, _, base_tables = toward_loaded
    other = spec_from_dict({"name": "reproduction", **COMMON, "timesteps": 40_960,
                            "conditions": [{"body_age": 9}, {"body_age": 6}]})
    found = compare(spec, tables, other, base_tables, n_resamples=20)
    assert found[0].differences == ("checkpoint_every 20480 here, 40960 in the baseline",
                                    "total_timesteps 20480 here, 40960 in the baseline")
    assert {ch.verdict for ch in found[0].changes} == {NOT_COMPARED}


def test_other_package_versions_withhold_the_verdicts(toward_loaded):
    versions = version_differences({"mujoco": "4.2.0", "torch": "2.13.0"},
                                   {"mujoco": "4.1.0", "torch": "2.13.0"})
    assert versions == ["mujoco 4.2.0 here, 4.1.0 in the baseline"]
    found = compare(*toward_loaded, n_resamples=20, versions=versions)
    assert found[0].differences == ("versions: mujoco 4.2.0 here, 4.1.0 in the baseline",)
    assert not found[0].comparable
    assert {ch.verdict for ch in found[0].changes} == {NOT_COMPARED}


def test_the_study_equals_the_committed_reproduction_apart_from_each_switch():
    spec = preset("toward_infants")
    base = read_spec_file(f"{TOWARD_INFANTS_BASELINE.results}/experiment.toml")
    for c in spec.conditions:
        name = TOWARD_INFANTS_BASELINE.conditions[c.body_age]
        assert settings_differences(spec, c, base, base.condition(name)) == [], c.name


def test_a_study_with_its_own_baselines_compares_each_condition_with_them(toward_own,
                                                                          toward_loaded):
    spec, tables = toward_own
    assert own_baseline(spec, spec.condition("slow")).name == "age9"
    assert own_baseline(spec, spec.condition("age9")) is None  # a baseline has none
    # An external folder of other package versions is not used: the study's toward_own
    # baselines share its code and versions, so every verdict stands.
    found = compare(spec, tables, *toward_loaded[2:], n_resamples=200,
                    versions=["mujoco 4.2.0 here, 4.1.0 in the baseline"])
    assert [(c.condition.name, c.baseline.name, c.baseline_in_study) for c in found] == [
        ("slow", "age9", True), ("young", "age6", True)]
    assert all(c.comparable for c in found)
    ch = next(ch for ch in found[0].changes if ch.measure.key == "t_side_lying")
    assert ch.value == pytest.approx(SLOWER * ch.base_value, rel=0.25)
    assert ch.verdict == TOWARD


def test_a_baseline_of_its_own_with_other_settings_is_not_used(toward_own):
    spec, tables = toward_own
    other = spec_from_dict({"name": "toward_infants", **COMMON, "conditions": [
        {"body_age": 9, "alpha": 0.04},
        {"name": "slow", "body_age": 9, "motor_delay_ms": 10}]})
    assert own_baseline(other, other.condition("slow")) is None
    found = compare(other, tables, None, None, n_resamples=20)
    assert found[0].baseline is None and not found[0].comparable


def test_trainer_kind_reads_the_jobs_table(toward_own):
    jobs = toward_own[1]["jobs"].copy()
    jobs["trainer"] = ["plain" if c == "slow" else "cohort of 8" for c in jobs["condition"]]
    assert trainer_kind(jobs, "slow") == "plain" and trainer_kind(jobs, "age9") == "cohort"
    assert trainer_kind(jobs, "nothing") is None
    jobs.loc[jobs["run"] == "age9_seed0", "trainer"] = "plain"
    assert trainer_kind(jobs, "age9") == "mixed"
