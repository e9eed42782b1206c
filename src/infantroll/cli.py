"""Command line: wires commands to the library; holds no logic of its own.

Every command turns expected failures (bad values, missing folders, finished runs) into
one line on stderr and a non-zero exit, without a traceback.

Run settings are not restated here: ``--set`` takes any dotted path of
:func:`infantroll.train.config.settings`, and the shorthand flags of :data:`RUN_FLAGS`
get their type, default and help from the same fields
(:func:`infantroll.cli_support.with_setting_flags`). Commands whose options come from
the library's registries are built only when invoked (:func:`lazy_command`), because
importing the configuration imports MuJoCo, which ``render`` and ``body --png`` must
not do before choosing an OpenGL backend.
"""

from __future__ import annotations

import errno
import functools
import tomllib
from collections.abc import Callable, Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any, TypeVar

import typer
from rich.console import Console
from rich.table import Table

from infantroll.cli_support import LazyGroup, lazy_command, with_setting_flags
from infantroll.constants import CAMERAS

F = TypeVar("F", bound=Callable[..., Any])
#: Shorthand flags of ``train``, each standing for one dotted setting (``--set PATH=...``).
RUN_FLAGS: Mapping[str, str] = MappingProxyType({
    "body-age": "env.body_age", "actuation-age": "env.actuation_age", "seed": "seed",
    "total-timesteps": "total_timesteps", "checkpoint-every": "checkpoint_every",
    "preset": "preset",
})
#: Shorter spellings a flag of :data:`RUN_FLAGS` also answers to (documented aliases).
FLAG_ALIASES: Mapping[str, tuple[str, ...]] = MappingProxyType({"total-timesteps": ("steps",)})
app = typer.Typer(add_completion=False, no_args_is_help=True, cls=LazyGroup,
                  help="A simulated infant learns to roll over; measure its rolls like "
                       "infant-motor studies do.")
experiment_app = typer.Typer(no_args_is_help=True, cls=LazyGroup,
                             help="Experiment grids (many runs).")
app.add_typer(experiment_app, name="experiment")
console = Console()
#: OSError numbers of a full disk or quota: one line, as for bad input, not a traceback.
_FULL_DISK: frozenset[int] = frozenset({errno.ENOSPC, errno.EDQUOT})


def _expected_errors() -> tuple[type[BaseException], ...]:
    # Imported only once something failed: importing the training or rendering modules
    # up front would import mujoco before rendering can choose its OpenGL backend.
    from infantroll.render.gl import RenderError
    from infantroll.runfolder import RunError
    from infantroll.train.lock import RunLocked

    return (ValueError, FileNotFoundError, FileExistsError, KeyError, RunError, RenderError,
            RunLocked)


def _friendly_errors(func: F) -> F:
    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except typer.Exit:
            raise
        except Exception as exc:
            full = isinstance(exc, OSError) and exc.errno in _FULL_DISK
            if not full and not isinstance(exc, _expected_errors()):
                raise
            message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
            if full:  # atomic writes left every earlier file whole: the rerun goes on
                message = (f"{exc}; free some space, then run the same command again (what "
                           "was finished is kept)")
            typer.echo(f"error: {message}", err=True)
            raise typer.Exit(code=2) from None

    return wrapper  # type: ignore[return-value]


def _parse_overrides(pairs: list[str]) -> dict[str, Any]:
    """``KEY=VALUE`` pairs; values are read as TOML (numbers, booleans, strings)."""
    out: dict[str, Any] = {}
    for pair in pairs:
        key, sep, raw = pair.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--set {pair!r} is not of the form KEY=VALUE (e.g. env.alpha=0.04)")
        try:
            out[key.strip()] = tomllib.loads(f"v = {raw}")["v"]
        except tomllib.TOMLDecodeError:
            out[key.strip()] = raw
    return out


