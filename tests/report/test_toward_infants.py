"""The ``toward_infants`` comparisons and document on synthetic results with a known answer.

Two synthetic results folders: a baseline study (named like the reproduction, 9- and
6-month models) and a ``toward_infants`` study whose condition ``same`` holds the
baseline's own 9-month episodes (both folders are drawn with one seed, and ``same``
comes first, as ``age9`` does in the baseline, so its runs draw the same numbers) and
whose condition ``slow`` rolls five times slower than the baseline (0.5 s -> about
2.4 s to side-lying, nearer the infants' 3.6 s).
"""

import pytest
from typer.testing import CliRunner

from infantroll.cli import app
from infantroll.experiments.presets import TOWARD_INFANTS_BASELINE, preset
from infantroll.experiments.results import load_results
from infantroll.experiments.spec import read_spec_file, spec_from_dict
from infantroll.experiments.synthetic import write_synthetic_results
from infantroll.report.toward_baseline import (
    compare,
    own_baseline,
    settings_differences,
    trainer_kind,
    version_differences,
)
from infantroll.report.toward_infants import conclusion, toward_infants_document, typical_roll
from infantroll.report.toward_measures import NOT_COMPARED
from infantroll.report.verdicts import AWAY, TOWARD

SEEDS = 8
SLOWER = 5.0
_COMMON = {"seeds": SEEDS, "timesteps": 20_480,
           "evaluation": {"episodes": 10, "embodiments": "matched", "pattern_episodes": 20}}


def _baseline_spec():
    return spec_from_dict({"name": "reproduction", **_COMMON,
                           "conditions": [{"body_age": 9}, {"body_age": 6}]})


def _toward_spec():
    return spec_from_dict({"name": "toward_infants", **_COMMON, "conditions": [
        {"name": "same", "body_age": 9, "sensor_delay_ms": 10},
        {"name": "slow", "body_age": 9, "motor_delay_ms": 10},
        {"name": "young", "body_age": 6, "motor_delay_ms": 10},
    ]})


def _slow(episodes):
    slow = episodes["condition"] == "slow"
    for column in ("t_side_lying", "t_success"):
        episodes.loc[slow, column] *= SLOWER
    return episodes


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    root = tmp_path_factory.mktemp("toward")
    base = write_synthetic_results(root / "baseline", _baseline_spec(), seed=3)
    study = write_synthetic_results(root / "toward", _toward_spec(), seed=3, adjust=_slow)
    return study, base


@pytest.fixture(scope="module")
def loaded(folders):
    study, base = folders
    return (*load_results(study), *load_results(base))


@pytest.fixture(scope="module")
def comparisons(loaded):
    return compare(*loaded, n_resamples=400)


def _change(comparisons, condition, key):
    c = next(c for c in comparisons if c.condition.name == condition)
    return next(ch for ch in c.changes if ch.measure.key == key)


def test_a_slower_condition_nearer_the_infants_moves_toward_them_on_duration(comparisons):
    ch = _change(comparisons, "slow", "t_side_lying")
    assert ch.value == pytest.approx(SLOWER * ch.base_value, rel=0.25)
    assert ch.distance_high < 0  # the whole interval: nearer S24's 3.6 s
    assert ch.verdict == TOWARD


def test_a_condition_identical_to_the_baseline_shows_no_detectable_change(comparisons):
    ch = _change(comparisons, "same", "t_side_lying")
    assert ch.value == ch.base_value  # the same rolls
    assert ch.distance_low < 0 < ch.distance_high
    assert ch.verdict == f"no detectable change at {SEEDS} seeds"
    # Its patterns are drawn from the same distributions: no JSD moves either way.
    jsd = _change(comparisons, "same", "jsd_support_K16")
    assert jsd.verdict not in (TOWARD, AWAY)


