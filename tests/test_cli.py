"""Bad input on the command line: one line naming the problem, nothing written."""

import json
import re

import pytest
from typer.testing import CliRunner

from infantroll.cli import app
from infantroll.train import make_config
from infantroll.train.run import prepare_run


def _run(args):
    result = CliRunner().invoke(app, args)
    return result.exit_code, result.output.strip().splitlines()


@pytest.mark.parametrize(("setting", "message"), [
    ("env.alpha=abc", "error: env.alpha='abc' is not allowed; expected a finite number"),
    ("ppo.learning_rate=abc", "error: ppo.learning_rate='abc' is not allowed; expected a "
                              "finite number"),
    ("ppo.n_steps=abc", "error: ppo.n_steps='abc' is not allowed; expected an integer"),
    ("ppo.net_arch=[0]", "error: ppo.net_arch=[0] is not allowed; expected a non-empty list "
                         "of layer widths >= 1 (e.g. [64, 64])"),
])
def test_bad_set_values_are_one_line_and_write_nothing(tmp_path, setting, message):
    code, lines = _run(["train", "--out", str(tmp_path / "run"), "--set", setting])
    assert code == 2 and lines == [message]
    assert not (tmp_path / "run").exists()


def test_an_unknown_set_key_lists_the_valid_ones(tmp_path):
    code, lines = _run(["train", "--out", str(tmp_path / "run"), "--set", "foo.bar=1"])
    assert code == 2 and len(lines) == 1
    assert lines[0].startswith("error: unknown setting 'foo.bar'; allowed: ")
    assert "env.alpha" in lines[0] and "ppo.n_steps" in lines[0]


def test_resume_with_options_that_differ_from_the_saved_config_is_an_error(tmp_path):
    run = prepare_run(make_config(9, steps=2048, checkpoint_every=1024), tmp_path / "run")
    code, lines = _run(["train", "--resume", str(run), "--steps", "4096", "--body-age", "6",
                        "--set", "env.alpha=0.04"])
    assert code == 2 and len(lines) == 1
    for part in ("env.body_age (saved 9.0, given 6.0)", "env.alpha (saved 0.02, given 0.04)",
                 "total_timesteps (saved 2048, given 4096)"):
        assert part in lines[0]
    code, lines = _run(["train", "--resume", str(run), "--out", str(tmp_path / "x")])
    assert code == 2 and "--out and --overwrite do not apply to --resume" in lines[0]


def test_analyze_prints_sources_and_agreement_and_writes_sensitivity(tmp_path):
    from infantroll.analysis.synthetic import synthetic_evaluation
    from infantroll.rollouts.records import save_evaluation

    run = tmp_path / "run"
    save_evaluation(run / "eval" / "body9_act9", synthetic_evaluation(["A", "B", "C"]), {})
    result = CliRunner().invoke(app, ["analyze", str(run), "--sensitivity"])
    assert result.exit_code == 0, result.output
    assert "timing sources and fit vs model-free agreement" in result.output
    assert "3 classified rolls, 3 in A-F" in result.output
    assert (run / "analysis" / "sensitivity.csv").is_file()
    # the timing shares analysis/summary.json holds, one row per limb, in percent
    summary = json.loads((run / "analysis" / "summary.json").read_text())
    shares = summary["per_embodiment"]["body9_act9"]["timing_shares"]
    assert "body9_act9: timing shares per limb" in result.output
    rows = {line.split()[1]: line.split()[3::2] for line in result.output.splitlines()
            if line.startswith("│") and line.split()[1] in shares}
    assert rows == {limb: [f"{100 * v:.0f}" for v in row.values()]
                    for limb, row in shares.items()}
    assert any(v > 0 for row in shares.values() for v in row.values())


def test_analyze_without_evaluations_is_one_line(tmp_path):
    code, lines = _run(["analyze", str(tmp_path), "--sensitivity"])
    assert code == 2 and len(lines) == 1 and "infantroll evaluate" in lines[0]


@pytest.mark.parametrize(("flags", "message"), [
    (["--steps", "0"], "error: total_timesteps=0 is not allowed; expected an integer > 0"),
    (["--seed", "-1"], "error: seed=-1 is not allowed; expected an integer >= 0"),
    (["--preset", "turbo"], "error: preset='turbo' is not allowed; expected one of "
                            "['paper', 'fast']"),
    (["--body-age", "30"], "error: env.body_age=30.0 is not allowed; expected a number in "
                           "[0.5, 24]"),
    (["--actuation-age", "0.1"], "error: env.actuation_age=0.1 is not allowed; expected a "
                                 "number in [0.5, 24]"),
    (["--checkpoint-every", "0"], "error: checkpoint_every=0 is not allowed; expected an "
                                  "integer > 0"),
])
def test_shorthand_flags_are_the_settings_they_stand_for(tmp_path, flags, message):
    code, lines = _run(["train", "--out", str(tmp_path / "run"), *flags])
    assert code == 2 and lines == [message]
    assert not (tmp_path / "run").exists()


def _help(args):
    result = CliRunner().invoke(app, [*args, "--help"])
    assert result.exit_code == 0, result.output
    return re.sub(r"[\s│]+", " ", result.output)


def test_help_lists_come_from_the_registries():
    from infantroll.constants import CAMERAS
    from infantroll.experiments import PRESETS
    from infantroll.experiments.backends import BACKENDS
    from infantroll.train import PPO_PRESETS

    assert " | ".join(PRESETS) in _help(["experiment", "run"])
    assert " | ".join(BACKENDS) in _help(["experiment", "run"])
    assert " | ".join(CAMERAS) in _help(["render"])
    train_help = _help(["train"])
    assert f"one of {', '.join(PPO_PRESETS)}; default 'paper'; --set preset=..." in train_help
    assert "default 9.0; --set env.body_age=..." in train_help


def test_rendering_commands_are_built_without_importing_mujoco():
    """MuJoCo picks its OpenGL backend on import; render must choose it first."""
    import subprocess
    import sys

    code = ("import sys; from typer.testing import CliRunner; from infantroll.cli import app; "
            "r = CliRunner().invoke(app, ['render', '--help']); assert r.exit_code == 0; "
            "r = CliRunner().invoke(app, ['body', '--help']); assert r.exit_code == 0; "
            "print('mujoco' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


def test_config_lists_every_setting():
    from infantroll.train.config import setting_paths

    result = CliRunner().invoke(app, ["config"], env={"COLUMNS": "250"})
    assert result.exit_code == 0, result.output
    assert all(path in result.output for path in setting_paths())


def test_analyze_prints_one_line_for_an_embodiment_without_included_rolls(capsys):
    # summary.json holds timing_shares None when no roll was included (a model that
    # never rolled); the table must not be drawn from it.
    from infantroll import cli

    cli._print_timing_shares("body6_act6", None)
    cli._print_timing_shares("body6_act6", {})
    out = capsys.readouterr().out
    assert out.count("body6_act6: no included rolls, so no timing shares") == 2
