"""Every fault of docs/safety.md "Faults" on a small real study, and what each leaves.

A two-run study (ages 3 and 9, one seed, 640 timesteps of the ``fast`` preset, four
checkpoints, one evaluation episode) is run once without faults (the baseline), then
once per fault in a fresh folder with the same command line (``infantroll experiment
run SPEC --out EXP --workers 2``), the fault injected by ``infantroll.atomic``
(``INFANTROLL_FAULT``) or by damaging a file between two commands; then the same
command again without the fault. The table says, per fault, when it struck, what the
commands did, how many planned runs ``results/runs.csv`` counts (each run once), and
whether the finished results equal the baseline's bit for bit (every compact file but
``run.json``, and the summary CSVs without their timing columns).

    PYTHONPATH=src python bench/chaos.py [--out DIR] [--only NAME ...] [--no-ray]

About 10 to 20 minutes on 2 cores (the Ray case alone about 1). Exit status 1 if a fault was
not survived.
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
import tomli_w

from infantroll.experiments.presets import chaos_values

ROOT = Path(__file__).resolve().parents[1]
SPEC = chaos_values()
RUNS = ("age3_seed0", "age9_seed0")
#: Timing and host columns: not part of what must be bit-identical.
TIMING = ("wall_s", "cpu_s")


@dataclass(frozen=True)
class Row:
    """One line of the table."""

    fault: str
    when: str
    outcome: str
    counted: str
    identical: str


@dataclass(frozen=True)
class Result:
    """What one command did."""

    rc: int
    err: list[str]

    def say(self) -> str:
        """``rc N`` and the command's ``error:`` line, if any."""
        errors = [line for line in self.err if line.startswith("error:")]
        return f"rc {self.rc}" + (f" ({errors[-1][:70]}...)" if errors else "")


class Study:
    """One study folder: its spec, experiment folder and results folder."""

    def __init__(self, folder: Path, backend: str = "local") -> None:
        self.folder = folder
        folder.mkdir(parents=True, exist_ok=True)
        self.spec = folder / "chaos.toml"
        self.spec.write_text(tomli_w.dumps(SPEC))
        self.exp = folder / "exp"
        self.results = self.exp / "results"
        self.backend = backend

    def command(self) -> list[str]:
        """The study's command line (the same for every sitting)."""
        return [sys.executable, "-m", "infantroll", "experiment", "run", str(self.spec),
                "--out", str(self.exp), "--backend", self.backend, "--workers", "2"]

    def run(self, fault: str | None = None, once: bool = False,
            timeout: float = 400) -> Result:
        """Run the command (with ``INFANTROLL_FAULT=fault``) to its end."""
        return run_command(self.command(), self._env(fault, once), timeout)

    def start(self, fault: str | None = None) -> subprocess.Popen[str]:
        """Start the command in its own session; the caller waits for it."""
        return subprocess.Popen(self.command(), env=self._env(fault, False),
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                text=True, start_new_session=True)

    def _env(self, fault: str | None, once: bool) -> dict[str, str]:
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src"), env.get("PYTHONPATH", "")])
        env.pop("INFANTROLL_FAULT", None)
        env.pop("INFANTROLL_FAULT_ONCE", None)
        if fault is not None:
            env["INFANTROLL_FAULT"] = fault
            if once:
                env["INFANTROLL_FAULT_ONCE"] = str(self.folder / "fault.fired")
        return env


def run_command(cmd: list[str], env: dict[str, str], timeout: float) -> Result:
    """Run ``cmd`` in its own session; whatever of that session is left is killed."""
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    try:
        _, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        _, err = "", "error: timed out"
    _end_session(proc)
    return Result(proc.returncode if proc.returncode is not None else -9, err.splitlines())


def _end_session(proc: subprocess.Popen[str]) -> None:
    # Only the session this script started (the driver, its pool, a Ray instance of it).
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    proc.wait()


# -- what a finished study holds ---------------------------------------------------------
def counted(results: Path) -> str:
    """``done/planned`` of ``runs.csv``, and a warning if a run is in it twice."""
    try:
        runs = pd.read_csv(results / "runs.csv")
    except (OSError, ValueError):
        return "no runs.csv"
    done = int((runs["status"] == "done").sum())
    twice = runs["run"].duplicated().any() or sorted(runs["run"]) != sorted(RUNS)
    return f"{done}/{len(RUNS)}" + (" (duplicates!)" if twice else "")


def _files(run: Path) -> list[str]:
    # run.json holds costs and host; a ".NAME.XXXX.tmp" is what a kill left half-written,
    # read by nothing.
    return sorted(p.name for p in run.iterdir() if p.name != "run.json"
                  and not p.name.startswith("."))


def _summary(path: Path) -> pd.DataFrame:
    frame = pd.read_csv(path)
    return frame.drop(columns=[c for c in TIMING if c in frame.columns])