def _parse_ages(text: str) -> tuple[float, ...]:
    try:
        return tuple(float(a) for a in text.split(","))
    except ValueError:
        raise ValueError(f"--ages {text!r} is not a comma-separated list of months "
                         "(e.g. 1,3,6,9)") from None


@app.command()
@_friendly_errors
def body(
    body_age: float | None = typer.Option(None, help="Body age in months (size and mass); "
                                          "default: the task's (env.body_age)."),
    actuation_age: float | None = typer.Option(None, help="Actuation age (strength); "
                                                  "defaults to the body age."),
    xml: Path | None = typer.Option(None, help="Write the MJCF here (for mujoco.viewer)."),
    png: Path | None = typer.Option(None, help="Render the infant at this body age to a PNG."),
    ages: str | None = typer.Option(None, help="With --png: a labelled row of body ages, "
                                    "e.g. 1,3,6,9."),
    head_chest_contact: bool = typer.Option(True, help="Keep the head-chest contact."),
    validate: bool = typer.Option(False, help="Compare mass and length with the WHO 2006 "
                                  "medians (0.5-24 months) and measure the head-lift and "
                                  "leg-lift milestones; --png plots it."),
    results: Path | None = typer.Option(None, help="With --validate: a milestones results "
                                        "folder (e.g. results/milestones); also print its "
                                        "learned head lift per age."),
) -> None:
    """Grow the infant and print its mass, height and strength per group."""
    if validate:
        _validate_body(png, results)
        return
    if png is not None:
        from infantroll.render import check_gl

        check_gl()  # before mujoco is imported, so it can still pick EGL or OSMesa
    from infantroll.atomic import atomic_write_text
    from infantroll.body import body_stats, build_spec
    from infantroll.env.config import RollConfig

    if body_age is None:
        body_age = RollConfig.body_age
    spec = build_spec(body_age, actuation_age, head_chest_contact=head_chest_contact)
    stats = body_stats(spec.compile())
    table = Table(title=f"infant: body age {body_age:g} mo, actuation age "
                        f"{actuation_age if actuation_age is not None else body_age:g} mo")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_row("total mass", f"{stats.total_mass:.3f} kg")
    table.add_row("standing height", f"{stats.standing_height:.3f} m")
    for group, torque in stats.peak_torque.items():
        table.add_row(f"strength: {group} (sum of gears)", f"{torque:.2f} N m")
    console.print(table)
    if xml is not None:
        atomic_write_text(xml, spec.to_xml())
        console.print(f"wrote {xml}  (view: python -m mujoco.viewer --mjcf {xml})")
    if png is not None:
        from infantroll.render import render_body_png

        row = _parse_ages(ages) if ages else None
        console.print(f"wrote {render_body_png(png, body_age, actuation_age, ages=row)}")


def _validate_body(png: Path | None, results: Path | None = None) -> None:
    from infantroll.body.validate import (
        HOLD_S,
        LIFT_CLEARANCE_M,
        first_lift_ages,
        growth_rows,
        milestone_line,
    )

    rows = growth_rows()
    table = Table(title="infant body vs WHO 2006 Child Growth Standards (medians)")
    for col in ("age", "mass kg", "WHO boys", "WHO girls", "length cm", "WHO boys",
                "WHO girls"):
        table.add_column(col, justify="right")
    for r in rows:
        table.add_row(f"{r.age:g} mo", f"{r.mass_kg:.2f}", f"{r.who_mass_boys:.2f}",
                      f"{r.who_mass_girls:.2f}", f"{100 * r.length_m:.1f}",
                      f"{100 * r.who_length_boys:.1f}", f"{100 * r.who_length_girls:.1f}")
    console.print(table)
    first, clearances = first_lift_ages()
    if png is not None:
        from infantroll.figures.body import growth_chart
        from infantroll.figures.style import save_figure

        written = save_figure(growth_chart(rows, first), png.with_suffix(""), formats=("png",))
        console.print(f"wrote {written[0]}")
    console.print(f"milestones: full command held {HOLD_S:g} s from prone (neck) / supine "
                  f"(hip flexion), lift = clearance >= {100 * LIFT_CLEARANCE_M:g} cm; "
                  "MIMo v2: head ~2, legs ~4 months")
    typer.echo(milestone_line("head lift", first["head lift"]))
    typer.echo(milestone_line("leg lift", first["leg lift"]))
    if results is not None:
        from infantroll.report.milestones import head_lift_lines

        for line in head_lift_lines(results, {a: c["head lift"] for a, c in clearances.items()}):
            typer.echo(line)


