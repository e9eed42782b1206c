"""Run every bad input of docs/safety.md through the real CLI and print the table.

Each case gets a fresh scratch folder (also the working directory, so that default
outputs such as ``runs/`` land in it), is invoked with typer's ``CliRunner`` on
:data:`infantroll.cli.app`, and is checked for the three properties every bad input
must have: exactly one line on stderr (nothing on stdout), exit code 2, and no file
or folder created, removed or changed in the scratch folder.

    PYTHONPATH=src python tools/bad_inputs.py            # the Markdown table
    PYTHONPATH=src python tools/bad_inputs.py --check    # exit 1 unless every case holds

``tests/test_bad_inputs.py`` runs the same cases.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import tomli_w

ROOT = Path(__file__).resolve().parents[1]
REPRODUCTION = ROOT / "results" / "reproduction"

Setup = Callable[[Path], None]


@dataclass(frozen=True)
class Case:
    """One bad input: what it is, the command line, and the files it starts from."""

    input: str
    args: tuple[str, ...]
    setup: Setup | None = None


@dataclass(frozen=True)
class Outcome:
    """What a case got."""

    case: Case
    exit_code: int
    stderr: list[str]
    stdout: list[str]
    changed: list[str]

    @property
    def one_line(self) -> bool:
        """Exactly one line on stderr and nothing on stdout."""
        return len(self.stderr) == 1 and not self.stdout

    @property
    def nothing_written(self) -> bool:
        """No file or folder created, removed or changed."""
        return not self.changed

    @property
    def ok(self) -> bool:
        """All three properties hold."""
        return self.one_line and self.exit_code == 2 and self.nothing_written


# -- scratch-folder contents -----------------------------------------------------------
#: A valid spec, tiny, that every spec case breaks in one place. Were a case accepted,
#: it would train 64 steps in this process (``--backend inline``), not a study.
BASE_SPEC: dict[str, Any] = {
    "name": "bad", "seeds": [0], "total_timesteps": 64, "preset": "fast",
    "conditions": [{"body_age": 9}], "evaluation": {"episodes": 1},
}


def _spec(**changes: Any) -> Setup:
    """Write ``spec.toml``: :data:`BASE_SPEC` with top-level keys replaced."""
    def setup(work: Path) -> None:
        values = {**BASE_SPEC, **changes}
        (work / "spec.toml").write_text(_toml(values))
    return setup


def _condition(**changes: Any) -> Setup:
    return _spec(conditions=[{"body_age": 9, **changes}])


def _toml(values: dict[str, Any]) -> str:
    # tomli_w refuses nan and inf, which are exactly what some cases need to say.
    text = tomli_w.dumps(values)
    return text.replace('"__nan__"', "nan").replace('"__inf__"', "inf")


def _text(name: str, text: str) -> Setup:
    def setup(work: Path) -> None:
        (work / name).write_text(text)
    return setup


def _folder(name: str) -> Setup:
    def setup(work: Path) -> None:
        (work / name).mkdir()
    return setup


def _run_folder(work: Path) -> None:
    """``run/``: a prepared run (config, body, meta), never trained or evaluated."""
    from infantroll.train import make_config
    from infantroll.train.run import prepare_run

    prepare_run(make_config(9, steps=2048, checkpoint_every=1024), work / "run")


def _results(edit: Callable[[Path], None] | None = None) -> Setup:
    """``res/``: a copy of results/reproduction, then ``edit(res)``."""
    def setup(work: Path) -> None:
        shutil.copytree(REPRODUCTION, work / "res")
        if edit is not None:
            edit(work / "res")
    return setup


def _other_versions(res: Path) -> None:
    """Make ``res`` hold versions other than this environment's (it may hold them)."""
    from infantroll.experiments.results import current_versions

    path = res / "versions.json"
    held = json.loads(path.read_text())["versions"]
    if held == current_versions():
        held["mujoco"] = "0.0.1"
        path.write_text(json.dumps({"versions": held}, indent=2) + "\n")


def _first_run(res: Path) -> Path:
    return sorted((res / "runs").iterdir())[0]


