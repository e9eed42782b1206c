import re
from pathlib import Path

import infantroll
from infantroll import runfolder
from infantroll.runfolder import ExperimentFolder, RunFolder

SRC = Path(infantroll.__file__).parent


def test_run_folder_paths():
    run = RunFolder("runs/x")
    assert run.meta == Path("runs/x/meta.json")
    assert run.checkpoint(4096) == Path("runs/x/checkpoints/step_000004096.zip")
    assert run.evaluation("body9_act9") / runfolder.EPISODES_FILE == \
        Path("runs/x/eval/body9_act9/episodes.parquet")
    exp = ExperimentFolder("exp")
    assert exp.run("a").config == Path("exp/runs/a/config.toml")
    assert exp.job_state("a") == Path("exp/jobs/a.json")


def test_file_names_are_named_only_in_runfolder():
    names = {value for key, value in vars(runfolder).items()
             if key.endswith(("_FILE", "_DIR")) and isinstance(value, str)}
    pattern = re.compile(r"""^[A-Z_]*(FILE|DIR)\s*[:=].*["']([^"'\n]+)["']""", re.M)
    found = []
    for path in SRC.rglob("*.py"):
        if path.name == "runfolder.py":
            continue
        for match in pattern.finditer(path.read_text()):
            if match.group(2) in names:
                found.append(f"{path.relative_to(SRC)}: {match.group(0)}")
    assert not found, found
