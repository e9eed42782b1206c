"""Synthetic experiment tables with the schema of :mod:`infantroll.experiments.tables`.

For tests, figure development and trying the report without training anything. The
episode table is made up (success rises with actuation age, rolls get faster with age,
each model rolls to one side, patterns are drawn from fixed distributions) and every
other result table is then built from it by the same functions the aggregator uses,
so the schemas cannot drift apart.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from infantroll.analysis.reference import paper_numbers
from infantroll.experiments import tables as agg
from infantroll.experiments.jobs import expand_jobs
from infantroll.experiments.spec import ExperimentSpec, spec_from_dict
from infantroll.rollouts.records import embodiment_name

_SUPPORT = ("TS", "IA", "IAb", "IL", "ILb", "NS")
_MOVEMENT = ("A", "B", "C", "D", "E", "F", "other")
_SUPPORT_P = (0.45, 0.25, 0.02, 0.05, 0.15, 0.08)
_MOVEMENT_P = (0.25, 0.2, 0.1, 0.08, 0.07, 0.05, 0.25)
#: Timing tuple (IL, IA, CA, CL) behind each synthetic movement label; "other" gets the
#: contralateral leg leading, the commonest reason on real policies.
_TIMINGS = {"A": ("stationary", "stationary", "synchronous", "synchronous"),
            "B": ("stationary", "stationary", "synchronous", "following"),
            "C": ("synchronous", "stationary", "synchronous", "synchronous"),
            "D": ("synchronous", "stationary", "synchronous", "following"),
            "E": ("stationary", "synchronous", "synchronous", "following"),
            "F": ("synchronous", "synchronous", "synchronous", "synchronous"),
            "other": ("synchronous", "stationary", "synchronous", "leading")}
_OFFSET_S = {"stationary": np.nan, "synchronous": 0.0, "leading": -0.15, "following": 0.15}
#: Normalised velocities (1/s) of TR, CA, CL per age: the paper's (data/paper/paper.toml).
_VELOCITY = {age: tuple(limbs[limb][0] for limb in ("TR", "CA", "CL"))
             for age, limbs in paper_numbers().velocity.items()}


def synthetic_spec(seeds: int = 3, ages: Sequence[float] = (1, 3, 6, 9)) -> ExperimentSpec:
    """A small spec with every feature: grid evaluation, patterns, single model, sweep."""
    return spec_from_dict({
        "name": "synthetic", "seeds": seeds, "total_timesteps": 20_480,
        "conditions": [{"body_age": a} for a in ages],
        "evaluation": {"episodes": 10, "embodiments": "grid", "grid_ages": list(ages),
                       "pattern_episodes": 20, "single_model_episodes": 60},
        "sweep": {"body_age": max(ages), "alpha": [0.01, 0.04], "lr": [1e-4, 1e-3]},
    })


def _success_p(body: float, act: float, alpha: float, lr: float) -> float:
    base = {1.0: 0.15, 3.0: 0.55, 6.0: 0.9, 9.0: 0.95}.get(act, min(1.0, act / 9.0))
    penalty = 0.5 * max(0.0, alpha - 0.02) / 0.06 + (0.3 if lr >= 1e-3 else 0.0)
    return float(np.clip(base - 0.02 * abs(body - act) / 8 - penalty, 0.02, 0.99))


def _episode_rows(rng: np.random.Generator, run: dict[str, Any], body: float, act: float,
                  n: int) -> list[dict[str, Any]]:
    p = _success_p(body, act, run["alpha"], run["lr"])
    direction = run["direction"]
    v_tr, v_ca, v_cl = _VELOCITY.get(run["train_body_age"], (4.0, 4.0, 4.0))
    rows = []
    for i in range(n):
        success = bool(rng.random() < p)
        included = success and bool(rng.random() < 0.9)
        row = {**{k: run[k] for k in ("run", "condition", "role", "train_body_age",
                                      "train_actuation_age", "alpha", "lr")},
               "train_seed": run["seed"], "embodiment": embodiment_name(body, act),
               "body_age": body, "actuation_age": act, "episode": i, "seed": 1000 + i,
               "success": success,
               "t_side_lying": float(rng.lognormal(np.log(0.75 - 0.03 * act), 0.25))
               if success else np.nan,
               "direction": direction if success else None, "classified": success,
               # No random draws here, so every other synthetic number stays as it was.
               "rho_max": 1.0 if success else 0.25 + 0.05 * act,
               "included": included,
               "support": rng.choice(_SUPPORT, p=_SUPPORT_P) if success else None,
               "movement": rng.choice(_MOVEMENT, p=_MOVEMENT_P) if success else None}
        for limb, mean in (("TR", v_tr), ("CA", v_ca), ("CL", v_cl), ("IA", 3.0),
                           ("IL", 3.0)):
            row[f"v_{limb}"] = float(rng.normal(mean, 1.4)) if included else np.nan
        row["t_success"] = 1.4 * row["t_side_lying"]  # full roll after side-lying
        row.update(_timing_columns(row["movement"]))
        rows.append(row)
    return rows


def _timing_columns(movement: str | None) -> dict[str, Any]:
    """Timing, source and peak columns consistent with the movement label (no RNG)."""
    row: dict[str, Any] = {"actions": "deterministic", "t_torso": np.nan,
                           "t_vpeak_TR": np.nan}
    timings = _TIMINGS.get(movement) if movement else None
    if timings is not None:
        row.update(t_torso=0.3, t_vpeak_TR=0.3)
    for i, limb in enumerate(("IL", "IA", "CA", "CL")):
        timing = timings[i] if timings else None
        t = 0.3 + _OFFSET_S[timing] if timing else np.nan
        row.update({f"timing_{limb}": timing, f"timing_mf_{limb}": timing,
                    f"timing_source_{limb}": (None if timing is None else "stationary"
                                              if timing == "stationary" else "fit"),
                    f"t_peak_{limb}": t, f"t_vpeak_{limb}": t})
    return row


def synthetic_tables(spec: ExperimentSpec | None = None, *,
                     seed: int = 0) -> dict[str, pd.DataFrame]:
    """Every table of :data:`infantroll.experiments.TABLES`, made up but consistent.

    Parameters
    ----------
    spec : ExperimentSpec or None
        The experiment to fake; None uses :func:`synthetic_spec`.
    seed : int
        Random seed.

    Returns
    -------
    dict of str to pandas.DataFrame
        Keyed by table name.
    """
    spec = spec or synthetic_spec()
    rng = np.random.default_rng(seed)
    jobs = expand_jobs(spec, Path("synthetic"))
    single = spec.single_model_run()
    info = pd.DataFrame([agg.run_row(spec, job, "done", single) for job in jobs])
    rows: list[dict[str, Any]] = []
    for job, run in zip(jobs, info.to_dict("records"), strict=True):
        run["direction"] = "left" if rng.random() < 0.5 else "right"
        for ev in job.evaluations:
            rows += _episode_rows(rng, run, ev.body_age, ev.actuation_age, ev.episodes)
    ep = agg.flag_episodes(spec, pd.DataFrame(rows))
    return agg.derive_tables(spec, info, ep, _curves(rng, info), _actuation(rng, ep),
                             _jobs(rng, jobs))


def with_success(spec: ExperimentSpec, tables: Mapping[str, pd.DataFrame],
                 success: Mapping[str, bool]) -> dict[str, pd.DataFrame]:
    """``tables`` derived again with some runs' success episodes all rolled, or none.

    ``success`` maps a run id to True (every episode of its success set rolled) or
    False (none did). Only that ``success`` column changes, so patterns, velocities and
    every other run stay as they were: for tests of what depends on which models are
    successful (Fig. 6's rule). ``spec`` may differ from the tables' in report settings
    such as ``evaluation.single_model_rule``.
    """
    ep = tables["episodes"].copy()
    for run, rolled in success.items():
        ep.loc[(ep["run"] == run) & ep["matched"] & ep["success_set"], "success"] = rolled
    single = spec.single_model_run()
    info = pd.DataFrame([agg.run_row(spec, job, "done", single)
                         for job in expand_jobs(spec, Path("synthetic"))])
    return agg.derive_tables(spec, info, ep, tables["learning_curves"], tables["actuation"],
                             tables["jobs"])


def _curves(rng: np.random.Generator, info: pd.DataFrame) -> pd.DataFrame:
    rows = []
    steps = np.arange(1, 11) * 2048
    for run in info.to_dict("records"):
        ceiling = _success_p(run["train_body_age"], run["train_actuation_age"], run["alpha"],
                             run["lr"])
        for k, t in enumerate(steps):
            rows.append({"run": run["run"], "condition": run["condition"],
                         "role": run["role"], "seed": run["seed"], "alpha": run["alpha"],
                         "lr": run["lr"], "train_body_age": run["train_body_age"],
                         "timesteps": int(t), "episodes": 4 * (k + 1),
                         "recent_success": float(np.clip(ceiling * (k + 1) / len(steps)
                                                         + rng.normal(0, 0.03), 0, 1)),
                         "recent_return": float(rng.normal(100 * k, 5)),
                         "recent_rho_max": float(np.clip(0.1 * k, 0, 1)),
                         "recent_length": float(500 - 30 * k)})
    return pd.DataFrame(rows)


def _actuation(rng: np.random.Generator, ep: pd.DataFrame) -> pd.DataFrame:
    rows = []
    chosen = ep[ep["single_model"] & ep["included"].astype(bool)]
    t = np.arange(60) * 0.01
    for pattern in ("A", "B", "C", "D", "E", "F"):
        hits = chosen[chosen["movement"] == pattern]
        if hits.empty:
            continue
        row = hits.iloc[0]
        for j, part in enumerate(("TR", "IA", "CA", "IL", "CL")):
            peak = 0.2 + 0.05 * j + rng.normal(0, 0.03)
            values = 0.2 + 0.6 * np.exp(-((t - peak) / 0.08) ** 2)
            rows += [{"run": row["run"], "episode": int(row["episode"]),
                      "movement": pattern, "support": row["support"],
                      "direction": row["direction"], "part": part, "t_s": float(tk),
                      "actuation": float(v), "t_side_lying": float(row["t_side_lying"])}
                     for tk, v in zip(t, values, strict=True)]
    return pd.DataFrame(rows, columns=["run", "episode", "movement", "support", "direction",
                                       "part", "t_s", "actuation", "t_side_lying"])


def _jobs(rng: np.random.Generator, jobs: Sequence[Any]) -> pd.DataFrame:
    rows = []
    for job in jobs:
        steps = job.config.total_timesteps
        train_s = steps * 1.5e-3 + 5 + rng.normal(0, 1)
        eval_s = job.episodes * 0.8
        rows.append({"run": job.job_id, "condition": job.condition, "seed": job.seed,
                     "status": "done", "attempts": 1, "error": None, "host": "synthetic",
                     "timesteps": steps, "planned_episodes": job.episodes,
                     "trained_steps": float(steps), "evaluated_episodes": float(job.episodes),
                     "train_s": train_s, "eval_s": eval_s, "analysis_s": 0.05 * job.episodes,
                     "total_s": train_s + eval_s + 0.05 * job.episodes + 3})
    return pd.DataFrame(rows)


def write_synthetic_results(folder: Path | str, spec: ExperimentSpec | None = None, *,
                            seed: int = 0, runs: Sequence[str] | None = None,
                            adjust: Callable[[pd.DataFrame], pd.DataFrame] | None = None
                            ) -> Path:
    """A results folder (:mod:`infantroll.experiments.results`) of synthetic runs.

    Every run of :func:`synthetic_tables` (or only ``runs``) is written with the same
    writer the runner uses, so :func:`~infantroll.experiments.results.load_results`
    reads it back into tables equal to :func:`synthetic_tables` in every derived table.
    ``adjust`` (for a known answer: e.g. one condition's rolls made slower) gets the
    whole episode table and returns it changed before the runs are written; the
    folder's summary tables are then derived from the changed episodes.

    Returns
    -------
    pathlib.Path
        ``folder``.
    """
    import tomli_w

    from infantroll.experiments import results as res

    spec = spec or synthetic_spec()
    tables = synthetic_tables(spec, seed=seed)
    if adjust is not None:
        tables["episodes"] = adjust(tables["episodes"].copy())
    folder = Path(folder)
    res.claim_results(folder, spec)
    versions = res.current_versions()
    label = ["condition", "role", "train_body_age", "train_actuation_age", "alpha", "lr",
             "train_seed", "matched", "success_set", "pattern_set", "single_model"]
    jobs = tables["jobs"].set_index("run")
    for job in expand_jobs(spec, Path("synthetic")):
        if runs is not None and job.job_id not in runs:
            continue
        c = spec.condition(job.condition)
        ep = tables["episodes"]
        episodes = ep[ep["run"] == job.job_id].drop(columns=label).reset_index(drop=True)
        cost = jobs.loc[job.job_id]
        meta = {"run": job.job_id, "condition": job.condition, "seed": job.seed,
                "fingerprint": job.fingerprint(), "finished": "synthetic", "attempts": 1,
                "host": "synthetic", "versions": versions, "git_commit": None,
                "timesteps": job.config.total_timesteps,
                "wall_s": float(cost["train_s"]), "cpu_s": float(cost["train_s"]) * 0.98,
                "train_body_age": c.body_age, "train_actuation_age": c.actuation_age,
                "trainer": "plain",
                **{k: float(cost[k]) for k in ("trained_steps", "evaluated_episodes",
                                                "train_s", "eval_s", "analysis_s",
                                                "total_s")}}
        curves = tables["learning_curves"]
        act = tables["actuation"]
        res.write_run(folder, meta, episodes, tomli_w.dumps(job.config.to_dict()),
                      curve=curves[curves["run"] == job.job_id],
                      actuation=act[act["run"] == job.job_id])
    res.update_results(folder)
    return folder


# -- a synthetic milestone ladder (docs/milestones.md) ---------------------------------
def _write_summary_folder(folder: Path, spec_values: dict[str, Any],
                          runs: Sequence[dict[str, Any]]) -> Path:
    """A results folder's summary files: spec, versions, runs.csv, each run's curve."""
    import json

    import tomli_w

    from infantroll.experiments.results import current_versions
    from infantroll.runfolder import (
        CONFIG_FILE,
        CURVE_FILE,
        RUN_FILE,
        RUNS_DIR,
        SPEC_FILE,
        VERSIONS_FILE,
    )

    folder.mkdir(parents=True, exist_ok=True)
    (folder / SPEC_FILE).write_text(tomli_w.dumps(spec_values), encoding="utf-8")
    (folder / VERSIONS_FILE).write_text(json.dumps({"versions": current_versions()}))
    rows = []
    for run in runs:
        path = folder / RUNS_DIR / run["run"]
        path.mkdir(parents=True, exist_ok=True)
        (path / RUN_FILE).write_text(json.dumps({"run": run["run"], "seed": run["seed"],
                                                 "condition": run["condition"]}))
        share = run["eval_successes"] / run["eval_episodes"]
        steps = np.arange(1, 6) * 2048
        pd.DataFrame({"timesteps": steps, "episodes": np.arange(1, 6) * 4,
                      "recent_success": share * steps / steps[-1]}).to_csv(
            path / CURVE_FILE, index=False)
        if run.get("config") is not None:
            (path / CONFIG_FILE).write_text(run["config"], encoding="utf-8")
        rows.append({k: v for k, v in run.items() if k != "config"})
    pd.DataFrame(rows).to_csv(folder / "runs.csv", index=False)
    return folder


def _summary_run(condition: str, age: float, seed: int, successful: bool,
                 config: str | None = None) -> dict[str, Any]:
    return {"run": f"{condition}_seed{seed}", "condition": condition, "role": "main",
            "body_age": age, "actuation_age": age, "seed": seed, "status": "done",
            "eval_successes": 36 if successful else 4, "eval_episodes": 40,
            "successful_model": successful, "config": config}


def write_synthetic_ladder(folder: Path | str, successes: Mapping[tuple[str, float], int],
                           *, values: dict[str, Any] | None = None) -> Path:
    """The summary of a ladder results folder whose models succeed as ``successes`` says.

    ``successes`` maps (milestone, age) to the number of successful models (seeds 0, 1,
    ... succeed first; unlisted: none); ``values`` is the spec (default the
    ``milestones`` preset's dict). Only what
    :func:`~infantroll.experiments.stored.read_summary` reads is written: the spec as
    plain TOML (its task settings need no typing), ``runs.csv`` and each run's curve.
    """
    from infantroll.experiments.presets import milestone_of, milestones_values

    values = values or milestones_values()
    runs = []
    for c in values["conditions"]:
        key, age = milestone_of(c), float(c["body_age"])
        k = successes.get((str(key), age), 0)
        runs += [_summary_run(c["name"], age, seed, i < k)
                 for i, seed in enumerate(c.get("seeds", values["seeds"]))]
    return _write_summary_folder(Path(folder), values, runs)


def write_synthetic_reproduction(folder: Path | str, successes: Mapping[float, int], *,
                                 seeds: Sequence[int] = (0, 1, 2, 3),
                                 altered: Mapping[str, Mapping[str, Any]] | None = None
                                 ) -> Path:
    """The summary of a ``reproduction`` folder whose runs the ladder reuses.

    Each run ``age<A>_seed<S>`` gets the saved config the ladder gives its
    supine-to-prone roll at that age and seed, except that ``altered`` (run -> {dotted
    setting: value}) changes some, so that the reuse check has something to refuse.
    """
    import tomli_w

    from infantroll.experiments.presets import (
        MILESTONE_REUSED,
        milestone_condition_name,
        milestones_reused_values,
    )

    check = spec_from_dict(milestones_reused_values())
    key = MILESTONE_REUSED["milestone"]
    runs = []
    for age, condition in MILESTONE_REUSED["conditions"].items():
        for i, seed in enumerate(seeds):
            config = check.train_config(check.condition(milestone_condition_name(key, age)),
                                        seed).to_dict()
            for path, value in (altered or {}).get(f"{condition}_seed{seed}", {}).items():
                section, _, name = path.rpartition(".")
                (config[section] if section else config)[name] = value
            runs.append(_summary_run(condition, age, seed, i < successes.get(age, 0),
                                     tomli_w.dumps(config)))
    values = {"name": "reproduction", "seeds": list(seeds), "total_timesteps": 1_000_000,
              "conditions": [{"name": c, "body_age": a, "seeds": list(seeds)}
                             for a, c in MILESTONE_REUSED["conditions"].items()]}
    return _write_summary_folder(Path(folder), values, runs)