def _write(relative: str, data: bytes) -> Callable[[Path], None]:
    def edit(res: Path) -> None:
        target = res / relative if "*" not in relative else \
            _first_run(res) / relative.removeprefix("runs/*/")
        target.write_bytes(data)
    return edit


def _remove(relative: str) -> Callable[[Path], None]:
    def edit(res: Path) -> None:
        target = res / relative if "*" not in relative else \
            _first_run(res) / relative.removeprefix("runs/*/")
        target.unlink()
    return edit


def _results_pair(work: Path) -> None:
    """``a/`` and ``b/``: results/reproduction twice, ``b`` of other versions."""
    shutil.copytree(REPRODUCTION, work / "a")
    shutil.copytree(REPRODUCTION, work / "b")
    path = work / "b" / "versions.json"
    held = json.loads(path.read_text())
    held["versions"]["mujoco"] = "0.0.1"
    path.write_text(json.dumps(held, indent=2) + "\n")


def _config(text: str) -> Setup:
    return _text("config.toml", text)


# -- the cases -------------------------------------------------------------------------
RUN = ("experiment", "run", "spec.toml", "--out", "exp", "--backend", "inline")
TRAIN = ("train", "--out", "run", "--steps", "64", "--preset", "fast")
NAN, INF = "__nan__", "__inf__"

