import json
from dataclasses import replace

import pandas as pd
import pytest

from infantroll.analysis.synthetic import synthetic_evaluation
from infantroll.experiments.jobs import _analysis_stage, expand_jobs, is_done, read_state, run_job
from infantroll.experiments.spec import spec_from_dict
from infantroll.rollouts.records import save_evaluation
from infantroll.train.provenance import checkpoints, read_meta

from .helpers import TINY_EVALUATION, tiny_values


def test_expand_jobs_plans_grid_patterns_single_model_and_sweep(tmp_path):
    spec = spec_from_dict(tiny_values(evaluation=TINY_EVALUATION, sweep={"alpha": [0.04]}))
    jobs = {j.job_id: j for j in expand_jobs(spec, tmp_path)}
    assert list(jobs) == ["age3_seed0", "age9_seed0", "age9_alpha0.04_seed0"]
    grid = jobs["age3_seed0"].evaluations
    assert [e.embodiment for e in grid] == ["body3_act3", "body9_act3", "body3_act9",
                                           "body9_act9"]
    assert [e.episodes for e in grid] == [2, 1, 1, 1]  # trained embodiment: pattern episodes
    assert jobs["age9_seed0"].evaluations[0].episodes == 3  # the single model
    sweep = jobs["age9_alpha0.04_seed0"]
    assert sweep.role == "sweep" and [e.episodes for e in sweep.evaluations] == [1]
    assert sweep.config.env.alpha == 0.04
    assert sweep.run_dir == tmp_path.resolve() / "runs" / "age9_alpha0.04_seed0"


def test_fingerprint_follows_what_is_computed_not_where(tmp_path):
    spec = spec_from_dict(tiny_values())
    a, b = expand_jobs(spec, tmp_path / "a")[0], expand_jobs(spec, tmp_path / "b")[0]
    assert a.fingerprint() == b.fingerprint()
    more = expand_jobs(spec_from_dict(tiny_values(evaluation={"episodes": 2})), tmp_path)[0]
    assert more.fingerprint() != a.fingerprint()



def test_fingerprint_leaves_later_env_fields_out_at_their_defaults(tmp_path):
    """Jobs done before the task settings existed stay done; a milestone task is new."""
    import hashlib

    from infantroll.experiments.jobs import LATER_ENV_FIELDS

    spec = spec_from_dict(tiny_values())
    job = expand_jobs(spec, tmp_path)[0]
    config = job.config.to_dict()
    for name in LATER_ENV_FIELDS:
        del config["env"][name]
    blob = json.dumps({"config": config, "evaluations": [e.key() for e in job.evaluations]},
                      sort_keys=True, default=str).encode()
    assert job.fingerprint() == hashlib.sha256(blob).hexdigest()[:16]
    values = tiny_values()
    values["conditions"] = [{**values["conditions"][0], "task": "head_lift"}]
    lifted = expand_jobs(spec_from_dict(values), tmp_path)[0]
    assert lifted.config.env.task == "head_lift" and lifted.fingerprint() != job.fingerprint()


def test_a_milestone_tasks_job_skips_the_roll_analysis(tmp_path):
    values = tiny_values()
    values["conditions"] = [{**values["conditions"][0], "task": "head_lift"}]
    job = expand_jobs(spec_from_dict(values), tmp_path)[0]
    from infantroll.runfolder import CONFIG_FILE
    from infantroll.train.config import save_config

    job.run_dir.mkdir(parents=True)
    save_config(job.run_dir / CONFIG_FILE, job.config)
    assert _analysis_stage(job, True) is False
    assert not (job.run_dir / "analysis").exists()

@pytest.fixture(scope="module")
def finished_job(tmp_path_factory):
    spec = spec_from_dict(tiny_values(ages=(3,), evaluation={"episodes": 2}))
    job = expand_jobs(spec, tmp_path_factory.mktemp("jobs"))[0]
    return job, run_job(job)


def test_run_job_trains_evaluates_analyses_and_records_state(finished_job):
    job, result = finished_job
    assert result.ok, result.traceback
    assert result.train_mode == "trained" and result.trained_steps == 256
    assert result.stages == ("train:trained", "eval:body3_act3", "analysis")
    assert (job.run_dir / "model.zip").is_file()
    assert (job.run_dir / "analysis" / "episodes.parquet").is_file()
    state = read_state(job)
    assert state["status"] == "done" and state["fingerprint"] == job.fingerprint()
    assert is_done(job) and len(state["history"]) == 1


def test_run_job_again_skips_every_finished_stage(finished_job):
    job, _ = finished_job
    meta = read_meta(job.run_dir)
    again = run_job(job, attempt=2)
    assert again.ok and again.stages == ("train:skipped", "analysis:skipped")
    assert read_meta(job.run_dir)["finished"] == meta["finished"]


def test_run_job_resumes_a_partial_run_from_its_checkpoint(finished_job):
    job, _ = finished_job
    # Make the run look killed after its first checkpoint.
    (job.run_dir / "model.zip").unlink()
    first, *later = checkpoints(job.run_dir)
    for _, path in later:
        path.unlink()
    meta = read_meta(job.run_dir)
    meta.update(status="running", timesteps=first[0])
    (job.run_dir / "meta.json").write_text(json.dumps(meta))
    result = run_job(job, attempt=3)
    assert result.ok, result.traceback
    assert result.train_mode == "resumed" and result.trained_steps == 256 - first[0]
    assert read_meta(job.run_dir)["resumed_at"][0]["timesteps"] == first[0]


