"""RollConfig's task settings: the allowed task and start combinations, the hold."""

import pytest

from infantroll.env.config import TASK_DEFAULTS, TASK_STARTS, TASKS, RollConfig, with_task_defaults


@pytest.mark.parametrize(("settings", "message"), [
    ({"task": "head_lift"}, "env.start='supine' is not allowed with env.task='head_lift'; "
                            "allowed: prone"),
    ({"task": "sit", "start": "prone"}, "env.start='prone' is not allowed with "
                                        "env.task='sit'; allowed: seated"),
    ({"start": "seated"}, "env.start='seated' is not allowed with env.task='roll'; "
                          "allowed: supine, prone"),
    ({"task": "crawl"}, "env.task='crawl' is not allowed"),
    ({"task": "sit", "start": "seated", "hold_s": 10.0},
     "env.hold_s=10.0 needs 1000 control steps, more than env.max_steps=500"),
    ({"task": "head_lift", "start": "prone", "incline_deg": 5.0},
     "env.incline_deg=5.0 is not allowed with env.task='head_lift'"),
    ({"head_lift_deg": 90.0}, "env.head_lift_deg=90.0 is not allowed"),
])
def test_invalid_task_settings_raise_one_line(settings, message):
    with pytest.raises(ValueError) as err:
        RollConfig(**settings)
    assert message in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("task", TASKS)
def test_every_task_with_its_defaults_is_valid(task):
    config = RollConfig(task=task, **TASK_DEFAULTS[task])
    assert config.start in TASK_STARTS[task]
    assert config.hold_steps <= config.max_steps


def test_hold_steps():
    assert RollConfig().hold_steps == 1  # the roll: at once
    assert RollConfig(hold_s=1.0).hold_steps == 100
    assert RollConfig(hold_s=0.015).hold_steps == 2  # a started step counts whole
    assert RollConfig(hold_s=0.3, ctrl_dt=0.02).hold_steps == 15


def test_a_task_switch_brings_its_defaults_unless_given():
    assert with_task_defaults({"task": "sit"}) == {"task": "sit", "start": "seated",
                                                   "hold_s": 10.0, "max_steps": 1200}
    given = with_task_defaults({"env.task": "head_lift", "env.hold_s": 2.0}, "roll", "env.")
    assert given == {"env.task": "head_lift", "env.start": "prone", "env.hold_s": 2.0,
                     "env.max_steps": 500}
    assert with_task_defaults({"alpha": 0.1}) == {"alpha": 0.1}
    assert with_task_defaults({"task": "sit"}, "sit") == {"task": "sit"}


def test_the_default_config_is_the_roll():
    config = RollConfig()
    assert (config.task, config.hold_s, config.start) == ("roll", 0.0, "supine")


def test_registered_ids_use_the_tasks_defaults():
    import infantroll

    kwargs = infantroll.ENV_KWARGS
    assert kwargs["infantroll/Roll-v0"] == {}
    assert kwargs["infantroll/RollProne-v0"] == {"start": "prone"}
    for env_id, task in (("infantroll/HeadLift-v0", "head_lift"), ("infantroll/Sit-v0", "sit")):
        assert kwargs[env_id] == {"task": task, **TASK_DEFAULTS[task]}
