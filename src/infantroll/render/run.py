"""Replay an evaluation episode of a trained run and render it (``infantroll render``)."""

from __future__ import annotations

from pathlib import Path

from infantroll.render.gl import check_gl
from infantroll.runfolder import EVAL_DIR, RENDER_DIR, SUMMARY_FILE


def default_out(run_dir: Path, embodiment: str, episode: int, camera: str) -> Path:
    """``RUN/render/<embodiment>_ep<K>``; other cameras than ``side`` get a suffix.

    The suffix keeps a top-view render from overwriting the side view of the same episode.
    """
    suffix = "" if camera == "side" else f"_{camera}"
    return Path(run_dir) / RENDER_DIR / f"{embodiment}_ep{episode}{suffix}"


def _check_episode(episode: int) -> int:
    if isinstance(episode, bool) or not isinstance(episode, int) or episode < 0:
        raise ValueError(f"episode={episode!r}; expected an integer >= 0 (seed = 1000 + episode)")
    return episode


def _check_evaluated(run_dir: Path, embodiment: str, episode: int) -> None:
    """Refuse an episode index beyond what the run's evaluation of ``embodiment`` holds.

    Rendering replays evaluation episode ``episode``; past the evaluated ones it would
    silently show an episode no table or figure describes.
    """
    import json

    summary = Path(run_dir) / EVAL_DIR / embodiment / SUMMARY_FILE
    if not summary.is_file():
        return
    try:
        evaluated = int(json.loads(summary.read_text())["episodes"])
    except (OSError, ValueError, KeyError, TypeError):
        return
    if episode >= evaluated:
        raise ValueError(f"episode={episode} is beyond the {evaluated} episodes evaluated on "
                         f"{embodiment} (0 to {evaluated - 1}); evaluate more first "
                         f"(`infantroll evaluate {run_dir} --episodes {episode + 1}`)")


def render_run(run_dir: Path | str, *, episode: int = 0, camera: str = "side",
               out: Path | str | None = None, body_age: float | None = None,
               actuation_age: float | None = None, fps: float = 25, width: int = 640,
               height: int = 480) -> Path:
    """Replay evaluation episode ``episode`` of ``run_dir`` and render it.

    The replay is the evaluation's episode: same seed (``FIRST_EVAL_SEED + episode``),
    same deterministic policy, same embodiment rules as :func:`infantroll.rollouts.
    evaluate.evaluate` (an age left as None keeps the trained one).

    Parameters
    ----------
    run_dir
        A run folder with ``config.toml`` and ``model.zip``.
    episode
        Evaluation episode index.
    camera, fps, width, height
        See :func:`infantroll.render.episode.render_episode`.
    out
        Output folder; default ``RUN/render/<embodiment>_ep<K>`` (plus ``_<camera>``
        for cameras other than ``side``).
    body_age, actuation_age
        Replay on another embodiment than the trained one.

    Returns
    -------
    Path
        The folder holding ``roll.mp4``, ``key_*.png``, ``strip.png`` and
        ``render.json``.

    Raises
    ------
    FileNotFoundError
        Not a run folder, or no ``model.zip`` yet.
    ValueError
        Bad episode, camera, size, frame rate or age.
    RenderError
        No OpenGL backend works here.
    """
    run_dir = Path(run_dir)
    _check_episode(episode)
    if not run_dir.is_dir():
        raise FileNotFoundError(f"{run_dir} is not a folder; pass a run folder (runs/NAME)")
    check_gl()  # before anything imports mujoco, so that a fallback backend can still be set
    from infantroll.env import RollEnv
    from infantroll.render.episode import render_episode
    from infantroll.render.scene import check_camera
    from infantroll.rollouts.episode import FIRST_EVAL_SEED, load_policy
    from infantroll.rollouts.evaluate import embodiment_config
    from infantroll.rollouts.records import embodiment_name

    config = embodiment_config(run_dir, body_age, actuation_age)
    _check_evaluated(run_dir, embodiment_name(config.body_age, config.resolved_actuation_age),
                     episode)
    env = RollEnv(**config.to_dict())
    try:
        check_camera(env.model, camera)  # fail before the (slow) policy load
        policy = load_policy(run_dir)
        folder = Path(out) if out is not None else default_out(
            run_dir, embodiment_name(config.body_age, config.resolved_actuation_age),
            episode, camera)
        render_episode(env, policy, FIRST_EVAL_SEED + episode, folder, camera=camera, fps=fps,
                       width=width, height=height)
    finally:
        env.close()
    return folder
