import tomllib
from pathlib import Path

import pytest

from infantroll.experiments.presets import PRESETS, load_spec, preset
from infantroll.experiments.spec import save_spec, spec_from_dict

from .helpers import tiny_values, write_spec

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

MINIMAL = """
name = "tiny"
seeds = [0, 1]
timesteps = 2048
[[conditions]]
body_age = 3          # actuation_age defaults to body_age; alpha, lr, preset optional
[[conditions]]
body_age = 9
[evaluation]
episodes = 2
"""


def test_minimal_spec_from_the_issue_loads_with_defaults(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(MINIMAL)
    spec = load_spec(path)
    assert [c.name for c in spec.conditions] == ["age3", "age9"]
    c3 = spec.conditions[0]
    assert (c3.actuation_age, c3.alpha, c3.lr, c3.preset, c3.seeds) == (3.0, 0.02, 3e-4,
                                                                       "paper", (0, 1))
    assert spec.evaluation.episodes == 2 and spec.evaluation.embodiments == "matched"
    assert spec.checkpoint_every == 2048 and spec.n_runs == 4
    config = spec.train_config(c3, 1)
    assert (config.seed, config.total_timesteps, config.env.body_age) == (1, 2048, 3.0)


def test_resolved_spec_round_trips_through_toml(tmp_path):
    spec = spec_from_dict(tiny_values(sweep={"alpha": [0.04], "lr": [1e-3]}))
    save_spec(tmp_path / "experiment.toml", spec)
    again = spec_from_dict(tomllib.loads((tmp_path / "experiment.toml").read_text()))
    assert again == spec and again.to_dict() == spec.to_dict()


@pytest.mark.parametrize("values, key", [
    ({"colour": "red"}, "colour"),
    ({"evaluation": {"episodes": 1, "embodiment": "grid"}}, "embodiment"),
    ({"conditions": [{"body_age": 3, "age": 3}]}, "age"),
    ({"sweep": {"alphas": [0.1]}}, "alphas"),
    ({"env": {"max_step": 10}}, "max_step"),
    ({"env": {"alpha": 0.1}}, "alpha"),  # a condition's setting, not a global one
])
def test_unknown_keys_name_the_key_and_the_allowed_ones(values, key):
    with pytest.raises(ValueError, match=rf"unknown setting '{key}' in .*; allowed: "):
        spec_from_dict(tiny_values(**values))


@pytest.mark.parametrize("values, match", [
    ({"timesteps": "many"}, "timesteps"),
    ({"timesteps": True}, "timesteps"),
    ({"seeds": [0, 0]}, "twice"),
    ({"conditions": [{"body_age": 30}]}, "outside the supported range"),
    ({"conditions": [{"body_age": 3}, {"body_age": 3}]}, "unique"),
    ({"conditions": [{"body_age": 3, "preset": "turbo"}]},
     r"conditions\[0\].preset='turbo' is not allowed; expected one of \['paper', 'fast'\]"),
    ({"evaluation": {"embodiments": "all"}}, "embodiments"),
    ({"evaluation": {"single_model_episodes": 5, "single_model": "age7"}}, "age7"),
    ({"ppo": {"batch_size": 100}}, "batch_size"),
])
def test_bad_values_are_rejected_with_the_key(values, match):
    with pytest.raises(ValueError, match=match):
        spec_from_dict(tiny_values(**values))


def test_seed_count_shorthand_and_per_condition_seeds():
    spec = spec_from_dict(tiny_values(seeds=3, conditions=[{"body_age": 9, "seeds": 5},
                                                           {"body_age": 6}]))
    assert [c.seeds for c in spec.conditions] == [tuple(range(5)), (0, 1, 2)]


def test_sweep_adds_only_new_points_and_keeps_the_defaults():
    spec = spec_from_dict(tiny_values(ages=(9,), sweep={"alpha": [0.02, 0.04],
                                                        "lr": [3e-4, 1e-3], "seeds": 2}))
    assert [c.name for c in spec.sweep_conditions()] == ["age9_alpha0.04", "age9_lr0.001"]
    assert spec.role("age9") == "main" and spec.role("age9_lr0.001") == "sweep"
    # Without a matching main condition the selected point is trained by the sweep.
    alone = spec_from_dict(tiny_values(ages=(3,), sweep={"alpha": [0.04]}))
    assert [c.name for c in alone.sweep_conditions()] == ["age9", "age9_alpha0.04"]


def test_single_model_defaults_to_first_nine_month_condition():
    spec = spec_from_dict(tiny_values(ages=(3, 9), evaluation={"single_model_episodes": 7}))
    assert spec.single_model_run() == ("age9", 0)
    assert spec.evaluation.single_model == "age9"


def test_presets_match_the_paper_and_stay_small():
    paper = preset("paper")
    main = {c.name: len(c.seeds) for c in paper.conditions}
    assert main == {"age1": 18, "age3": 18, "age6": 18, "age9": 36}
    assert paper.total_timesteps == 1_000_000
    plan = paper.evaluation
    assert (plan.episodes, plan.embodiments, plan.grid_ages, plan.pattern_episodes,
            plan.single_model_episodes) == (40, "grid", (1, 3, 6, 9), 100, 1000)
    sweep = {(c.alpha, c.lr) for c in paper.all_conditions() if c.body_age == 9}
    assert {a for a, lr in sweep if lr == 3e-4} == {0.01, 0.02, 0.04, 0.06, 0.08}
    assert {lr for a, lr in sweep if a == 0.02} == {5e-5, 1e-4, 2e-4, 3e-4, 1e-3}
    quick = preset("quick")
    assert quick.n_runs <= 8 and quick.total_timesteps <= 25_000
    assert set(PRESETS) == {"paper", "quick", "chaos", "exploration", "exploration_quick",
                            "reproduction", "reproduction_paper", "reproduction_sweep",
                            "milestones",
                            "milestones_quick", "toward_infants", "toward_infants_quick"}


def test_load_spec_accepts_preset_names_and_explains_unknown_sources(tmp_path):
    assert load_spec("quick") == preset("quick")
    with pytest.raises(FileNotFoundError, match="presets"):
        load_spec(tmp_path / "missing.toml")
    bad = write_spec(tmp_path / "bad.toml", {"name": "x"})
    with pytest.raises(ValueError, match="conditions"):
        load_spec(bad)
    (tmp_path / "broken.toml").write_text("name = ")
    with pytest.raises(ValueError, match="not valid TOML"):
        load_spec(tmp_path / "broken.toml")


def test_a_wrongly_typed_env_value_is_one_line_naming_it():
    values = tiny_values()
    values["env"] = {"hinge_noise": "abc"}
    with pytest.raises(ValueError, match=r"env.hinge_noise='abc' is not allowed; expected a "
                                         "finite number"):
        spec_from_dict(values)


def test_a_corrupt_saved_spec_names_its_file(tmp_path):
    from infantroll.experiments.runner import claim_folder

    (tmp_path / "experiment.toml").write_text("name = [\n")
    with pytest.raises(ValueError, match=rf"{tmp_path / 'experiment.toml'} is not valid TOML"):
        claim_folder(tmp_path, spec_from_dict(tiny_values()))


def test_evaluation_actions_default_and_validation():
    from .helpers import tiny_values

    assert spec_from_dict(tiny_values()).evaluation.actions == "deterministic"
    spec = spec_from_dict(tiny_values(evaluation={"episodes": 1, "actions": "sampled"}))
    assert spec.evaluation.actions == "sampled"
    assert spec.to_dict()["evaluation"]["actions"] == "sampled"
    with pytest.raises(ValueError, match="evaluation.actions='greedy'.*deterministic"):
        spec_from_dict(tiny_values(evaluation={"episodes": 1, "actions": "greedy"}))


def test_switches_are_condition_keys_with_distinct_default_names():
    from infantroll.experiments.spec import spec_from_dict

    spec = spec_from_dict({"name": "dev", "timesteps": 100, "conditions": [
        {"body_age": 9}, {"body_age": 9, "start": "prone"},
        {"body_age": 9, "motor_delay_ms": 50}, {"body_age": 9, "sensor_delay_ms": 50},
        {"body_age": 9, "touch": "segments"},
        {"body_age": 9, "incline_deg": 10, "incline_axis": "sagittal"},
        {"growth": {"body_from": 3, "body_to": 9}}]})
    names = [c.name for c in spec.conditions]
    assert names == ["age9", "age9_prone", "age9_motor50ms", "age9_sensor50ms", "age9_touch",
                     "age9_incline10sagittal", "age9_grow3-9"]
    prone = spec.train_config(spec.conditions[1], 0)
    assert prone.env.start == "prone" and spec.switches(spec.conditions[1]) == "prone start"
    grow = spec.train_config(spec.conditions[-1], 0)
    assert grow.growth.enabled and (grow.growth.body_from, grow.env.body_age) == (3.0, 9.0)
    assert spec.switches(spec.conditions[0]) == ""
    assert spec_from_dict(spec.to_dict()) == spec  # the saved experiment.toml reads back



def test_a_task_condition_brings_its_start_hold_and_length():
    from infantroll.experiments.spec import spec_from_dict

    spec = spec_from_dict({"name": "dev", "timesteps": 100, "conditions": [
        {"body_age": 9, "task": "head_lift"}, {"body_age": 9, "env": {"task": "sit"}},
        {"body_age": 9, "task": "sit", "env": {"max_steps": 1500}}]})
    assert [c.name for c in spec.conditions] == ["age9_head_lift", "age9_sit",
                                                 "age9_sit_max_steps1500"]
    lift, sit, longer = (spec.train_config(c, 0).env for c in spec.conditions)
    assert (lift.task, lift.start, lift.hold_s, lift.max_steps) == ("head_lift", "prone",
                                                                    1.0, 500)
    assert (sit.task, sit.start, sit.hold_s, sit.max_steps) == ("sit", "seated", 10.0, 1200)
    assert longer.max_steps == 1500
    assert spec.switches(spec.conditions[0]) == "task head_lift, prone start"
    assert spec_from_dict(spec.to_dict()) == spec

def test_bad_switch_in_a_condition_names_it():
    from infantroll.experiments.spec import spec_from_dict

    with pytest.raises(ValueError, match=r"conditions\[0\].*motor_delay_ms"):
        spec_from_dict({"name": "x", "conditions": [{"body_age": 9, "motor_delay_ms": 3}]})
    with pytest.raises(ValueError, match=r"conditions\[0\].growth"):
        spec_from_dict({"name": "x", "conditions": [{"growth": {"body_from": 3}}]})


def test_exploration_settings_are_condition_keys():
    values = tiny_values(ages=(9,))
    values["conditions"] = [{"body_age": 9}, {"body_age": 9, "noise_beta": 1.0},
                            {"body_age": 9, "noise_schedule": "infant"},
                            {"body_age": 9, "use_sde": True, "sde_sample_freq": 4},
                            {"body_age": 9, "intrinsic": "rnd", "intrinsic_coef": 0.5}]
    spec = spec_from_dict(values)
    names = [c.name for c in spec.conditions]
    assert names == ["age9", "age9_pink", "age9_infant", "age9_gsde", "age9_rnd"]
    configs = [spec.train_config(c, 0).ppo for c in spec.conditions]
    assert [p.exploration for p in configs] == ["white", "pink", "infant", "gsde", "rnd"]
    assert configs[3].sde_sample_freq == 4 and configs[4].intrinsic_coef == 0.5
    assert spec_from_dict(spec.to_dict()) == spec
    values["conditions"] = [{"body_age": 9, "noise_beta": 5.0}]
    with pytest.raises(ValueError, match=r"conditions\[0\].ppo.noise_beta=5.0 is not allowed"):
        spec_from_dict(values)
    values["conditions"] = [{"body_age": 9, "noise_beta": 1.0}, {"body_age": 9, "noise_beta": 1}]
    with pytest.raises(ValueError, match="unique|same ages"):
        spec_from_dict(values)


def test_exploration_presets():
    study = preset("exploration")
    assert study.total_timesteps == 1_000_000 and study.n_runs == 2 * 6 * 6
    labels = {(c.body_age, study.train_config(c, 0).ppo.exploration) for c in study.conditions}
    assert labels == {(age, m) for age in (6.0, 9.0)
                      for m in ("white", "beta0.5", "pink", "infant", "gsde", "rnd")}
    small = preset("exploration_quick")
    assert small.n_runs == 6 and small.total_timesteps <= 8192


def test_the_ppo_table_sets_the_update_switches_of_every_run():
    spec = spec_from_dict({**tomllib.loads(MINIMAL), "ppo": {"target_kl": 0.3,
                                                             "fused_adam": True,
                                                             "log_std_init": -0.5,
                                                             "lr_schedule": "linear"}})
    config = spec.train_config(spec.conditions[0], 0)
    assert config.ppo.target_kl == 0.3 and config.ppo.fused_adam
    assert config.ppo.log_std_init == -0.5 and config.ppo.lr_schedule == "linear"
    with pytest.raises(ValueError, match="target_kl"):
        spec_from_dict({**tomllib.loads(MINIMAL), "ppo": {"target_kl": -1}})
    with pytest.raises(ValueError, match="lr_schedule='cosine' is not allowed"):
        spec_from_dict({**tomllib.loads(MINIMAL), "ppo": {"lr_schedule": "cosine"}})


def test_conditions_take_dotted_paths_and_the_old_aliases_mean_the_same():
    short = spec_from_dict(tiny_values(conditions=[
        {"body_age": 6, "alpha": 0.04, "lr": 1e-4, "start": "prone", "noise_beta": 1.0}]))
    dotted = spec_from_dict(tiny_values(conditions=[
        {"env.body_age": 6, "env.alpha": 0.04, "ppo.learning_rate": 1e-4,
         "env": {"start": "prone"}, "ppo": {"noise_beta": 1.0}}]))
    assert short == dotted and short.conditions[0].name == "age6_alpha0.04_lr0.0001_prone_pink"
    toml = spec_from_dict(tomllib.loads(MINIMAL.replace(
        "body_age = 9", "env.body_age = 9\nenv.alpha = 0.04")))
    assert toml.conditions[1].alpha == 0.04


def test_any_run_setting_is_a_condition_key_with_a_default_name_and_round_trips():
    spec = spec_from_dict(tiny_values(ages=(9,), conditions=[
        {"body_age": 9}, {"body_age": 9, "ppo.n_epochs": 1, "env.hinge_noise": 0.02}]))
    cond = spec.conditions[1]
    assert cond.name == "age9_hinge_noise0.02_n_epochs1"
    config = spec.train_config(cond, 0)
    assert (config.ppo.n_epochs, config.env.hinge_noise, config.ppo.n_steps) == (1, 0.02, 128)
    assert spec.switches(cond) == "hinge_noise 0.02"
    assert spec.to_dict()["conditions"][1]["env"] == {"hinge_noise": 0.02}
    assert spec_from_dict(tomllib.loads(spec.to_toml())) == spec


@pytest.mark.parametrize(("condition", "match"), [
    ({"body_age": 9, "env.body_age": 6}, r"conditions\[0\] gives env.body_age twice"),
    ({"body_age": 9, "env.colour": 1}, r"unknown setting 'env.colour' in conditions\[0\]; "
                                       r"allowed: .*env.alpha.*lr"),
    ({"body_age": 9, "seed": 1}, r"unknown setting 'seed' in conditions\[0\]"),
    ({"body_age": 9, "ppo.gamma": 2}, r"conditions\[0\].ppo.gamma=2 is not allowed; expected "
                                      r"a number in \[0, 1\]"),
    ({"body_age": 9, "env": 3}, r"conditions\[0\].env must be a table"),
])
def test_bad_dotted_condition_keys_are_one_line(condition, match):
    with pytest.raises(ValueError, match=match):
        spec_from_dict(tiny_values(conditions=[condition]))


def test_spec_defaults_are_the_run_defaults():
    from infantroll.experiments.spec import ExperimentSpec, Sweep
    from infantroll.train import TrainConfig

    spec = spec_from_dict({"name": "x", "conditions": [{"body_age": 3}]})
    assert (spec.total_timesteps, spec.checkpoint_every, spec.preset) == (
        TrainConfig().total_timesteps, TrainConfig().checkpoint_every, TrainConfig().preset)
    assert ExperimentSpec.total_timesteps == TrainConfig().total_timesteps
    assert Sweep().body_age == TrainConfig().env.body_age


def test_the_spec_modules_do_not_import_the_presets():
    import ast
    import inspect

    from infantroll.experiments import naming, readers, schema, spec

    for module in (spec, schema, naming, readers):
        imported = [n.module for n in ast.walk(ast.parse(inspect.getsource(module)))
                    if isinstance(n, ast.ImportFrom)]
        assert "infantroll.experiments.presets" not in imported, module.__name__


def test_evaluation_sensitivity_is_off_by_default_and_saved_only_when_on():
    off = spec_from_dict(tiny_values())
    assert not off.evaluation.sensitivity
    assert "sensitivity" not in off.to_dict()["evaluation"]  # earlier folders still match
    on = spec_from_dict(tiny_values(evaluation={"episodes": 1, "sensitivity": True}))
    assert on.evaluation.sensitivity and on.to_dict()["evaluation"]["sensitivity"] is True
    assert spec_from_dict(on.to_dict()) == on
    with pytest.raises(ValueError, match="^evaluation.sensitivity='yes' is not allowed; "
                                         "expected true or false$"):
        spec_from_dict(tiny_values(evaluation={"episodes": 1, "sensitivity": "yes"}))


def test_reproduction_preset_is_the_issues_study_and_extends_to_the_papers_seeds(tmp_path):
    from infantroll.experiments.jobs import expand_jobs
    from infantroll.experiments.runner import claim_folder

    spec = preset("reproduction")
    # oldest first: the 9-month condition (the cohort trainer's learning check) runs first
    assert [(c.body_age, len(c.seeds)) for c in spec.conditions] == [
        (9.0, 16), (6.0, 8), (3.0, 8), (1.0, 8)]
    assert spec.total_timesteps == 1_000_000 and {c.preset for c in spec.conditions} == {"paper"}
    assert spec.sweep is None and spec.single_model_run() == ("age9", 0)
    jobs = {j.job_id: j for j in expand_jobs(spec, tmp_path)}
    assert len(jobs) == 40
    grid = {e.embodiment for e in jobs["age1_seed0"].evaluations}
    assert len(grid) == 16 and jobs["age1_seed0"].episodes == 16 * 40
    six = [(e.embodiment, e.episodes) for e in jobs["age6_seed3"].evaluations[:2]]
    assert six == [("body6_act6", 100), ("body6_act6_sampled", 100)]
    assert jobs["age9_seed0"].evaluations[1].episodes == 1000
    full = preset("reproduction_paper")
    assert full.name == spec.name and full.n_runs == 90
    # The larger study continues in the folder of the smaller one.
    claim_folder(tmp_path, spec)
    assert claim_folder(tmp_path, full).to_dict() == full.to_dict()
    with pytest.raises(ValueError, match="holds another experiment"):
        claim_folder(tmp_path, preset("paper"))


def test_the_reproduction_sweep_is_fig7_at_nine_months_and_its_file_is_the_preset(tmp_path):
    from infantroll.experiments.jobs import expand_jobs

    spec = preset("reproduction_sweep")
    # The file the study's 0.1.0 checkout runs is the same study as the built-in spec.
    assert load_spec(EXAMPLES / "reproduction_sweep.toml").to_dict() == spec.to_dict()
    jobs = expand_jobs(spec, tmp_path)
    # 5 alphas at lr 3e-4 and 5 lrs at alpha 0.02 share one point: 9 values, 8 seeds each.
    assert len(jobs) == 9 * 8 and {j.config.seed for j in jobs} == set(range(8))
    values = {(j.config.env.alpha, j.config.ppo.learning_rate) for j in jobs}
    assert values == ({(a, 3e-4) for a in (0.01, 0.02, 0.04, 0.06, 0.08)}
                      | {(0.02, lr) for lr in (5e-5, 1e-4, 2e-4, 3e-4, 1e-3)})
    assert {(j.config.preset, j.config.total_timesteps) for j in jobs} == {("paper", 10**6)}
    assert all(e.embodiment == "body9_act9" and e.episodes == 40
               for j in jobs for e in j.evaluations)


def test_the_budget_has_one_name_and_reads_its_older_one():
    base = {"name": "budget", "conditions": [{"body_age": 9}]}
    new = spec_from_dict({**base, "total_timesteps": 4096})
    old = spec_from_dict({**base, "timesteps": 4096})
    assert new == old and new.total_timesteps == 4096
    assert "total_timesteps" in new.to_dict() and "timesteps" not in new.to_dict()
    with pytest.raises(ValueError, match="gives total_timesteps twice"):
        spec_from_dict({**base, "total_timesteps": 4096, "timesteps": 4096})


def test_an_experiment_toml_without_the_rule_reads_with_the_rule(tmp_path):
    values = spec_from_dict(tiny_values(evaluation={"episodes": 1,
                                                    "single_model_episodes": 3})).to_dict()
    assert values["evaluation"].pop("single_model_rule") == "lowest_successful_seed"
    older = load_spec(write_spec(tmp_path / "experiment.toml", values))
    assert older.evaluation.single_model_rule == "lowest_successful_seed"
    # The committed study's spec was written before the field existed.
    committed = Path(__file__).parents[2] / "results" / "reproduction" / "experiment.toml"
    assert "single_model_rule" not in committed.read_text()
    assert load_spec(committed).evaluation.single_model_rule == "lowest_successful_seed"


def test_the_rule_is_saved_read_back_and_checked(tmp_path):
    spec = spec_from_dict(tiny_values(evaluation={"episodes": 1, "single_model_episodes": 3,
                                                  "single_model_rule": "none"}))
    save_spec(tmp_path / "experiment.toml", spec)
    saved = tomllib.loads((tmp_path / "experiment.toml").read_text())
    assert saved["evaluation"]["single_model_rule"] == "none"
    assert load_spec(tmp_path / "experiment.toml") == spec
    with pytest.raises(ValueError, match=r"single_model_rule='best'.*lowest_successful_seed"):
        spec_from_dict(tiny_values(evaluation={"single_model_rule": "best"}))
