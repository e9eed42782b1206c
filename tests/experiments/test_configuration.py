"""docs/configuration.md is generated from the code and must be up to date."""

from pathlib import Path

from typer.testing import CliRunner

from infantroll.cli import FLAG_ALIASES, RUN_FLAGS, app
from infantroll.experiments.configuration import configuration_reference
from infantroll.train.config import setting_paths

DOC = Path(__file__).resolve().parents[2] / "docs" / "configuration.md"


def test_the_committed_reference_is_the_generated_one():
    result = CliRunner().invoke(app, ["config", "--reference"])
    assert result.exit_code == 0, result.output
    assert result.output == configuration_reference(RUN_FLAGS, FLAG_ALIASES)
    assert DOC.read_text(encoding="utf-8") == result.output, (
        "docs/configuration.md is out of date: python -m infantroll config --reference "
        "> docs/configuration.md")


def test_the_reference_lists_every_setting_and_shorthand_flag():
    text = configuration_reference(RUN_FLAGS, FLAG_ALIASES)
    assert all(f"| `{path}` |" in text for path in setting_paths())
    assert all(f"| `--{flag}` | `{path}` |" in text for flag, path in RUN_FLAGS.items())