def test_each_condition_is_compared_with_the_baseline_of_its_age(comparisons):
    assert [(c.condition.name, c.baseline.name) for c in comparisons] == [
        ("same", "age9"), ("slow", "age9"), ("young", "age6")]
    assert all(c.comparable for c in comparisons)
    young = {ch.measure.key for ch in comparisons[2].changes}
    assert "jsd_movement_S24" in young and "jsd_support_K21" not in young


def test_the_conclusion_is_built_from_the_verdicts(comparisons):
    text = conclusion(comparisons)
    assert "slow (motor delay 10 ms): toward the infants on median time to side-lying" in text
    assert "Furthest toward the infants on the time to side-lying: slow" in text
    assert f"{SEEDS} seeds" in text or "same (" in text  # "same" decided nothing, or said why


def test_settings_that_differ_beyond_the_switch_withhold_every_verdict(loaded):
    spec, tables, _, base_tables = loaded
    other = spec_from_dict({"name": "reproduction", **_COMMON, "timesteps": 40_960,
                            "conditions": [{"body_age": 9}, {"body_age": 6}]})
    found = compare(spec, tables, other, base_tables, n_resamples=20)
    assert found[0].differences == ("checkpoint_every 20480 here, 40960 in the baseline",
                                    "total_timesteps 20480 here, 40960 in the baseline")
    assert {ch.verdict for ch in found[0].changes} == {NOT_COMPARED}


def test_other_package_versions_withhold_the_verdicts(loaded):
    versions = version_differences({"mujoco": "4.2.0", "torch": "2.13.0"},
                                   {"mujoco": "4.1.0", "torch": "2.13.0"})
    assert versions == ["mujoco 4.2.0 here, 4.1.0 in the baseline"]
    found = compare(*loaded, n_resamples=20, versions=versions)
    assert found[0].differences == ("versions: mujoco 4.2.0 here, 4.1.0 in the baseline",)
    assert not found[0].comparable
    assert {ch.verdict for ch in found[0].changes} == {NOT_COMPARED}


def test_the_study_equals_the_committed_reproduction_apart_from_each_switch():
    spec = preset("toward_infants")
    base = read_spec_file(f"{TOWARD_INFANTS_BASELINE.results}/experiment.toml")
    for c in spec.conditions:
        name = TOWARD_INFANTS_BASELINE.conditions[c.body_age]
        assert settings_differences(spec, c, base, base.condition(name)) == [], c.name


def test_typical_roll_is_the_median_model_at_its_median_episode(loaded):
    tables = loaded[3]
    run, episode = typical_roll(tables, "age9")
    ep = tables["episodes"]
    own = ep[(ep["run"] == run) & ep["success_set"] & ep["success"]]
    assert episode in set(own["episode"])
    assert run.startswith("age9_seed")


def test_the_document_names_its_command_and_answers(loaded, tmp_path):
    doc = toward_infants_document(*loaded, figures=tmp_path / "fig", n_resamples=200)
    md = doc.markdown()
    assert md.splitlines()[2].startswith("Generated by `infantroll report "
                                         "results/toward_infants --markdown "
                                         "docs/toward-infants.md`")
    for heading in ("## Study", "## The answer", "## Measures per condition",
                    "## Changes against the baseline", "## Typical rolls in the inspector"):
        assert heading in md
    assert "Baseline check: 3 of 3 conditions" in md
    assert "infantroll inspect runs/toward_infants/runs/slow_seed" in md
    assert (tmp_path / "fig" / "ingredients.png").stat().st_size > 0
    assert (tmp_path / "fig" / "learning.png").stat().st_size > 0


def test_report_markdown_dispatches_on_the_study_name(folders, tmp_path, monkeypatch):
    study, base = folders
    monkeypatch.setattr("infantroll.report.toward_infants.N_RESAMPLES", 20)
    out = tmp_path / "toward.md"
    # The baseline is read from its documented place, relative to the working directory.
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "reproduction").symlink_to(base)
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(app, ["report", str(study), "--markdown", str(out)])
    assert result.exit_code == 0, result.output
    md = out.read_text()
    assert md.startswith("# Toward the infants: toward_infants")
    assert (tmp_path / "toward" / "ingredients.png").is_file()


