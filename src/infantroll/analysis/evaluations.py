"""Where a run's evaluations are, and whether the roll analyses apply to the run."""

from __future__ import annotations

from pathlib import Path

from infantroll.rollouts.records import embodiment_name, parse_embodiment
from infantroll.runfolder import CONFIG_FILE, EVAL_DIR


def find_evaluations(run_dir: Path, embodiment: str | None = None) -> dict[str, Path]:
    """Evaluation folders of a run, by embodiment name.

    Parameters
    ----------
    run_dir : pathlib.Path
        Run folder holding ``eval/<embodiment>/``.
    embodiment : str or None
        None: every folder under ``eval/``. Otherwise the folder with that name, or the
        one whose parsed ages match (so ``body9.0_act9`` finds ``body9_act9``).

    Raises
    ------
    FileNotFoundError
        If there is no evaluation (or none for ``embodiment``); the message names the
        ``infantroll evaluate`` command that writes it.
    ValueError
        If ``embodiment`` matches no folder and is not of the form ``body<B>_act<A>``.
    """
    eval_root = Path(run_dir) / EVAL_DIR
    hint = f"run `infantroll evaluate {run_dir}` first"
    folders = sorted(d for d in eval_root.iterdir() if d.is_dir()) if eval_root.is_dir() else []
    if not folders:
        raise FileNotFoundError(f"no evaluation folders under {eval_root}: {hint}")
    by_name = {d.name: d for d in folders}
    if embodiment is None:
        return by_name
    if embodiment in by_name:
        return {embodiment: by_name[embodiment]}
    wanted = embodiment_name(*parse_embodiment(embodiment))
    for name, path in by_name.items():
        if _canonical(name) == wanted:
            return {name: path}
    raise FileNotFoundError(
        f"no evaluation for embodiment {embodiment!r} under {eval_root} (found "
        f"{sorted(by_name)}): {hint} for that embodiment"
    )


def _canonical(name: str) -> str | None:
    try:
        return embodiment_name(*parse_embodiment(name))
    except ValueError:
        return None


def non_roll_reason(run_dir: Path) -> str | None:
    """Why the roll analyses do not apply to ``run_dir`` (one line), or None.

    They classify rolls (directions, support and movement patterns, durations to
    side-lying, laterality), so they apply to runs of the roll only; a milestone task
    (``env.task``, docs/tasks.md) has its results in its evaluation (success over the
    episodes, ``summary.json``). A folder without a ``config.toml`` (evaluations written
    by hand) counts as a roll.
    """
    from infantroll.train.config import load_config

    path = Path(run_dir) / CONFIG_FILE
    if not path.is_file():
        return None
    task = load_config(path).env.task
    if task == "roll":
        return None
    return (f"{run_dir} trained env.task={task!r}: the roll analyses (patterns, roll "
            "durations, laterality) apply to the roll only; its results are its "
            "evaluation (eval/*/summary.json)")