def identical(results: Path, baseline: Path) -> bool:
    """True if ``results`` equals ``baseline`` bit for bit (timing and host aside)."""
    for run in RUNS:
        ours, theirs = results / "runs" / run, baseline / "runs" / run
        names = _files(theirs)
        if names != _files(ours):
            return False
        if any((ours / n).read_bytes() != (theirs / n).read_bytes() for n in names):
            return False
    return all(_summary(results / f"{name}.csv").equals(_summary(baseline / f"{name}.csv"))
               for name in ("runs", "grid", "conditions"))


def row(fault: str, when: str, outcome: str, study: Study, baseline: Path) -> Row:
    """The table row of a finished scenario."""
    try:
        same = "yes" if identical(study.results, baseline) else "NO"
    except (OSError, ValueError):
        same = "NO (unreadable)"
    return Row(fault, when, outcome, counted(study.results), same)


# -- the faults --------------------------------------------------------------------------
def _then(first: Result, study: Study) -> str:
    again = study.run()
    return f"{first.say()}; same command: {again.say()}"


def kill_worker_training(folder: Path, baseline: Path) -> Row:
    study = Study(folder)
    first = study.run("kill:step_000000256.state.npz", once=True)
    return row("kill -9 worker", "training (mid-write, checkpoint 256)",
               _then(first, study), study, baseline)


def kill_worker_evaluation(folder: Path, baseline: Path) -> Row:
    study = Study(folder)
    first = study.run("kill:/eval/", once=True)
    return row("kill -9 worker", "evaluation (mid-write)", _then(first, study), study,
               baseline)


def kill_driver(folder: Path, baseline: Path) -> Row:
    study = Study(folder)
    first = study.run("kill:/results/runs/", once=True)
    return row("kill -9 driver", "results sync (mid-export)", _then(first, study), study,
               baseline)


def kill_ray_worker(folder: Path, baseline: Path) -> Row:
    study = Study(folder, backend="ray")
    first = study.run("kill:step_000000256.state.npz", once=True, timeout=500)
    return row("kill -9 worker (Ray, loopback)", "training (mid-write, checkpoint 256)",
               _then(first, study), study, baseline)


def enospc(pattern: str, when: str) -> Callable[[Path, Path], Row]:
    """A full disk for every write to ``pattern`` from its ``N``-th on, then space freed."""
    def scenario(folder: Path, baseline: Path) -> Row:
        study = Study(folder)
        first = study.run(f"enospc:{pattern}")
        return row("full disk (ENOSPC)", when, _then(first, study), study, baseline)
    return scenario


def _interrupted(study: Study) -> Result:
    # Every attempt dies writing checkpoint 512: each run is left with 128..384.
    return study.run("kill:step_000000512.state.npz")


