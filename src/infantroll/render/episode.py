"""Render one episode: a real-time MP4, four key frames and a 1x4 strip like Fig. 1.

The episode is played once with :func:`infantroll.rollouts.episode.run_episode`; its
observer only records ``qpos`` at every 100 Hz sample. Frames are rendered afterwards
from that record, so a key frame is exactly the first sample whose roll progress reaches
its threshold (the sample ``EpisodeTrace.first_time`` reports), whatever the video's
frame rate.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from infantroll.atomic import atomic_write_text
from infantroll.render.gl import check_gl
from infantroll.render.images import compose_row, overlay_text, write_png
from infantroll.render.video import check_fps, frame_indices, write_mp4
from infantroll.runfolder import RENDER_META_FILE, STRIP_FILE, VIDEO_FILE

if TYPE_CHECKING:
    from infantroll.env import RollConfig, RollEnv
    from infantroll.render.scene import FrameRenderer
    from infantroll.rollouts.episode import EpisodeTrace, Policy

#: Roll progress of the second key frame: rho = (1 - cos 60 deg) / 2.
RHO_60_DEG = 0.25


@dataclass(frozen=True)
class KeyFrame:
    """A moment of the roll: the first sample with ``rho >= threshold``."""

    name: str
    threshold: float
    title: str

    @property
    def file(self) -> str:
        """PNG file name, e.g. ``key_side_lying.png``."""
        return f"key_{self.name}.png"


def roll_angle_deg(rho: float) -> float:
    """Roll angle theta of a progress rho, from ``rho = (1 - cos theta) / 2``."""
    return math.degrees(math.acos(1.0 - 2.0 * min(max(rho, 0.0), 1.0)))


def _titled(label: str, threshold: float) -> str:
    return f"{label}ρ ≥ {threshold:g} ({roll_angle_deg(threshold):.0f}°)"


def key_frames(config: RollConfig) -> tuple[KeyFrame, ...]:
    """Start, 60 degrees, side-lying and rolled, with the task's own thresholds.

    A milestone task (``config.task``, docs/tasks.md) has no roll angles: only its start.
    """
    if config.task != "roll":
        return (KeyFrame("start", -math.inf, "start"),)
    return (
        KeyFrame("start", -math.inf, "start"),
        KeyFrame("rho025", RHO_60_DEG, _titled("", RHO_60_DEG)),
        KeyFrame("side_lying", config.side_lying_rho,
                 _titled("side-lying, ", config.side_lying_rho)),
        KeyFrame("rolled", config.success_rho, _titled("rolled, ", config.success_rho)),
    )


def first_sample(rho: np.ndarray, threshold: float) -> int | None:
    """Index of the first sample with ``rho >= threshold``, None if never reached."""
    hits = np.flatnonzero(np.asarray(rho) >= threshold)
    return int(hits[0]) if hits.size else None


@dataclass(frozen=True)
class RenderResult:
    """What :func:`render_episode` wrote.

    Attributes
    ----------
    folder, video, strip
        Output folder, ``roll.mp4`` and ``strip.png``.
    frames
        Frames in the video.
    key_frames
        Key-frame name -> PNG path, or None where the threshold was never reached.
    key_samples
        Key-frame name -> sample index (0 = after the reset), or None.
    trace
        The episode as :func:`~infantroll.rollouts.episode.run_episode` recorded it.
    backend
        OpenGL backend that rendered it.
    """

    folder: Path
    video: Path
    strip: Path
    frames: int
    key_frames: dict[str, Path | None]
    key_samples: dict[str, int | None]
    trace: EpisodeTrace
    backend: str


def _record(env: RollEnv, policy: Policy, seed: int) -> tuple[EpisodeTrace, list[np.ndarray]]:
    from infantroll.rollouts.episode import run_episode

    states: list[np.ndarray] = []
    trace = run_episode(env, policy, seed, observer=lambda e: states.append(e.data.qpos.copy()))
    if len(states) != trace.rho.shape[0]:  # run_episode's contract: one call per sample
        raise RuntimeError(f"observer saw {len(states)} states for {trace.rho.shape[0]} samples")
    return trace, states


def _video_frames(frames: FrameRenderer, camera: str, states: list[np.ndarray],
                  trace: EpisodeTrace, indices: np.ndarray) -> Iterator[np.ndarray]:
    for i in indices:
        caption = f"t = {i * trace.dt:.2f} s   ρ = {trace.rho[i]:.2f}"
        yield overlay_text(frames.render_qpos(states[i], camera), caption)


def _caption(key: KeyFrame, sample: int | None, dt: float) -> str:
    return key.title if sample is None else f"{key.title} · {sample * dt:.2f} s"


def _write_keys(out: Path, keys: tuple[KeyFrame, ...], images: dict[str, np.ndarray | None],
                ) -> dict[str, Path | None]:
    written: dict[str, Path | None] = {}
    for key in keys:
        path = out / key.file
        image = images[key.name]
        if image is None:
            # A stale frame from an earlier render of this folder would contradict strip.png.
            path.unlink(missing_ok=True)
            written[key.name] = None
        else:
            written[key.name] = write_png(path, image)
    return written


def render_episode(env: RollEnv, policy: Policy, seed: int, out: Path | str, *,
                   camera: str = "side", fps: float = 25, width: int = 640,
                   height: int = 480) -> RenderResult:
    """Play one episode and write ``roll.mp4``, the key-frame PNGs and ``strip.png``.

    Parameters
    ----------
    env
        The task; its ``config.max_steps`` bounds the episode.
    policy
        ``obs -> action``, e.g. :func:`~infantroll.rollouts.episode.load_policy`'s result
        or ``lambda obs: np.zeros(46)``.
    seed
        Reset seed (evaluation episode ``k`` uses ``FIRST_EVAL_SEED + k``).
    out
        Output folder (created).
    camera
        A camera of the scene (``infantroll.constants.CAMERAS``).
    fps
        Video frame rate; the video runs in real time, showing every
        ``control rate / fps``-th sample (every 4th at 25 fps).
    width, height
        Frame size of the video and key frames (even, at most 1280x960).

    Raises
    ------
    ValueError
        Unknown camera, bad size or frame rate (before the episode runs).
    RenderError
        No OpenGL backend works here.
    """
    from infantroll.render.scene import FrameRenderer, check_camera

    check_camera(env.model, camera)
    sample_rate = 1.0 / env.config.ctrl_dt
    check_fps(fps, sample_rate)
    backend = check_gl()
    out = Path(out)
    with FrameRenderer(env.model, width, height) as frames:
        trace, states = _record(env, policy, seed)
        indices = frame_indices(len(states), sample_rate, fps)
        count = write_mp4(out / VIDEO_FILE, _video_frames(frames, camera, states, trace, indices),
                          fps)
        keys = key_frames(env.config)
        samples = {k.name: first_sample(trace.rho, k.threshold) for k in keys}
        images = {name: None if i is None else frames.render_qpos(states[i], camera)
                  for name, i in samples.items()}
    written = _write_keys(out, keys, images)
    captions = [_caption(k, samples[k.name], trace.dt) for k in keys]
    note = f"not reached (max ρ = {np.max(trace.rho):.2f})"
    strip = write_png(out / STRIP_FILE, compose_row([images[k.name] for k in keys], captions,
                                                    missing_note=note))
    result = RenderResult(out, out / VIDEO_FILE, strip, count, written, samples, trace, backend)
    _write_meta(result, keys, camera=camera, fps=fps, size=(width, height))
    return result


def _key_meta(result: RenderResult, key: KeyFrame) -> dict[str, Any]:
    sample = result.key_samples[key.name]
    return {"threshold": None if key.name == "start" else key.threshold,
            "sample": sample,
            "time_s": None if sample is None else sample * result.trace.dt,
            "file": key.file if result.key_frames[key.name] is not None else None}


def _write_meta(result: RenderResult, keys: tuple[KeyFrame, ...], **settings: Any) -> None:
    trace = result.trace
    meta = {
        **settings,
        "seed": trace.seed,
        "backend": result.backend,
        "frames": result.frames,
        "samples": int(trace.rho.shape[0]),
        "duration_s": trace.length * trace.dt,
        "success": trace.success,
        "rho_max": float(np.max(trace.rho)),
        "key_frames": {k.name: _key_meta(result, k) for k in keys},
    }
    atomic_write_text(result.folder / RENDER_META_FILE, json.dumps(meta, indent=2) + "\n")
