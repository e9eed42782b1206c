"""What the inspector shows, computed in Python from a run's evaluation and its analysis.

:class:`Recording` opens ``RUN/eval/<embodiment>/`` and the labels of its episodes (from
``RUN/analysis/episodes.parquet`` when that analysis matches the evaluation, else by
:func:`infantroll.analysis.pipeline.episode_table`). :meth:`Recording.episode` builds one
episode's view data on demand:

* the body poses: the evaluation stores no joint states, so the episode is replayed
  exactly as ``infantroll render`` does (same seed, policy and embodiment) and every
  100 Hz state goes through MuJoCo's ``mj_kinematics``; the replay is checked against the
  recorded analysis sites (``replay_error_m``);
* the analysis curves, from the analysis' own functions and settings:
  :func:`~infantroll.analysis.pipeline.analysed_series`,
  :func:`~infantroll.analysis.limbs.oriented_limbs` and
  :func:`~infantroll.analysis.classify.classify_roll` (fits, velocity peaks, T_TR, the
  window, the stationary threshold, labels and timing sources).
"""

from __future__ import annotations

import base64
import math
import threading
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from infantroll.analysis.classify import classify_roll
from infantroll.analysis.limbs import oriented_limbs
from infantroll.analysis.patterns import (
    LIMB_SITES,
    LIMBS,
    MOVEMENT_PATTERNS,
    OTHER_MOVEMENT,
    SUPPORT_PATTERNS,
    TIMED_LIMBS,
    UNDETERMINED,
)
from infantroll.analysis.pipeline import (
    AnalysisOptions,
    analysed_series,
    analyze_episode,
    episode_table,
    find_evaluations,
    lateral_displacements,
    options_from_summary,
)
from infantroll.rollouts.records import (
    SITE_KEYS,
    EvaluationRecord,
    actions_of,
    embodiment_name,
    load_evaluation,
    parse_embodiment,
)
from infantroll.runfolder import ANALYSIS_DIR, EPISODES_FILE, SUMMARY_FILE, TRAJECTORIES_FILE

#: Labels ``--label`` accepts: support patterns, movement patterns, and two outcomes.
OUTCOME_LABELS: tuple[str, ...] = ("rolled", "failed")
LABELS: tuple[str, ...] = (*SUPPORT_PATTERNS, *MOVEMENT_PATTERNS, OTHER_MOVEMENT, UNDETERMINED,
                           *OUTCOME_LABELS)
#: Replayed sites further than this from the recorded ones make the page warn: the replay
#: is not the recorded episode (another MuJoCo build, a changed model or policy).
REPLAY_TOLERANCE_M = 1e-5
_INDEX_COLUMNS = ("episode", "seed", "success", "length", "t_side_lying", "t_success",
                  "rho_max", "direction", "support", "movement", "included", "reason")


def _b64(array: np.ndarray) -> str:
    """Little-endian float32 bytes, base64: 4 bytes a number instead of ~10 in JSON."""
    return base64.b64encode(np.ascontiguousarray(array, dtype="<f4").tobytes()).decode("ascii")


def _num(value: Any) -> float | None:
    """A JSON number, None for NaN/inf/None."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def _plain(value: Any) -> Any:
    """JSON-ready scalars (numpy types, NaN as None)."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float):
        return _num(value)
    return value


@dataclass
class _Replayer:
    """Environment and policy of one embodiment, made once and reused (locked: threads)."""

    run_dir: Path
    embodiment: str
    _env: Any = None
    _policy: Any = None
    _lock: threading.Lock = field(default_factory=threading.Lock)

    def states(self, seed: int) -> tuple[np.ndarray, np.ndarray]:
        """``qpos`` (T, nq) and analysis sites (T, 5, 3) of the episode reset with ``seed``."""
        from infantroll.rollouts.episode import run_episode

        with self._lock:
            env, policy = self._env_now(), self._policy_now()
            qpos: list[np.ndarray] = []
            trace = run_episode(env, policy, seed,
                                observer=lambda e: qpos.append(e.data.qpos.copy()))
            return np.stack(qpos), trace.sites

    def model(self) -> Any:
        """The embodiment's ``MjModel`` (no policy needed)."""
        with self._lock:
            return self._env_now().model

    def _env_now(self) -> Any:
        if self._env is None:
            from infantroll.env import RollEnv
            from infantroll.rollouts.evaluate import embodiment_config

            body, act = parse_embodiment(self.embodiment)
            self._env = RollEnv(**embodiment_config(self.run_dir, body, act).to_dict())
        return self._env

    def _policy_now(self) -> Any:
        if self._policy is None:
            from infantroll.rollouts.episode import load_policy

            self._policy = load_policy(self.run_dir, actions=actions_of(self.embodiment))
        return self._policy

    def close(self) -> None:
        """Free the environment."""
        if self._env is not None:
            self._env.close()
            self._env = None