def test_a_failing_job_returns_its_error_and_marks_the_state(tmp_path):
    job = expand_jobs(spec_from_dict(tiny_values(ages=(3,))), tmp_path)[0]
    job.run_dir.parent.mkdir(parents=True)
    job.run_dir.write_text("not a folder")  # e.g. a disk problem: the run cannot start
    result = run_job(job)
    assert not result.ok and "FileExistsError" in result.error
    assert "Traceback" in result.traceback
    state = read_state(job)
    assert state["status"] == "failed" and state["error"] == result.error
    assert not is_done(job)


def test_a_run_folder_with_another_config_is_not_touched(tmp_path):
    spec = spec_from_dict(tiny_values(ages=(3,)))
    job = expand_jobs(spec, tmp_path)[0]
    from infantroll.train.run import prepare_run

    prepare_run(job.config.with_overrides({"env.alpha": 0.5}), job.run_dir)
    result = run_job(job)
    assert not result.ok and "another configuration" in result.error


def test_sampled_actions_add_a_sampled_pattern_evaluation(tmp_path):
    det = expand_jobs(spec_from_dict(tiny_values(evaluation={"episodes": 1,
                                                             "pattern_episodes": 3})), tmp_path)
    spec = spec_from_dict(tiny_values(evaluation={"episodes": 1, "pattern_episodes": 3,
                                                  "actions": "sampled"}))
    jobs = expand_jobs(spec, tmp_path)
    evals = jobs[0].evaluations
    assert [(e.embodiment, e.episodes, e.actions) for e in evals] == [
        ("body3_act3", 1, "deterministic"), ("body3_act3_sampled", 3, "sampled")]
    assert jobs[0].fingerprint() != det[0].fingerprint()
    # Deterministic plans keep their old fingerprints (finished experiments stay done).
    assert det[0].evaluations[0].key() == (3.0, 3.0, 3)


def test_sensitivity_plans_the_pattern_evaluation_of_main_runs_only(tmp_path):
    def jobs(**evaluation):
        spec = tiny_values(evaluation={"episodes": 1, **evaluation}, sweep={"alpha": [0.04]})
        return expand_jobs(spec_from_dict(spec), tmp_path)

    off, on = jobs(), jobs(sensitivity=True)
    assert [j.sensitivity_of for j in off] == [None, None, None]
    assert [j.fingerprint() for j in jobs(sensitivity=False)] == [j.fingerprint() for j in off]
    assert [j.sensitivity_of for j in on] == ["body3_act3", "body9_act9", None]  # no sweep
    assert on[0].fingerprint() != off[0].fingerprint()
    sampled = jobs(sensitivity=True, actions="sampled")
    assert sampled[0].sensitivity_of == "body3_act3_sampled"  # where the patterns come from


def test_the_analysis_stage_writes_the_sensitivity_table_when_asked(tmp_path):
    spec = spec_from_dict(tiny_values(ages=(9,), evaluation={"episodes": 1,
                                                             "sensitivity": True}))
    job = expand_jobs(spec, tmp_path)[0]
    save_evaluation(job.run_dir / "eval" / "body9_act9", synthetic_evaluation(["A", "B"]), {})
    table = job.run_dir / "analysis" / "sensitivity.csv"
    assert _analysis_stage(job, True) and table.is_file()
    assert set(pd.read_csv(table)["embodiment"]) == {"body9_act9"}
    assert not _analysis_stage(job, False)  # analysis and table current: nothing to do
    table.unlink()
    assert _analysis_stage(job, False) and table.is_file()
    table.unlink()
    assert not _analysis_stage(replace(job, sensitivity_of=None), False)
    assert not table.exists()


def test_both_actions_and_pattern_ages_choose_each_conditions_pattern_episodes(tmp_path):
    spec = spec_from_dict(tiny_values(evaluation={"episodes": 1, "pattern_episodes": 3,
                                                  "actions": "both", "pattern_ages": [9]}))
    three, nine = expand_jobs(spec, tmp_path)
    assert [(e.embodiment, e.episodes) for e in three.evaluations] == [("body3_act3", 1)]
    assert [(e.embodiment, e.episodes, e.actions) for e in nine.evaluations] == [
        ("body9_act9", 3, "deterministic"), ("body9_act9_sampled", 3, "sampled")]
    assert spec.evaluation.pattern_actions == "sampled"
    # Left out while empty, so older specs and their fingerprints stay as they were.
    plain = spec_from_dict(tiny_values(evaluation={"episodes": 1}))
    assert "pattern_ages" not in plain.to_dict()["evaluation"]
    with pytest.raises(ValueError, match=r"evaluation.pattern_ages=6 is not allowed"):
        spec_from_dict(tiny_values(evaluation={"pattern_ages": 6}))


def test_sensitivity_follows_the_pattern_episodes_of_both_and_pattern_ages(tmp_path):
    spec = spec_from_dict(tiny_values(evaluation={"episodes": 1, "pattern_episodes": 3,
                                                  "actions": "both", "pattern_ages": [9],
                                                  "embodiments": "grid", "grid_ages": [3, 9],
                                                  "sensitivity": True}))
    three, nine = expand_jobs(spec, tmp_path)
    assert three.sensitivity_of is None  # no sampled pattern episodes at 3 months
    assert nine.sensitivity_of == "body9_act9_sampled"