CASES: tuple[Case, ...] = (
    # spec TOML
    Case("spec: unknown top-level key", RUN, _spec(colour="red")),
    Case("spec: unknown condition key", RUN, _condition(bodyage=9)),
    Case("spec: unknown [evaluation] key", RUN, _spec(evaluation={"episode": 1})),
    Case("spec: not TOML", RUN, _text("spec.toml", "name = \n")),
    Case("spec: no such file or preset", ("experiment", "run", "nope.toml", "--out", "exp")),
    Case("spec: timesteps a string", RUN, _spec(timesteps="many")),
    Case("spec: seeds a string", RUN, _spec(seeds="0,1")),
    Case("spec: conditions a table", RUN, _spec(conditions={"body_age": 9})),
    Case("spec: body_age a boolean", RUN, _condition(body_age=True)),
    Case("spec: body_age NaN", RUN, _condition(body_age=NAN)),
    Case("spec: alpha NaN", RUN, _condition(alpha=NAN)),
    Case("spec: lr inf", RUN, _condition(lr=INF)),
    Case("spec: body_age out of range", RUN, _condition(body_age=40)),
    Case("spec: [ppo] n_steps 0", RUN, _spec(ppo={"n_steps": 0})),
    Case("spec: [env] max_steps negative", RUN, _spec(env={"max_steps": -5})),
    Case("spec: sweep alpha NaN", RUN, _spec(sweep={"alpha": [NAN]})),
    Case("spec: negative seed", RUN, _spec(seeds=[-1])),
    Case("spec: negative seed count", RUN, _spec(seeds=-3)),
    Case("spec: repeated seeds", RUN, _spec(seeds=[0, 0])),
    Case("spec: repeated condition seeds", RUN, _condition(seeds=[1, 1])),
    Case("spec: empty seeds", RUN, _spec(seeds=[])),
    Case("spec: empty grid (no conditions)", RUN, _spec(conditions=[])),
    Case("spec: empty grid_ages", RUN, _spec(evaluation={"episodes": 1, "grid_ages": []})),
    Case("spec: huge grid (10^5 seeds)", RUN, _spec(seeds=100_000)),
    Case("spec: huge grid (10^12 seeds)", RUN, _spec(seeds=10**12)),
    Case("spec: huge grid (conditions x seeds)", RUN,
         _spec(seeds=200, conditions=[{"body_age": a / 10} for a in range(5, 240)])),
    Case("spec: same condition twice", RUN, _spec(conditions=[{"body_age": 9}] * 2)),
    # run settings
    Case("--set env.alpha=nan", (*TRAIN, "--set", "env.alpha=nan")),
    Case("--set env.alpha=inf", (*TRAIN, "--set", "env.alpha=inf")),
    Case("--set env.alpha=-1", (*TRAIN, "--set", "env.alpha=-1")),
    Case("--set env.body_age=nan", (*TRAIN, "--set", "env.body_age=nan")),
    Case("--set env.body_age=40", (*TRAIN, "--set", "env.body_age=40")),
    Case("--set ppo.learning_rate=-1e-4", (*TRAIN, "--set", "ppo.learning_rate=-1e-4")),
    Case("--set ppo.gamma=1.5", (*TRAIN, "--set", "ppo.gamma=1.5")),
    Case("--set ppo.n_steps=0", (*TRAIN, "--set", "ppo.n_steps=0")),
    Case("--set seed=-1", (*TRAIN, "--set", "seed=-1")),
    Case("--seed -1", (*TRAIN, "--seed", "-1")),
    Case("--set without =", (*TRAIN, "--set", "env.alpha")),
    Case("--set env.task=crawl", (*TRAIN, "--set", "env.task=crawl")),
    Case("--set env.task=head_lift with start supine",
         (*TRAIN, "--set", "env.task=head_lift", "--set", "env.start=supine")),
    Case("--set env.start=seated (the roll)", (*TRAIN, "--set", "env.start=seated")),
    Case("--set env.task=sit with max_steps below its hold",
         (*TRAIN, "--set", "env.task=sit", "--set", "env.max_steps=500")),
    Case("--set env.head_lift_deg=95", (*TRAIN, "--set", "env.head_lift_deg=95")),
    Case("spec: condition task with a start it does not allow", RUN,
         _condition(task="sit", start="prone")),
    Case("config.toml: alpha nan", ("train", "--config", "config.toml", "--out", "run"),
         _config("[env]\nalpha = nan\n")),
    Case("config.toml: unknown key", ("train", "--config", "config.toml", "--out", "run"),
         _config("[env]\nalfa = 0.1\n")),
    Case("config.toml: not TOML", ("train", "--config", "config.toml", "--out", "run"),
         _config("[env\n")),
    Case("config.toml: missing", ("train", "--config", "config.toml", "--out", "run")),
    # results folders
    Case("results of other versions (reproduction)",
         ("experiment", "run", "reproduction", "--out", "exp", "--results", "res"),
         _results(_other_versions)),
    Case("merge: results of other versions", ("experiment", "merge", "a", "b", "--out", "m"),
         _results_pair),
    Case("results: no versions.json", ("report", "res", "--out", "rep"),
         _results(_remove("versions.json"))),
    Case("results: corrupt versions.json",
         ("experiment", "run", "reproduction", "--out", "exp", "--results", "res"),
         _results(_write("versions.json", b"{\"versions\": {"))),
    Case("results: corrupt experiment.toml", ("report", "res", "--out", "rep"),
         _results(_write("experiment.toml", b"name = [\n"))),
    Case("results: corrupt run.json", ("report", "res", "--out", "rep"),
         _results(_write("runs/*/run.json", b"{\"run\": "))),
    Case("results: corrupt episodes.parquet", ("report", "res", "--out", "rep"),
         _results(_write("runs/*/episodes.parquet", b"PAR1 not a parquet file"))),
    Case("results: missing episodes.parquet", ("report", "res", "--out", "rep"),
         _results(_remove("runs/*/episodes.parquet"))),
    # commands on folders missing what they need
    Case("inspect: no such folder", ("inspect", "nowhere", "--out", "view.html")),
    Case("inspect: empty folder", ("inspect", "empty", "--out", "view.html"), _folder("empty")),
    Case("inspect: run without evaluation", ("inspect", "run", "--out", "view.html"),
         _run_folder),
    Case("analyze: no such folder", ("analyze", "nowhere")),
    Case("analyze: empty folder", ("analyze", "empty"), _folder("empty")),
    Case("analyze: run without evaluation", ("analyze", "run"), _run_folder),
    Case("report: no such folder", ("report", "nowhere")),
    Case("report: empty folder", ("report", "empty"), _folder("empty")),
    Case("report: run without evaluation", ("report", "run"), _run_folder),
    Case("report --markdown: empty folder", ("report", "empty", "--markdown", "r.md"),
         _folder("empty")),
    Case("evaluate: no such folder", ("evaluate", "nowhere", "--episodes", "1")),
    Case("evaluate: empty folder", ("evaluate", "empty", "--episodes", "1"), _folder("empty")),
    Case("evaluate: run without model", ("evaluate", "run", "--episodes", "1"), _run_folder),
    Case("render: no such folder", ("render", "nowhere")),
    Case("render: run without evaluation", ("render", "run"), _run_folder),
)