@lazy_command("train", after="body")
def _train_command() -> Callable[..., Any]:
    return _friendly_errors(with_setting_flags(train, RUN_FLAGS, FLAG_ALIASES))


def train(
    settings: dict[str, Any],
    out: Path | None = typer.Option(None, help="Run folder (default runs/<condition>)."),
    resume: Path | None = typer.Option(None, help="Continue this run folder instead (with "
                                       "its saved settings)."),
    config: Path | None = typer.Option(None, help="Start from this config.toml."),
    set_: list[str] = typer.Option([], "--set", help="Override any setting by its dotted "
                                   "path, e.g. --set env.alpha=0.04 --set "
                                   "ppo.learning_rate=1e-4 (all: infantroll config "
                                   "--reference); --set preset=fast re-bases the PPO "
                                   "settings."),
    overwrite: bool = typer.Option(False, help="Replace an existing run folder."),
    progress: bool = typer.Option(True, help="Show a progress bar."),
    trust: bool = typer.Option(False, help="With --resume: load a checkpoint whose hash is "
                               "not the one meta.json recorded (it is unpickled: only for "
                               "folders you trust)."),
    cohort: int = typer.Option(0, help="Train seeds SEED..SEED+K-1 together into "
                               "OUT/seed<N> (docs/cohort.md); with --resume DIR, continue "
                               "the cohort in DIR as it was placed. 0: off."),
    processes: int | None = typer.Option(None, help="With --cohort: train it in N "
                                         "processes, each a group of contiguous seeds "
                                         "pinned to a core of its own (default: one per "
                                         "usable core, at most K; 1: one process). A Warp "
                                         "cohort is one process."),
) -> None:
    """Train a PPO policy (the paper's set-up by default)."""
    from infantroll.train import TrainConfig, load_config
    from infantroll.train import cohort as cohorts
    from infantroll.train import resume as resume_run
    from infantroll.train import train as train_run

    overrides = {**settings, **_parse_overrides(set_)}
    if processes is not None and (not cohort or resume is not None):
        raise ValueError("--processes applies to a new --cohort only (a resumed cohort "
                         "keeps the placement its meta.json records)")
    if cohort and resume is not None:
        members = cohorts.resume_cohort(cohorts.cohort_members(resume), progress=progress,
                                        trust=trust)
        console.print(f"resumed and finished {', '.join(map(str, members))}")
        return
    if resume is not None:
        if out is not None or overwrite:
            raise ValueError("--out and --overwrite do not apply to --resume (it continues "
                             f"{resume} in place)")
        expect = _resume_request(resume, overrides, config)
        done = resume_run(resume, progress=progress, trust=trust, expect=expect)
        console.print(f"resumed and finished {done}")
        return
    cfg = (load_config(config) if config else TrainConfig()).with_overrides(overrides)
    target = out or Path("runs") / (f"{cfg.preset}_body{cfg.env.body_age:g}_act"
                                    f"{cfg.env.resolved_actuation_age:g}_seed{cfg.seed}")
    if cohort:
        members = cohorts.train_cohort(cohorts.cohort_configs(cfg, cohort), target,
                                       overwrite=overwrite, progress=progress,
                                       processes=processes)
        console.print(f"finished {', '.join(map(str, members))}")
        return
    console.print(f"finished {train_run(cfg, target, overwrite=overwrite, progress=progress)}")


