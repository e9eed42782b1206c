"""The milestone ladder's specs, as plain dicts until the milestone tasks (env.task) exist."""



from infantroll.experiments.presets import (
    MILESTONE_AGES,
    MILESTONE_REUSED,
    MILESTONE_TASKS,
    PRESETS,
    milestone_condition,
    milestone_of,
    milestones_quick_values,
    milestones_reused_values,
    milestones_values,
    preset,
    reproduction_values,
)
from infantroll.experiments.spec import spec_from_dict


def test_the_ladder_plans_four_tasks_at_five_ages_less_the_reused_roll():
    values = milestones_values()
    assert values["name"] == "milestones" and PRESETS["milestones"] is milestones_values
    assert (values["preset"], values["total_timesteps"], values["checkpoint_every"]) == (
        "paper", 1_000_000, 100_000)
    assert values["seeds"] == [0, 1, 2, 3] and MILESTONE_AGES == (1, 3, 6, 9, 12)
    assert values["evaluation"] == {"episodes": 40, "embodiments": "matched",
                                    "actions": "both"}
    planned = {(milestone_of(c), c["body_age"]) for c in values["conditions"]}
    every = {(k, a) for k in MILESTONE_TASKS for a in MILESTONE_AGES}
    assert every - planned == {("roll_supine", a) for a in (1, 3, 6, 9)}
    assert len(values["conditions"]) * len(values["seeds"]) == 80 - 16
    names = [c["name"] for c in values["conditions"]]
    assert len(set(names)) == len(names) and "head_lift_age3" in names
    assert "roll_supine_age12" in names and "sit_age12" in names


def test_each_milestone_sets_its_task_and_start_only_where_not_the_papers():
    assert milestone_condition("head_lift", 3) == {
        "name": "head_lift_age3", "body_age": 3, "start": "prone",
        "env": {"task": "head_lift", "hold_s": 1.0}}
    assert milestone_condition("roll_prone", 6) == {"name": "roll_prone_age6", "body_age": 6,
                                                    "start": "prone"}
    assert milestone_condition("roll_supine", 9) == {"name": "roll_supine_age9",
                                                     "body_age": 9}
    assert milestone_condition("sit", 12)["env"] == {"task": "sit", "hold_s": 10.0,
                                                     "max_steps": 1200}
    for key in MILESTONE_TASKS:
        assert milestone_of(milestone_condition(key, 6)) == key
    # Short, dotted and table forms of a resolved experiment.toml all read.
    assert milestone_of({"task": "sit", "start": "seated"}) == "sit"
    assert milestone_of({"env.task": "head_lift", "env.start": "prone"}) == "head_lift"
    assert milestone_of({"start": "seated"}) is None  # no such milestone


def test_the_reused_conditions_have_the_reproductions_training_settings():
    ladder = spec_from_dict(milestones_reused_values())
    repro = spec_from_dict(reproduction_values())
    for age, name in MILESTONE_REUSED["conditions"].items():
        for seed in (0, 3):
            ours = ladder.train_config(ladder.condition(f"roll_supine_age{age:g}"), seed)
            theirs = repro.train_config(repro.condition(name), seed)
            assert ours == theirs


def test_the_quick_ladder_is_minutes_long():
    values = milestones_quick_values()
    assert values["preset"] == "fast" and values["seeds"] == [0]
    assert values["total_timesteps"] <= 5000
    assert {c["body_age"] for c in values["conditions"]} == {3.0, 9.0}
    assert {milestone_of(c) for c in values["conditions"]} == set(MILESTONE_TASKS)


def test_the_ladder_presets_load():
    spec = preset("milestones")
    assert spec.n_runs == 64
    assert {c.name for c in spec.conditions} == {c["name"]
                                                 for c in milestones_values()["conditions"]}
    assert preset("milestones_quick").n_runs == 8