def _trained_embodiment(run_dir: Path) -> str | None:
    from infantroll.rollouts.evaluate import trained_task

    try:
        task = trained_task(run_dir)
    except (FileNotFoundError, ValueError):
        return None
    return embodiment_name(task.body_age, task.resolved_actuation_age)


def _analysis_labels(run_dir: Path, embodiment: str, episodes: pd.DataFrame,
                     ) -> tuple[pd.DataFrame, AnalysisOptions] | None:
    """The run's saved analysis of ``embodiment``, if it describes this very evaluation."""
    import json

    folder = run_dir / ANALYSIS_DIR
    try:
        table = pd.read_parquet(folder / EPISODES_FILE)
        summary = json.loads((folder / SUMMARY_FILE).read_text())
    except (OSError, ValueError):
        return None
    rows = table[table["embodiment"] == embodiment].reset_index(drop=True)
    ours = episodes.reset_index(drop=True)
    same = (len(rows) == len(ours)
            and np.array_equal(rows["seed"].to_numpy(), ours["seed"].to_numpy())
            and np.array_equal(rows["length"].to_numpy(), ours["length"].to_numpy()))
    if not same:  # an analysis of an earlier evaluation: its labels would be wrong
        return None
    return rows, options_from_summary(summary)


class Recording:
    """One evaluation of a run, its labels, and per-episode view data on demand.

    Parameters
    ----------
    run_dir
        Run folder with ``config.toml``, ``model.zip`` and ``eval/<embodiment>/``.
    embodiment
        Evaluation folder name (``body9_act9``, ``body9_act9_sampled``; see
        :func:`~infantroll.analysis.evaluations.find_evaluations`); None picks the trained
        embodiment's folder, else the only one.
    options
        Analysis settings; None uses those of ``RUN/analysis/summary.json`` when that
        analysis matches the evaluation, else the paper's defaults.
    """

    def __init__(self, run_dir: Path | str, embodiment: str | None = None,
                 options: AnalysisOptions | None = None) -> None:
        self.run_dir = Path(run_dir)
        self.embodiment, self.folder = self._folder(embodiment)
        self._record: EvaluationRecord | None = None
        self._record_lock = threading.Lock()
        # With a matching analysis only its small tables are read now; the time series
        # (trajectories.npz, ~100 MB unpacked for 1000 episodes) wait for the first episode.
        episodes = pd.read_parquet(self.folder / EPISODES_FILE) if (
            self.folder / EPISODES_FILE).is_file() else None
        saved = None if options is not None or episodes is None else _analysis_labels(
            self.run_dir, self.embodiment, episodes)
        if saved is not None:
            self.table, self.options = saved
            self.labels_from = f"{ANALYSIS_DIR}/{EPISODES_FILE}"
            self.n_episodes = len(self.table)
            self.dt = self._dt()
        else:
            self.options = options or AnalysisOptions()
            self.table = episode_table(self.record, embodiment=self.embodiment,
                                       run=self.run_dir.name, options=self.options)
            self.labels_from = "analysed now (no matching RUN/analysis)"
            self.n_episodes, self.dt = self.record.n_episodes, self.record.dt
        self._replayer = _Replayer(self.run_dir, self.embodiment)

    def _dt(self) -> float:
        """The sample interval, read alone from the archive.

        A damaged or missing archive is reported by
        :func:`~infantroll.rollouts.records.load_evaluation`.
        """
        try:
            with np.load(self.folder / TRAJECTORIES_FILE, allow_pickle=False) as z:
                return float(z["dt"])
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
            return self.record.dt

    @property
    def record(self) -> EvaluationRecord:
        """The evaluation's time series (read on first use)."""
        with self._record_lock:
            if self._record is None:
                self._record = load_evaluation(self.folder)
            return self._record

    def _folder(self, embodiment: str | None) -> tuple[str, Path]:
        folders = find_evaluations(self.run_dir, embodiment)
        if embodiment is None and len(folders) > 1:
            trained = _trained_embodiment(self.run_dir)
            if trained not in folders:
                raise ValueError(f"{self.run_dir} has several evaluations {sorted(folders)}; "
                                 "pick one with --embodiment")
            return trained, folders[trained]
        name = next(iter(folders))
        return name, folders[name]

    def close(self) -> None:
        """Free the replay environment."""
        self._replayer.close()

    # -- index and selection --------------------------------------------------------------
    def index(self) -> list[dict[str, Any]]:
        """One small row per episode: outcome, labels and why a roll was not classified."""
        rows = self.table.reindex(columns=list(_INDEX_COLUMNS)).to_dict(orient="records")
        return [{k: _plain(v) for k, v in row.items()} for row in rows]

    def select(self, episodes: Sequence[int] = (), labels: Sequence[str] = ()) -> list[int]:
        """Episode indices: those listed (all if none), kept if they carry any of ``labels``.

        Raises
        ------
        ValueError
            An episode outside the evaluation, or a label not in :data:`LABELS`.
        """
        n = self.n_episodes
        for k in episodes:
            if isinstance(k, bool) or int(k) != k or not 0 <= k < n:
                raise ValueError(f"--episode {k!r} is not an episode of {self.embodiment} "
                                 f"(0 to {n - 1})")
        for label in labels:
            if label not in LABELS:
                raise ValueError(f"--label {label!r} is not a label; allowed: "
                                 f"{', '.join(LABELS)}")
        chosen = list(dict.fromkeys(int(k) for k in episodes)) or list(range(n))
        if labels:
            chosen = [k for k in chosen if self._has_label(k, labels)]
        return chosen

    def _has_label(self, k: int, labels: Sequence[str]) -> bool:
        row = self.table.iloc[k]
        success = bool(row["success"])
        outcome = {"rolled"} if success else {"failed"}
        # Only classified, included rolls carry a pattern, as in the distributions.
        tags = {row["support"], row["movement"]} if bool(row.get("included")) else set()
        return bool((tags | outcome) & set(labels))

    # -- per episode ------------------------------------------------------------------------
    def scene(self) -> dict[str, Any]:
        """Bodies and geoms of the embodiment's model, for three.js primitives."""
        import mujoco

        model = self._replayer.model()
        geoms = []
        for g in range(model.ngeom):
            kind = mujoco.mjtGeom(int(model.geom_type[g])).name.removeprefix("mjGEOM_").lower()
            mat = int(model.geom_matid[g])
            rgba = model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[g]
            geoms.append({
                "name": mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}",
                "body": int(model.geom_bodyid[g]), "type": kind,
                "size": [float(v) for v in model.geom_size[g]],
                "pos": [float(v) for v in model.geom_pos[g]],
                "quat": [float(v) for v in model.geom_quat[g]],  # MuJoCo order: w, x, y, z
                "rgba": [float(v) for v in rgba],
            })
        bodies = [{"name": mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}",
                   "parent": int(model.body_parentid[b])} for b in range(model.nbody)]
        return {"bodies": bodies, "geoms": geoms}

    def model(self) -> Any:
        """The embodiment's ``MjModel`` (the one the episodes are replayed on)."""
        return self._replayer.model()

    def poses(self, qpos: np.ndarray) -> np.ndarray:
        """World pose of every body per state, (T, nbody, 7): x, y, z, qw, qx, qy, qz.

        ``mj_kinematics`` of each recorded state, so the page's positions are MuJoCo's.
        """
        import mujoco

        model = self._replayer.model()
        data = mujoco.MjData(model)
        out = np.empty((len(qpos), model.nbody, 7))
        for i, q in enumerate(qpos):
            data.qpos[:] = q
            mujoco.mj_kinematics(model, data)
            out[i, :, :3], out[i, :, 3:] = data.xpos, data.xquat
        return out

    def states(self, k: int) -> np.ndarray:
        """``qpos`` of every 100 Hz sample of episode ``k``, replayed from its seed."""
        return self._replay(k)[0]

    def _replay(self, k: int) -> tuple[np.ndarray, float]:
        seed = int(self.record.episodes["seed"].iloc[k])
        qpos, sites = self._replayer.states(seed)
        recorded = self.record.sites[k, self.record.episode_slice(k)]
        if sites.shape != recorded.shape:
            return qpos, math.inf
        return qpos, float(np.max(np.abs(sites.astype(np.float64) - recorded)))

    def body_poses(self, k: int) -> dict[str, Any]:
        """Episode ``k``'s replayed body poses (needs the policy) and the replay check."""
        qpos, replay_error = self._replay(k)
        return {"episode": k, "frames": int(len(qpos)), "poses": _b64(self.poses(qpos)),
                "replay_error_m": _num(replay_error), "replay_tolerance_m": REPLAY_TOLERANCE_M}

    def episode(self, k: int, *, poses: bool = True) -> dict[str, Any]:
        """Everything the page draws for episode ``k`` (JSON-ready).

        ``poses=False`` leaves out the body poses (:meth:`body_poses`): the rest needs no
        replay, so the server sends it at once and the poses when the policy is loaded.
        """
        rec, valid = self.record, self.record.episode_slice(k)
        row = analyze_episode(rec, k, options=self.options)
        saved = self.table.iloc[k]
        rho = rec.rho[k, valid]
        sites = rec.sites[k, valid].astype(np.float64)
        lateral = lateral_displacements(sites, rec.lateral_axis[k])
        out: dict[str, Any] = {
            "episode": k, "embodiment": self.embodiment, "run": self.run_dir.name,
            "seed": int(rec.episodes["seed"].iloc[k]), "dt": rec.dt,
            "frames": int(rec.length[k]) + 1, "success": bool(rec.episodes["success"].iloc[k]),
            "rho": _b64(rho), "side_lying_rho": self.options.side_lying_rho,
            "success_rho": self._success_rho(),
            "t_side_lying": _num(rec.episodes["t_side_lying"].iloc[k]),
            "t_success": _num(rec.episodes["t_success"].iloc[k]),
            "lateral_axis": [float(v) for v in rec.lateral_axis[k]],
            "torso_start": [float(v) for v in sites[0, SITE_KEYS.index("torso")]],
            "sites_mm": {key: _b64(v) for key, v in lateral.items()},
            "labels": {key: _plain(row[key]) for key in (
                "classified", "included", "reason", "direction", "support", "movement",
                "movement_paper_timing", "movement_code_timing", "r2", "t_torso",
                "n_samples")},
            "labels_from": self.labels_from,
            "labels_agree": all(_same(row[c], saved.get(c)) for c in ("support", "movement")),
            "settings": {"window_s": self.options.window_s,
                         "threshold_mm_s": self.options.threshold_mm_s,
                         "r2_min": self.options.r2_min, "cutoff_hz": self.options.cutoff_hz,
                         "timing_convention": self.options.timing_convention,
                         "crop": self.options.crop, "resample_hz": self.options.resample_hz},
        }
        out["analysis"] = self._analysis(k) if row["classified"] else None
        if poses:
            out.update(self.body_poses(k))
        return out

    def _success_rho(self) -> float:
        from infantroll.rollouts.evaluate import embodiment_config

        body, act = parse_embodiment(self.embodiment)
        return float(embodiment_config(self.run_dir, body, act).success_rho)

    def _analysis(self, k: int) -> dict[str, Any]:
        """Curves and marks of a classified roll, straight from the analysis' functions."""
        opts = self.options
        t, lateral = analysed_series(self.record, k, options=opts)
        result = classify_roll(t, lateral, opts)
        _, filtered, recorded = oriented_limbs(t, lateral, cutoff_hz=opts.cutoff_hz,
                                               direction=result.direction)
        limbs = {}
        for limb in LIMBS:
            fit = result.fits[limb]
            limbs[limb] = {
                "site": LIMB_SITES[result.direction][limb],
                "recorded": _b64(recorded[limb]), "filtered": _b64(filtered[limb]),
                # numpy.gradient of the filtered series: the velocity velocity_peak and
                # window_mean_speed use.
                "velocity": _b64(np.gradient(filtered[limb], t)),
                "fit": _b64(fit(t)), "fit_velocity": _b64(np.gradient(fit(t), t)),
                "fit_determined": bool(fit.determined), "fit_reason": fit.reason,
                "r2": _num(fit.r2), "t_mid": _num(fit.t_mid), "tau": _num(fit.tau),
                "amplitude": _num(fit.amplitude),
                "t_vpeak": _num(result.velocity_peak_time[limb]),
                "t_used": _num(result.peak_time[limb]),
                "forward": bool(result.forward[limb]),
                "timing": result.timing.get(limb), "timing_source": result.timing_source.get(limb),
                "timing_model_free": result.model_free_timing.get(limb),
                "mean_speed": _num(result.mean_speed.get(limb)),
                "normalized_velocity": _num(result.normalized_velocity[limb]),
            }
        return {"t": _b64(t), "direction": result.direction, "t_torso": _num(result.t_torso),
                "window_s": opts.window_s, "threshold_mm_s": opts.threshold_mm_s,
                "support": result.support, "movement": result.movement,
                "movement_by_convention": result.movement_by_convention,
                "excluded": result.excluded, "exclusion_reason": result.exclusion_reason,
                "timed_limbs": list(TIMED_LIMBS), "limbs": limbs}


def _same(a: Any, b: Any) -> bool:
    return (a is None or a != a) and (b is None or b != b) or a == b
