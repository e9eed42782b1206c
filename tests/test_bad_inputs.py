"""Every bad input of docs/safety.md's table: one line on stderr, exit 2, nothing written.

The cases are those of ``tools/bad_inputs.py`` (which prints the table), run through
the real CLI in a scratch folder each.
"""

import importlib.util
import json
import sys
from dataclasses import fields
from pathlib import Path

import pytest

from infantroll.env.config import RollConfig
from infantroll.experiments.presets import PRESETS, preset
from infantroll.experiments.results import CONSTRAINTS_FILE, current_versions, install_hint
from infantroll.experiments.spec import MAX_RUNS, spec_from_dict

_TOOL = Path(__file__).resolve().parents[1] / "tools" / "bad_inputs.py"
_spec = importlib.util.spec_from_file_location("bad_inputs", _TOOL)
bad_inputs = importlib.util.module_from_spec(_spec)
sys.modules["bad_inputs"] = bad_inputs  # its dataclasses look their module up there
_spec.loader.exec_module(bad_inputs)


@pytest.mark.parametrize("case", bad_inputs.CASES, ids=lambda c: c.input)
def test_a_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, case):
    outcome = bad_inputs.run_case(case, tmp_path)
    assert outcome.exit_code == 2, outcome.stderr
    assert len(outcome.stderr) == 1 and not outcome.stdout, outcome.stderr + outcome.stdout
    assert outcome.stderr[0].startswith("error: ")
    assert outcome.changed == []


def test_the_table_counts_every_case():
    outcomes = [bad_inputs.Outcome(bad_inputs.CASES[0], 2, ["error: x"], [], []),
                bad_inputs.Outcome(bad_inputs.CASES[1], 1, ["a", "b"], [], ["exp"])]
    text = bad_inputs.table(outcomes)
    assert "| no | no: exp |" in text and "(+1 lines)" in text
    assert text.strip().endswith("2 inputs: 1 one line, 1 exit 2, 1 nothing written; "
                                 "1 all three.")


def test_every_preset_is_within_the_bound_of_planned_runs():
    # The ladder's presets need the milestone tasks (RollConfig.task), which come with
    # the tasks branch; until then they are plain dicts (tests/experiments/test_presets.py).
    has_task = "task" in {f.name for f in fields(RollConfig)}
    for name in PRESETS:
        if name.startswith("milestones") and not has_task:
            continue
        assert preset(name).n_runs <= MAX_RUNS
    assert preset("paper").n_runs == 234


def test_max_runs_lets_a_large_study_through_and_is_saved_only_when_set():
    values = {"name": "big", "seeds": MAX_RUNS + 1, "conditions": [{"body_age": 9}]}
    with pytest.raises(ValueError, match=f"plans {MAX_RUNS + 1} training runs"):
        spec_from_dict(values)
    big = spec_from_dict({**values, "max_runs": MAX_RUNS + 1})
    assert big.n_runs == MAX_RUNS + 1 and big.to_dict()["max_runs"] == MAX_RUNS + 1
    assert spec_from_dict(big.to_dict()) == big
    assert "max_runs" not in spec_from_dict({**values, "seeds": 2}).to_dict()


def test_the_version_refusal_names_the_constraints_file_only_for_its_versions():
    root = Path(__file__).resolve().parents[1]
    held = json.loads((root / "results" / "reproduction" / "versions.json").read_text())
    ours = current_versions()["infantroll"]
    hint = install_hint({**held["versions"], "infantroll": ours}, "c059d179cc05")
    assert hint.endswith(f"pip install torch==2.13.0 && pip install -c {CONSTRAINTS_FILE} "
                         "-e .")
    assert "worktree" not in hint  # the same infantroll: this checkout's code will do
    other = {**held["versions"], "infantroll": ours, "mujoco": "4.2.0", "torch": "2.14.0+cpu"}
    hint = install_hint(other)
    assert CONSTRAINTS_FILE not in hint
    assert "(Python 3.11): pip install mujoco==4.2.0 gymnasium==1.4.0" in hint
    assert "torch==2.14.0 numpy==2.4.6" in hint


def test_the_version_refusal_names_the_code_of_an_older_infantroll():
    root = Path(__file__).resolve().parents[1]
    held = {**json.loads((root / "results" / "reproduction" / "versions.json").read_text())[
        "versions"], "infantroll": "0.0.9"}
    hint = install_hint(held, "c059d179cc058c591ba67f50e1e00dd70c94e20d")
    assert "git worktree add ../infantroll-0.0.9 c059d179cc05 && pip install torch==2.13.0" \
        in hint
    assert hint.endswith(f"{root / CONSTRAINTS_FILE} -e ../infantroll-0.0.9")