def _resume_request(run_dir: Path, overrides: dict[str, Any], config: Path | None) -> Any:
    """The saved config with the given settings applied (None: none given)."""
    from infantroll.runfolder import CONFIG_FILE
    from infantroll.train import load_config

    if not (overrides or config) or not (run_dir / CONFIG_FILE).is_file():
        return None
    request = load_config(config) if config else load_config(run_dir / CONFIG_FILE)
    return request.with_overrides(overrides)


def _print_summary(title: str, summary: dict[str, Any]) -> None:
    table = Table(title=title)
    table.add_column("metric")
    table.add_column("value", justify="right")
    task = summary.get("task", "roll")  # only a milestone task's summary names it
    label = "episodes rolled" if task == "roll" else f"episodes succeeded ({task})"
    table.add_row(label, f"{summary['successes']} / {summary['episodes']}")
    table.add_row("model successful (>= 75 %)", "yes" if summary["model_successful"] else "no")
    for key, label in (("side_lying_s", "time to side-lying"), ("success_s", "time to roll")):
        stats = summary[key]
        if stats["n"]:
            table.add_row(f"{label}: median / mean / sd",
                          f"{stats['median']:.2f} / {stats['mean']:.2f} / {stats['sd']:.2f} s")
    console.print(table)


@app.command()
@_friendly_errors
def evaluate(
    run_dir: Path = typer.Argument(..., help="A finished run folder."),
    episodes: int = typer.Option(40, help="Evaluation episodes (seeds 1000, 1001, ...)."),
    body_age: float | None = typer.Option(None, help="Evaluate on this body age."),
    actuation_age: float | None = typer.Option(None, help="... and this actuation age."),
    stochastic: bool = typer.Option(False, "--stochastic", help="Sample actions from the "
                                    "policy (seeded per episode) instead of its mean; "
                                    "writes eval/<embodiment>_sampled/."),
) -> None:
    """Evaluate the frozen policy (deterministic by default) and record every episode."""
    from infantroll.rollouts.evaluate import evaluate as evaluate_run
    from infantroll.rollouts.records import load_summary

    out = evaluate_run(run_dir, episodes, body_age=body_age, actuation_age=actuation_age,
                       actions="sampled" if stochastic else "deterministic")
    _print_summary(f"evaluation: {out}", load_summary(out))


@app.command()
@_friendly_errors
def analyze(
    run_dir: Path = typer.Argument(..., help="A run folder with evaluations."),
    embodiment: str | None = typer.Option(None, help="e.g. body9_act9 (default: all)."),
    assignment: str = typer.Option("corrected", help="Kobayashi 2016 age rows: corrected "
                                   "(default, consistent with its roll counts) | paper."),
    sensitivity: bool = typer.Option(False, "--sensitivity", help="Also re-analyse under "
                                     "every variant of window, threshold, convention, F "
                                     "rule, fit and rate: analysis/sensitivity.csv."),
) -> None:
    """Classify rolls (support/movement patterns, velocities) and compare to real infants."""
    import json

    from infantroll.analysis.pipeline import analyze_run
    from infantroll.runfolder import SUMMARY_FILE

    out = analyze_run(run_dir, embodiment, real_infant_assignment=assignment)
    summary = json.loads((out / SUMMARY_FILE).read_text())
    for name, emb in summary["per_embodiment"].items():
        _print_cross_check(name, emb)
    console.print(f"wrote {out}")
    if sensitivity:
        from infantroll.analysis.sensitivity import write_sensitivity

        console.print(f"wrote {write_sensitivity(run_dir, embodiment, assignment=assignment)}")