def damage(path: Path, how: str) -> None:
    """Truncate ``path`` to half, or flip one byte in its middle."""
    data = bytearray(path.read_bytes())
    if how == "truncate":
        path.write_bytes(bytes(data[: len(data) // 2]))
    else:
        data[len(data) // 2] ^= 0xFF
        path.write_bytes(bytes(data))


def corrupt_checkpoint(name: str, how: str) -> Callable[[Path, Path], Row]:
    """Damage the newest checkpoint's ``name`` file of every interrupted run."""
    def scenario(folder: Path, baseline: Path) -> Row:
        study = Study(folder)
        first = _interrupted(study)
        for run in RUNS:
            damage(study.exp / "runs" / run / "checkpoints" / f"step_000000384{name}", how)
        again = study.run()
        meta = (study.exp / "runs" / RUNS[0] / "meta.json").read_text()
        fell_back = "step_000000256.zip" in meta and "discarded_checkpoints" in meta
        outcome = (f"interrupted ({first.say()}); same command: {again.say()}, "
                   f"{'resumed from 256' if fell_back else 'DID NOT fall back'}")
        said = {"truncate": "truncated", "flip": "altered (1 byte)"}[how]
        return row(f"{said} checkpoint{name}", "between sittings", outcome, study, baseline)
    return scenario


def corrupt_results(baseline_study: Study) -> Callable[[Path, Path], Row]:
    """Damage a finished study's results parquet; report refuses it; the rerun repairs."""
    def scenario(folder: Path, baseline: Path) -> Row:
        shutil.copytree(baseline_study.folder, folder)
        study = Study(folder)  # a copy: the default results folder moved with it
        damage(study.results / "runs" / RUNS[0] / "episodes.parquet", "truncate")
        report = run_command([sys.executable, "-m", "infantroll", "report",
                              str(study.results), "--out", str(folder / "report")],
                             study._env(None, False), 200)
        again = study.run()
        return row("truncated results parquet", "between sittings",
                   f"report: {report.say()}; same command: {again.say()}", study, baseline)
    return scenario


def second_driver(folder: Path, baseline: Path) -> Row:
    study = Study(folder)
    first = study.start()
    holder = study.exp / ".runner.lock.json"
    deadline = time.monotonic() + 120
    while not holder.is_file() and first.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    second = study.run(timeout=120)
    _, err = first.communicate(timeout=400)
    _end_session(first)
    lines = [x for x in second.err if x.strip()]
    outcome = (f"second: rc {second.rc}, {len(lines)} line(s) ({lines[0][:60]}...); "
               f"first: rc {first.returncode}")
    return row("second driver", "while the first trains", outcome, study, baseline)


def merge_after_resume(resumed: Study) -> Callable[[Path, Path], Row]:
    """Merge the baseline with a study that resumed after a crash; then a conflict."""
    def scenario(folder: Path, baseline: Path) -> Row:
        if not (resumed.results / "runs.csv").is_file():
            kill_worker_training(resumed.folder, baseline)
        env = resumed._env(None, False)
        merge = [sys.executable, "-m", "infantroll", "experiment", "merge"]
        merged = run_command([*merge, str(baseline), str(resumed.results), "--out",
                              str(folder / "merged")], env, 200)
        conflict = folder / "conflict"
        shutil.copytree(resumed.results, conflict)
        _alter_run(conflict / "runs" / RUNS[0])
        refused = run_command([*merge, str(baseline), str(conflict), "--out",
                               str(folder / "refused")], env, 200)
        lines = [x for x in refused.err if x.strip()]
        study = Study(folder / "view")
        study.results = folder / "merged"
        outcome = (f"merge: rc {merged.rc}; a conflicting copy: rc {refused.rc}, "
                   f"{len(lines)} line(s)")
        return row("merge, one side resumed", "after a worker kill", outcome, study, baseline)
    return scenario


def _alter_run(run: Path) -> None:
    """Another, valid result for ``run`` (one episode's outcome flipped, hashes redone)."""
    import hashlib
    import json

    path = run / "episodes.parquet"
    frame = pd.read_parquet(path)
    frame.loc[0, "success"] = not bool(frame.loc[0, "success"])
    frame.to_parquet(path, index=False)
    meta = json.loads((run / "run.json").read_text())
    meta["sha256"]["episodes.parquet"] = hashlib.sha256(path.read_bytes()).hexdigest()
    (run / "run.json").write_text(json.dumps(meta))


# -- the table ---------------------------------------------------------------------------
def table(rows: list[Row]) -> str:
    """The rows as a Markdown table."""
    head = ("fault", "when", "outcome", "runs counted", "bit-identical")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += [f"| {r.fault} | {r.when} | {r.outcome} | {r.counted} | {r.identical} |"
              for r in rows]
    return "\n".join(lines)


def scenarios(baseline: Study, resumed: Study,
              ray: bool) -> dict[str, Callable[[Path, Path], Row]]:
    """Every fault by name, in the table's order."""
    out: dict[str, Callable[[Path, Path], Row]] = {
        "kill_worker_training": kill_worker_training,
        "kill_worker_evaluation": kill_worker_evaluation,
        "kill_driver": kill_driver,
        "enospc_checkpoint": enospc("/checkpoints/step_:6", "checkpoint (2nd, its zip)"),
        "enospc_evaluation": enospc("/eval/", "evaluation write"),
        "enospc_results": enospc("/results/", "results sync"),
        "corrupt_checkpoint": corrupt_checkpoint(".zip", "truncate"),
        "altered_checkpoint": corrupt_checkpoint(".zip", "flip"),
        "corrupt_state": corrupt_checkpoint(".state.npz", "truncate"),
        "altered_state": corrupt_checkpoint(".state.json", "flip"),
        "corrupt_results": corrupt_results(baseline),
        "second_driver": second_driver,
        "merge": merge_after_resume(resumed),
    }
    if ray:
        out["kill_ray_worker"] = kill_ray_worker
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None,
                        help="Folder for the studies (default: a new temporary one).")
    parser.add_argument("--only", nargs="*", default=None, help="Run only these faults.")
    parser.add_argument("--no-ray", action="store_true", help="Skip the Ray case.")
    args = parser.parse_args(argv)
    out = args.out or Path(tempfile.mkdtemp(prefix="chaos_"))
    baseline = Study(out / "baseline")
    t0 = time.perf_counter()
    base = baseline.run()
    if base.rc != 0:
        print(f"the baseline study failed: {base.err[-3:]}", file=sys.stderr)
        return 1
    print(f"baseline: {counted(baseline.results)} runs in {time.perf_counter() - t0:.0f} s; "
          f"studies in {out}", flush=True)
    resumed = Study(out / "kill_worker_training")
    rows = []
    for name, scenario in scenarios(baseline, resumed, not args.no_ray).items():
        if args.only and name not in args.only:
            continue
        t = time.perf_counter()
        rows.append(scenario(out / name, baseline.results))
        print(f"{name}: {time.perf_counter() - t:.0f} s", flush=True)
    print(table(rows))
    bad = [r for r in rows if r.identical != "yes" or not r.counted.startswith(f"{len(RUNS)}/")]
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