# -- running ---------------------------------------------------------------------------
def snapshot(folder: Path) -> dict[str, str]:
    """Every path under ``folder`` with its content hash ("dir" for a folder)."""
    out = {}
    for path in sorted(folder.rglob("*")):
        key = str(path.relative_to(folder))
        out[key] = "dir" if path.is_dir() else hashlib.sha256(path.read_bytes()).hexdigest()
    return out


def _changes(before: dict[str, str], after: dict[str, str]) -> list[str]:
    keys = sorted(set(before) | set(after))
    return [k for k in keys if before.get(k) != after.get(k)]


def run_case(case: Case, work: Path) -> Outcome:
    """Set up ``case`` in the empty folder ``work``, run it there, and check it."""
    from typer.testing import CliRunner

    from infantroll.cli import app

    if case.setup is not None:
        case.setup(work)
    before = snapshot(work)
    cwd = Path.cwd()
    os.chdir(work)
    try:
        result = CliRunner().invoke(app, list(case.args))
    finally:
        os.chdir(cwd)
    # Paths relative to the scratch folder, so that the table reads the same on any run.
    stderr = result.stderr.replace(f"{work.resolve()}/", "").strip().splitlines()
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        exc = result.exception  # CliRunner swallows the traceback a user would see
        stderr = [f"Traceback: {type(exc).__name__}: {exc}".splitlines()[0], "..."]
    return Outcome(case, result.exit_code, stderr, result.stdout.strip().splitlines(),
                   _changes(before, snapshot(work)))


def run_all(cases: tuple[Case, ...] = CASES) -> list[Outcome]:
    """Every case, each in its own scratch folder (removed afterwards)."""
    outcomes = []
    with tempfile.TemporaryDirectory(prefix="bad-inputs-") as tmp:
        for i, case in enumerate(cases):
            work = Path(tmp) / f"case{i:02d}"
            work.mkdir()
            outcomes.append(run_case(case, work))
    return outcomes


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("`", "'")


def _message(outcome: Outcome) -> str:
    lines = outcome.stderr or outcome.stdout
    text = lines[0] if lines else ""
    if len(lines) > 1:
        text += f" (+{len(lines) - 1} lines)"
    return text if len(text) <= 300 else text[:297] + "..."


def table(outcomes: list[Outcome]) -> str:
    """The Markdown table of docs/safety.md."""
    rows = ["| input | command | message (stderr) | exit | one line | nothing written |",
            "|---|---|---|---|---|---|"]
    for o in outcomes:
        written = "yes" if o.nothing_written else "no: " + ", ".join(o.changed[:3])
        rows.append(f"| {_cell(o.case.input)} | `infantroll {' '.join(o.case.args)}` | "
                    f"{_cell(_message(o))} | {o.exit_code} | "
                    f"{'yes' if o.one_line else 'no'} | {_cell(written)} |")
    ok = sum(o.ok for o in outcomes)
    rows.append("")
    rows.append(f"{len(outcomes)} inputs: {sum(o.one_line for o in outcomes)} one line, "
                f"{sum(o.exit_code == 2 for o in outcomes)} exit 2, "
                f"{sum(o.nothing_written for o in outcomes)} nothing written; {ok} all three.")
    return "\n".join(rows) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Print the table; with ``--check``, exit 1 unless every case holds."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if any case fails")
    parser.add_argument("--only", default="", help="run only cases whose input has this text")
    args = parser.parse_args(argv)
    cases = tuple(c for c in CASES if args.only in c.input)
    outcomes = run_all(cases)
    sys.stdout.write(table(outcomes))
    return 1 if args.check and not all(o.ok for o in outcomes) else 0


if __name__ == "__main__":
    sys.exit(main())