def _print_cross_check(name: str, emb: dict[str, Any]) -> None:
    n = emb["n_classified_rolls"]
    movement = {k: v["count"] for k, v in emb["movement_distribution"].items() if v["count"]}
    console.print(f"[bold]{name}[/bold] ({emb['actions']} actions): {n['movement']} classified "
                  f"rolls, {n['movement_a_to_f']} in A-F; movement {movement}")
    table = Table(title=f"{name}: timing sources and fit vs model-free agreement")
    for col in ("limb", "fit", "velocity peak", "stationary", "undetermined", "agree"):
        table.add_column(col, justify="right")
    for row in emb["timing_cross_check"]:
        agree = (f"{row['n_agree']}/{row['n_compared']}" if row["n_compared"] else "-")
        counts = [str(row.get(f"n_{s}", "-"))
                  for s in ("fit", "velocity_peak", "stationary", "undetermined")]
        table.add_row(row["limb"], *counts, agree)
    console.print(table)
    _print_timing_shares(name, emb["timing_shares"])


def _print_timing_shares(name: str, shares: dict[str, dict[str, float]] | None) -> None:
    if not shares:  # no included roll at this embodiment: nothing to share out
        console.print(f"{name}: no included rolls, so no timing shares")
        return
    labels = list(next(iter(shares.values()), {}))
    table = Table(title=f"{name}: timing shares per limb (% of included rolls)")
    table.add_column("limb")
    for label in labels:
        table.add_column(label, justify="right")
    for limb, row in shares.items():
        table.add_row(limb, *("-" if v != v else f"{100 * v:.0f}" for v in row.values()))
    console.print(table)


@app.command()
@_friendly_errors
def demo(
    out: Path = typer.Option(Path("demo"), help="Report folder to write."),
    episodes: int = typer.Option(10, help="Episodes to evaluate."),
    video: bool = typer.Option(True, help="Render a video and key frames (needs OpenGL)."),
) -> None:
    """Evaluate the shipped 9-month policy and write a small report folder."""
    from infantroll.report.demo import run_demo

    result = run_demo(out, episodes=episodes, video=video)
    _print_summary("shipped policy: body 9 mo, actuation 9 mo", result.summary)
    for line in result.notes:
        console.print(line)
    console.print(f"report: {result.report}")


@app.command()
@_friendly_errors
def render(
    run_dir: Path = typer.Argument(..., help="A run folder (evaluated or not)."),
    episode: int = typer.Option(0, help="Evaluation episode index (seed 1000 + index)."),
    camera: str = typer.Option(CAMERAS[0], help=f"Camera: {' | '.join(CAMERAS)}."),
    out: Path | None = typer.Option(None, help="Output folder (default RUN/render)."),
    body_age: float | None = typer.Option(None, help="Replay on this body age."),
    actuation_age: float | None = typer.Option(None, help="... and this actuation age."),
) -> None:
    """Replay an evaluation episode headless: MP4, four key frames and a 1x4 strip."""
    from infantroll.render import render_run

    result = render_run(run_dir, episode=episode, camera=camera, out=out,
                        body_age=body_age, actuation_age=actuation_age)
    console.print(f"wrote {result}")


@app.command()
@_friendly_errors
def inspect(
    run_dir: Path = typer.Argument(..., help="An evaluated run folder."),
    episode: list[int] = typer.Option([], help="Episode to show (repeatable; default all)."),
    embodiment: str | None = typer.Option(None, help="Evaluation folder, e.g. body9_act9."),
    label: list[str] = typer.Option([], help="Keep episodes with this label (repeatable), "
                                    "e.g. other, TS, C, failed."),
    out: Path | None = typer.Option(None, help="Write one self-contained HTML file instead "
                                    "of serving the view."),
    host: str = typer.Option("127.0.0.1", help="Server address (127.0.0.1: this machine)."),
    port: int = typer.Option(8765, help="Server port (0: any free one)."),
    browser: bool = typer.Option(True, help="Open the served view in a browser."),
) -> None:
    """Browse recorded rolls in 3D, in step with the curves that labelled them."""
    from infantroll.inspector import inspect_run

    written = inspect_run(run_dir, episodes=episode, embodiment=embodiment, labels=label,
                          out=out, host=host, port=port, open_browser=browser,
                          echo=console.print)
    if written is not None:
        console.print(f"wrote {written}")