def test_a_study_without_baseline_or_runs_says_so(loaded):
    spec, tables = loaded[:2]
    md = toward_infants_document(spec, tables, None, None, n_resamples=20).markdown()
    assert "No condition could be compared with its baseline yet" in md
    assert "No baseline: the baseline folder is missing." in md


# -- a study that trains its own baselines ---------------------------------------------
def _own_spec():
    return spec_from_dict({"name": "toward_infants", **_COMMON, "conditions": [
        {"body_age": 9},
        {"name": "slow", "body_age": 9, "motor_delay_ms": 10},
        {"body_age": 6},
        {"name": "young", "body_age": 6, "motor_delay_ms": 10},
    ]})


@pytest.fixture(scope="module")
def own(tmp_path_factory):
    folder = write_synthetic_results(tmp_path_factory.mktemp("own") / "toward", _own_spec(),
                                     seed=5, adjust=_slow)
    return load_results(folder)


def test_a_study_with_its_own_baselines_compares_each_condition_with_them(own, loaded):
    spec, tables = own
    assert own_baseline(spec, spec.condition("slow")).name == "age9"
    assert own_baseline(spec, spec.condition("age9")) is None  # a baseline has none
    # An external folder of other package versions is not used: the study's own
    # baselines share its code and versions, so every verdict stands.
    found = compare(spec, tables, *loaded[2:], n_resamples=200,
                    versions=["mujoco 4.2.0 here, 4.1.0 in the baseline"])
    assert [(c.condition.name, c.baseline.name, c.baseline_in_study) for c in found] == [
        ("slow", "age9", True), ("young", "age6", True)]
    assert all(c.comparable for c in found)
    ch = next(ch for ch in found[0].changes if ch.measure.key == "t_side_lying")
    assert ch.value == pytest.approx(SLOWER * ch.base_value, rel=0.25)
    assert ch.verdict == TOWARD


def test_a_baseline_of_its_own_with_other_settings_is_not_used(own):
    spec, tables = own
    other = spec_from_dict({"name": "toward_infants", **_COMMON, "conditions": [
        {"body_age": 9, "alpha": 0.04},
        {"name": "slow", "body_age": 9, "motor_delay_ms": 10}]})
    assert own_baseline(other, other.condition("slow")) is None
    found = compare(other, tables, None, None, n_resamples=20)
    assert found[0].baseline is None and not found[0].comparable


def test_the_document_of_a_study_with_its_own_baselines_names_no_other_folder(own):
    md = toward_infants_document(*own, None, None, n_resamples=200).markdown()
    assert "the baseline's in" not in md.splitlines()[2]
    assert "baseline: trained in this study (same code and package versions): age9 at " \
           f"9 mo ({SEEDS} models done), age6 at 6 mo ({SEEDS} models done)" in md
    assert "Baseline check: 2 of 2 conditions" in md
    assert "infantroll inspect runs/toward_infants/runs/age9_seed" in md
    assert "toward the infants on median time to side-lying" in md


def test_a_condition_trained_by_another_trainer_than_its_baseline_is_named(own):
    spec, tables = own
    jobs = tables["jobs"].copy()
    jobs["trainer"] = ["plain" if c == "slow" else "cohort of 8" for c in jobs["condition"]]
    assert trainer_kind(jobs, "slow") == "plain" and trainer_kind(jobs, "age9") == "cohort"
    assert trainer_kind(jobs, "nothing") is None
    md = toward_infants_document(spec, {**tables, "jobs": jobs}, None, None,
                                 n_resamples=20).markdown()
    assert "Trained by the other trainer than their baseline" in md
    assert "cohort trainer does not implement every switch): slow;" in md