@lazy_command("run", "experiment")
def _experiment_run_command() -> Callable[..., Any]:
    from infantroll.experiments import PRESETS
    from infantroll.experiments.backends import BACKENDS

    @_friendly_errors
    def experiment_run(
        spec: str = typer.Argument(..., help="Experiment spec TOML, or a preset: "
                                   f"{' | '.join(PRESETS)}."),
        out: Path = typer.Option(..., help="Experiment folder."),
        backend: str = typer.Option(BACKENDS[0], help=f"{' | '.join(BACKENDS)}."),
        address: str | None = typer.Option(None, help="Ray cluster address (ray backend)."),
        workers: int | None = typer.Option(None, help="Parallel jobs (default: cores)."),
        cohort: int = typer.Option(0, help="Train jobs sharing preset and budget in cohorts "
                                   "of up to K models, one per worker (docs/cohort.md)."),
        results: Path | None = typer.Option(
            None, help="Compact results folder kept up to date as jobs finish (e.g. "
            "results/reproduction; default OUT/results or the one used before)."),
    ) -> None:
        """Run every job of an experiment (train, evaluate, analyse), resumably, then aggregate."""
        from infantroll.experiments import run_experiment

        result = run_experiment(spec, out, backend=backend, address=address, workers=workers,
                                cohort=cohort, results=results)
        console.print(f"experiment folder: {result}")

    return experiment_run


@app.command()
@_friendly_errors
def config(
    reference: bool = typer.Option(False, "--reference", help="Print the configuration "
                                   "reference (Markdown; docs/configuration.md is this)."),
) -> None:
    """Show every run setting: dotted path, type, default, allowed values and meaning."""
    from infantroll.experiments.configuration import configuration_reference

    if reference:
        typer.echo(configuration_reference(RUN_FLAGS, FLAG_ALIASES), nl=False)
        return
    from infantroll.train.config import settings

    table = Table(title="run settings (--set PATH=VALUE; spec conditions take the same paths)")
    for col in ("setting", "default", "allowed"):
        table.add_column(col)
    for row in settings():
        table.add_row(row.path, repr(row.default), row.allowed)
    console.print(table)


@experiment_app.command("merge")
@_friendly_errors
def experiment_merge(
    a: Path = typer.Argument(..., help="A results folder."),
    b: Path = typer.Argument(..., help="Another results folder of the same study."),
    out: Path = typer.Option(..., help="Merged results folder (new, empty, A or B)."),
) -> None:
    """Merge the compact results of one study made on other machines or in other sittings."""
    from infantroll.experiments.results import merge_results, stored_runs

    merged = merge_results(a, b, out)
    console.print(f"merged {len(stored_runs(merged))} runs into {merged}", highlight=False)


@app.command()
@_friendly_errors
def report(
    folder: Path = typer.Argument(..., help="A results folder, an experiment folder, or one "
                                  "run folder (its evaluations and sensitivity)."),
    out: Path | None = typer.Option(None, help="Report folder of a study (default "
                                    "FOLDER/report)."),
    markdown: Path | None = typer.Option(
        None, help="Write only the study's document to this Markdown file: the "
        "reproduction document (findings with 95 % intervals, e.g. docs/reproduction.md), "
        "or the study's own where it has one (milestones: docs/milestones.md; "
        "toward_infants: docs/toward-infants.md)."),
) -> None:
    """Write report.md/.html: a study's paper figures (compact results alone), or a run's."""
    if markdown is not None:
        from infantroll.report.documents import write_document

        console.print(f"wrote {write_document(folder, markdown)}")
        return
    from infantroll.report import write_folder_report

    console.print(f"wrote {write_folder_report(folder, out=out)}")


def main() -> None:
    """Entry point of the ``infantroll`` command."""
    app(prog_name="infantroll")
