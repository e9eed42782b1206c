"""Built-in experiment specs: ``paper``, ``quick``, ``exploration`` and the others below.

``reproduction`` is the paper's main study at population scale
(``docs/results.md``): matched ages 1, 3, 6 (8 seeds each) and 9 months (16 seeds),
10^6 timesteps with the ``paper`` preset; every model on the 4x4 cross-embodiment grid
(40 episodes per cell); 100 pattern episodes per 6- and 9-month model, deterministic
and sampled; 1000 episodes of the 9-month seed-0 model, no sweep. ``reproduction_paper``
is the same study (same name) with the paper's 18/18/18/36 seeds: run it into the same
``--out`` (or ``--results``) and only the runs not yet there are trained.

``chaos`` is the seconds-long study the fault-injection drills break. ``quick`` runs in
minutes; ``exploration`` compares exploration methods (below) and
``exploration_quick`` is its minutes-long variant. ``toward_infants`` asks which
developmental ingredient brings the learned roll toward real infants (below; its
document is ``docs/toward-infants.md``) and ``toward_infants_quick`` is its
minutes-long variant.

``milestones`` is the milestone ladder (docs/milestones.md): four tasks (prone head lift,
supine-to-prone and prone-to-supine roll, sitting without support; the keys of
:data:`MILESTONE_TASKS`) at body ages 1, 3, 6, 9 and 12 months, matched, 4 seeds,
``paper`` preset, 10^6 timesteps, 40 matched evaluation episodes (deterministic for
success, sampled too). The supine-to-prone roll at 1-9 months is the committed
``reproduction`` study's (:data:`MILESTONE_REUSED`): those 16 runs are left out of the
spec and read from ``results/reproduction`` by the document, which checks that their
saved training settings are the ones this spec would give them.
``milestones_quick`` is its minutes-long variant (every task, 2 ages, one seed).

``paper`` follows the paper and the authors' scripts (docs/reference.md#paper-protocol):

* main conditions: matched ages 1, 3, 6 (18 seeds each) and 9 months (36 seeds),
  10^6 timesteps, SB3 default PPO, alpha 0.02, lr 3e-4;
* evaluation: 40 episodes on every (body, actuation) pair of {1, 3, 6, 9} months
  (Fig. 3), 100 episodes of the trained embodiment for patterns (Figs. 4, 5) and 1000
  episodes of seed 0 at 9 months (Fig. 6);
* sweep at 9 months (Fig. 7): alpha 0.01, 0.02, 0.04, 0.06, 0.08 (the authors' set) at
  lr 3e-4, and lr 5e-5, 1e-4, 2e-4, 3e-4, 1e-3 at alpha 0.02. The authors' scripts show
  5e-5, 1e-4, 2e-4 and 3e-4 (runs at 6 months) and a help string names 1e-3; which of
  them the appendix figure used is not known. 18 seeds per sweep value (one batch of the
  authors' 19 hosts); the selected values reuse the main 9-month condition.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

from infantroll.experiments.spec import ExperimentSpec, read_spec_file, spec_from_dict
from infantroll.train.config import TrainConfig, ppo_preset


def paper_values() -> dict[str, Any]:
    """The ``paper`` spec as a plain dict (edit a copy to make a variant)."""
    return {
        "name": "paper",
        "seeds": 18,
        # The paper's budget and checkpoints are the run defaults (10^6 and 10^5 steps).
        "total_timesteps": TrainConfig.total_timesteps,
        "checkpoint_every": TrainConfig.checkpoint_every,
        "preset": "paper",
        "conditions": [
            {"body_age": 1}, {"body_age": 3}, {"body_age": 6}, {"body_age": 9, "seeds": 36},
        ],
        "evaluation": {
            "episodes": 40, "embodiments": "grid", "grid_ages": [1, 3, 6, 9],
            "pattern_episodes": 100, "single_model_episodes": 1000,
            "single_model": "age9", "single_model_seed": 0,
        },
        "sweep": {
            "body_age": 9, "alpha": [0.01, 0.02, 0.04, 0.06, 0.08],
            "lr": [5e-5, 1e-4, 2e-4, 3e-4, 1e-3], "seeds": 18,
        },
    }


def quick_values() -> dict[str, Any]:
    """The ``quick`` spec as a plain dict: 2 ages x 2 seeds, a short budget, every figure."""
    return {
        "name": "quick",
        "seeds": [0, 1],
        "total_timesteps": 20_480,
        "checkpoint_every": 10_240,
        "preset": "fast",
        "conditions": [{"body_age": 3}, {"body_age": 9}],
        "evaluation": {
            "episodes": 10, "embodiments": "grid", "grid_ages": [1, 3, 6, 9],
            "pattern_episodes": 20, "single_model_episodes": 40,
        },
        # Each sweep's first value is the main condition's, so those runs are reused.
        "sweep": {"body_age": 9, "alpha": [0.02, 0.04],
                  "lr": [ppo_preset("fast").learning_rate, 1e-3], "seeds": [0, 1]},
    }


#: Exploration methods of the ``exploration`` study, as condition settings: SB3's white
#: noise, coloured noise at beta 0.5 (best on average in Hollenstein et al. 2024) and 1
#: (pink), the infant schedule 0.69 -> 0.88 (López et al. 2026), gSDE and RND.
EXPLORATION_METHODS: Mapping[str, Mapping[str, Any]] = MappingProxyType({
    "white": {},
    "beta0.5": {"noise_beta": 0.5},
    "pink": {"noise_beta": 1.0},
    "infant": {"noise_schedule": "infant"},
    "gsde": {"use_sde": True},
    "rnd": {"intrinsic": "rnd"},
})


def _exploration_conditions(ages: tuple[float, ...]) -> list[dict[str, Any]]:
    return [{"body_age": age, **settings} for age in ages
            for settings in EXPLORATION_METHODS.values()]


def exploration_values() -> dict[str, Any]:
    """The ``exploration`` spec: 6- and 9-month bodies x six exploration methods x 6 seeds.

    Paper preset and budget (1e6 timesteps); matched evaluation with 40 success and 100
    pattern episodes, so the report compares learning curves, final success, time to
    side-lying and unique patterns per model across methods.
    """
    return {
        "name": "exploration",
        "seeds": 6,
        "total_timesteps": TrainConfig.total_timesteps,
        "checkpoint_every": TrainConfig.checkpoint_every,
        "preset": "paper",
        "conditions": _exploration_conditions((6, 9)),
        "evaluation": {"episodes": 40, "embodiments": "matched", "pattern_episodes": 100},
    }


def exploration_quick_values() -> dict[str, Any]:
    """A minutes-long variant of ``exploration`` (9 months only, one seed, tiny budget)."""
    return {
        "name": "exploration_quick",
        "seeds": [0],
        "total_timesteps": 4096,
        "checkpoint_every": 4096,
        "preset": "fast",
        "conditions": _exploration_conditions((9,)),
        "env": {"max_steps": 100},
        "evaluation": {"episodes": 2, "embodiments": "matched"},
    }


#: Seeds per age: ``reproduction`` (half the paper's), paper (docs/reference.md#paper-protocol).
#: Oldest first: jobs (and cohorts) run in spec order, and the 9-month condition is also
#: the cohort trainer's learning check against docs/learning.md (docs/cohort.md#learning).
REPRODUCTION_SEEDS: Mapping[float, int] = MappingProxyType({9: 16, 6: 8, 3: 8, 1: 8})
PAPER_SEEDS: Mapping[float, int] = MappingProxyType({9: 36, 6: 18, 3: 18, 1: 18})


def reproduction_values(seeds: Mapping[float, int] = REPRODUCTION_SEEDS) -> dict[str, Any]:
    """The ``reproduction`` spec with ``seeds[age]`` seeds (0, 1, ...) per matched age.

    Every variant is the study named ``reproduction``, so runs of one seed count are
    reused by a larger one (the runner and the results folder take the union of seeds).
    """
    return {
        "name": "reproduction",
        "total_timesteps": 1_000_000,
        "checkpoint_every": 100_000,
        "preset": "paper",
        "conditions": [{"body_age": age, "seeds": n} for age, n in seeds.items()],
        "evaluation": {
            "episodes": 40, "embodiments": "grid", "grid_ages": [1, 3, 6, 9],
            "pattern_episodes": 100, "pattern_ages": [6, 9], "actions": "both",
            "single_model_episodes": 1000, "single_model": "age9", "single_model_seed": 0,
        },
    }


def reproduction_paper_values() -> dict[str, Any]:
    """``reproduction`` with the paper's 18/18/18/36 seeds."""
    return reproduction_values(PAPER_SEEDS)


#: The Fig. 7 sweep of the reproduction (docs/reproduction-plan.md): the paper's alpha and
#: learning-rate values at 9 months, 8 seeds each. Its own study (and results folder,
#: ``results/reproduction_sweep``): the ``reproduction`` folder's spec has no sweep, and
#: a results folder holds one study. So the selected value (alpha 0.02, lr 3e-4) is
#: trained again here, by the same trainer and on the same machine as the other values.
SWEEP_ALPHAS: tuple[float, ...] = (0.01, 0.02, 0.04, 0.06, 0.08)
SWEEP_LRS: tuple[float, ...] = (5e-5, 1e-4, 2e-4, 3e-4, 1e-3)
SWEEP_SEEDS = 8


def reproduction_sweep_values() -> dict[str, Any]:
    """The ``reproduction_sweep`` spec: Fig. 7 at 9 months, success of the trained body.

    The main condition is the sweep's selected value; every sweep run is evaluated on 40
    deterministic episodes of its trained embodiment (the share of successful models per
    value) and logs its training curve (the time to 70 % training success).
    ``examples/reproduction_sweep.toml`` is the same spec for the study's 0.1.0 checkout.
    """
    return {
        "name": "reproduction_sweep",
        "seeds": list(range(SWEEP_SEEDS)),
        "total_timesteps": 1_000_000,
        "checkpoint_every": 100_000,
        "preset": "paper",
        "conditions": [{"body_age": 9}],
        "evaluation": {"episodes": 40, "embodiments": "matched"},
        "sweep": {"body_age": 9, "alpha": list(SWEEP_ALPHAS), "lr": list(SWEEP_LRS)},
    }


def chaos_values() -> dict[str, Any]:
    """The ``chaos`` spec: the seconds-long study that the fault-injection drills break.

    Two runs (ages 3 and 9, ``fast``), four checkpoints each (128 .. 512 of 640
    timesteps) and one evaluation episode: enough files and stages for a fault to land
    in each, small enough to run many times (``tests/chaos``, ``bench/chaos.py``).
    """
    return {
        "name": "chaos", "seeds": [0], "total_timesteps": 640, "checkpoint_every": 128,
        "preset": "fast", "conditions": [{"body_age": 3}, {"body_age": 9}],
        "env": {"max_steps": 30},
        "ppo": {"n_envs": 2, "n_steps": 64, "batch_size": 64, "n_epochs": 1},
        "evaluation": {"episodes": 1},
    }


#: The ladder's milestones (the keys of ``data/real_infants/milestones.toml``) as the task
#: settings a condition gives: ``env.task`` and ``env.start``. The paper's task (roll from
#: supine) is the default and sets nothing, so its conditions equal the reproduction's.
MILESTONE_TASKS: Mapping[str, Mapping[str, str]] = MappingProxyType({
    "head_lift": MappingProxyType({"task": "head_lift", "start": "prone"}),
    "roll_supine": MappingProxyType({"task": "roll", "start": "supine"}),
    "roll_prone": MappingProxyType({"task": "roll", "start": "prone"}),
    "sit": MappingProxyType({"task": "sit", "start": "seated"}),
})
#: Task settings of a condition that sets none (the paper's supine-to-prone roll).
DEFAULT_TASK: Mapping[str, str] = MILESTONE_TASKS["roll_supine"]
#: Body ages of the ladder (months; matched actuation).
MILESTONE_AGES: tuple[float, ...] = (1.0, 3.0, 6.0, 9.0, 12.0)
MILESTONE_SEEDS: tuple[int, ...] = (0, 1, 2, 3)
#: Seconds each task's success condition must hold, and its episode length in control
#: steps, as the registered ids have them (infantroll/HeadLift-v0, infantroll/Sit-v0); the
#: rolls keep the task's defaults.
MILESTONE_HOLD_S: Mapping[str, float] = MappingProxyType({"head_lift": 1.0, "sit": 10.0})
MILESTONE_MAX_STEPS: Mapping[str, int] = MappingProxyType({"sit": 1200})
#: Conditions of the ladder that the committed ``reproduction`` study already trained
#: with the same settings: read from its results folder, not retrained (docs/milestones.md).
MILESTONE_REUSED: Mapping[str, Any] = MappingProxyType({
    "study": "reproduction", "results": "results/reproduction", "milestone": "roll_supine",
    "conditions": MappingProxyType({1.0: "age1", 3.0: "age3", 6.0: "age6", 9.0: "age9"}),
})


def milestone_condition_name(key: str, age: float) -> str:
    """``head_lift_age3``: the ladder's condition of milestone ``key`` at ``age`` months."""
    return f"{key}_age{age:g}"


def milestone_condition(key: str, age: float) -> dict[str, Any]:
    """The spec condition of milestone ``key`` at body age ``age`` (a plain dict).

    Only settings other than the paper task's are written, so the supine-to-prone roll's
    conditions are the reproduction's (and load before ``env.task`` exists).
    """
    task = MILESTONE_TASKS[key]
    env: dict[str, Any] = {}
    if task["task"] != DEFAULT_TASK["task"]:
        env["task"] = task["task"]
    if key in MILESTONE_HOLD_S:
        env["hold_s"] = MILESTONE_HOLD_S[key]
    if key in MILESTONE_MAX_STEPS:
        env["max_steps"] = MILESTONE_MAX_STEPS[key]
    out: dict[str, Any] = {"name": milestone_condition_name(key, age), "body_age": age}
    if task["start"] != DEFAULT_TASK["start"]:
        out["start"] = task["start"]
    if env:
        out["env"] = env
    return out


def milestone_of(condition: Mapping[str, Any]) -> str | None:
    """The milestone a spec condition (plain TOML values) trains, or None for another task.

    The task settings may be given short (``start = "prone"``), by dotted path
    (``"env.start"``) or in the condition's ``env`` table; unset ones are the paper
    task's (:data:`DEFAULT_TASK`).
    """
    env = condition.get("env") or {}
    task = {k: condition.get(k, condition.get(f"env.{k}", env.get(k, DEFAULT_TASK[k])))
            for k in DEFAULT_TASK}
    for key, settings in MILESTONE_TASKS.items():
        if dict(settings) == task:
            return key
    return None


def _milestone_base(name: str) -> dict[str, Any]:
    return {
        "name": name,
        "seeds": list(MILESTONE_SEEDS),
        "total_timesteps": TrainConfig.total_timesteps,
        "checkpoint_every": TrainConfig.checkpoint_every,
        "preset": "paper",
        "evaluation": {"episodes": 40, "embodiments": "matched", "actions": "both"},
    }


def milestones_values() -> dict[str, Any]:
    """The ``milestones`` spec (the ladder) as a plain dict: 4 tasks x 5 ages x 4 seeds.

    Less the 16 supine-to-prone runs at 1-9 months that :data:`MILESTONE_REUSED` names,
    so 64 runs; the tasks need ``env.task`` (the milestone tasks of docs/tasks.md).
    """
    reused = MILESTONE_REUSED["conditions"]
    conditions = [milestone_condition(key, age) for key in MILESTONE_TASKS
                  for age in MILESTONE_AGES
                  if not (key == MILESTONE_REUSED["milestone"] and age in reused)]
    return {**_milestone_base("milestones"), "conditions": conditions}


def milestones_reused_values() -> dict[str, Any]:
    """The ladder's settings for the reused conditions alone (the reuse check's spec).

    The same study settings as :func:`milestones_values`, with the supine-to-prone roll
    at the ages the reproduction covers: what the ladder would train, were they not
    reused.
    """
    key = MILESTONE_REUSED["milestone"]
    return {**_milestone_base("milestones"),
            "conditions": [milestone_condition(key, age)
                           for age in MILESTONE_REUSED["conditions"]]}


def milestones_quick_values() -> dict[str, Any]:
    """A minutes-long ``milestones``: every task at 3 and 9 months, one seed, tiny budget."""
    return {
        "name": "milestones_quick",
        "seeds": [0],
        "total_timesteps": 4096,
        "checkpoint_every": 4096,
        "preset": "fast",
        "conditions": [milestone_condition(key, age) for key in MILESTONE_TASKS
                       for age in (3.0, 9.0)],
        "evaluation": {"episodes": 2, "embodiments": "matched", "actions": "both"},
    }


#: One-way sensorimotor delay of the ``toward_infants`` study (ms): peripheral nerve
#: conduction at the newborn velocity over the 9-month body's arm and leg paths
#: (docs/reference.md#sensorimotor-delays), a multiple of the 5 ms physics step.
TOWARD_INFANTS_DELAY_MS: float = 10.0


@dataclass(frozen=True)
class Baseline:
    """Where a study's untreated models come from, when it does not train them again.

    Attributes
    ----------
    results : str
        A compact results folder, relative to the repository root (where the document
        command runs).
    conditions : mapping of float to str
        Per body age, the condition of that folder whose models are the baseline.
    runs : str
        Its experiment folder (the run folders), for commands that need trajectories.
    """

    results: str
    conditions: Mapping[float, str]
    runs: str


#: Where a ``toward_infants`` study without baselines of its own finds them: the committed
#: reproduction's 9- and 6-month models (paper preset, 10^6 timesteps, alpha 0.02, the
#: same evaluation). The built-in spec trains its own (``age9``, ``age6``), since the
#: document decides only against a baseline of the same package versions, and the
#: reproduction's were made with infantroll 0.1.0; this one is read for a study run from
#: that checkout (docs/results.md). The document checks that the settings and versions
#: equal the study's apart from each switch.
TOWARD_INFANTS_BASELINE = Baseline("results/reproduction",
                                   MappingProxyType({9.0: "age9", 6.0: "age6"}),
                                   "runs/reproduction")


def _toward_ingredients(delay_ms: float = TOWARD_INFANTS_DELAY_MS) -> list[dict[str, Any]]:
    """The 9-month conditions: each developmental ingredient alone (names by default)."""
    half = delay_ms / 2
    return [
        {"body_age": 9, "motor_delay_ms": delay_ms},
        {"body_age": 9, "sensor_delay_ms": delay_ms},
        {"body_age": 9, "motor_delay_ms": delay_ms, "sensor_delay_ms": delay_ms},
        {"body_age": 9, "motor_delay_ms": half, "sensor_delay_ms": half},
        {"body_age": 9, **EXPLORATION_METHODS["infant"]},
        {"body_age": 9, **EXPLORATION_METHODS["pink"]},
        {"body_age": 9, **EXPLORATION_METHODS["rnd"]},
        # Grows from 6 to 9 months while it learns; evaluated at 9 (the final age).
        {"body_age": 9, "growth": {"body_from": 6, "body_to": 9}},
        {"body_age": 9, "touch": "segments"},
    ]


def _toward_delays_at(age: float, delay_ms: float = TOWARD_INFANTS_DELAY_MS
                      ) -> list[dict[str, Any]]:
    """The delay conditions at another age (the second group)."""
    half = delay_ms / 2
    return [{"body_age": age, "motor_delay_ms": delay_ms},
            {"body_age": age, "sensor_delay_ms": delay_ms},
            {"body_age": age, "motor_delay_ms": delay_ms, "sensor_delay_ms": delay_ms},
            {"body_age": age, "motor_delay_ms": half, "sensor_delay_ms": half}]


def toward_infants_values() -> dict[str, Any]:
    """The ``toward_infants`` spec: which developmental ingredient moves the roll toward infants.

    9-month bodies (matched), ``paper`` preset, 10^6 timesteps, seeds 0-7: the baseline
    without any switch (``age9``, the reproduction's settings), motor delay, sensor delay,
    both, both at half (:data:`TOWARD_INFANTS_DELAY_MS`), the infant noise schedule, pink
    noise, RND, growth from 6 to 9 months and touch; the baseline and the four delay
    conditions also at 6 months. Evaluation as ``reproduction``'s at the trained
    embodiment: 40 episodes, 100 pattern episodes, deterministic and sampled. The
    baselines are trained in the study, so they share its code and package versions
    (a baseline from another folder, :data:`TOWARD_INFANTS_BASELINE`, decides only
    where those are the same).
    """
    return {
        "name": "toward_infants",
        "seeds": 8,
        # The budget's older name: this dict is also written to TOML for the baseline's
        # 0.1.0 checkout (docs/results.md), which reads only ``timesteps``.
        "timesteps": 1_000_000,
        "checkpoint_every": 100_000,
        "preset": "paper",
        "conditions": ([{"body_age": 9}] + _toward_ingredients()
                       + [{"body_age": 6}] + _toward_delays_at(6)),
        "evaluation": {"episodes": 40, "embodiments": "matched", "pattern_episodes": 100,
                       "actions": "both"},
    }


def toward_infants_quick_values() -> dict[str, Any]:
    """A minutes-long variant of ``toward_infants`` to try the whole chain.

    ``fast`` preset, seed 0, a tiny budget and short episodes; the 9-month baseline and
    ingredients, the 6-month baseline and one 6-month delay condition. With one seed
    each, its document compares but decides nothing.
    """
    return {
        "name": "toward_infants_quick",
        "seeds": [0],
        "timesteps": 2048,
        "checkpoint_every": 2048,
        "preset": "fast",
        "conditions": ([{"body_age": 9}] + _toward_ingredients()
                       + [{"body_age": 6}] + _toward_delays_at(6)[:1]),
        "env": {"max_steps": 100},
        "evaluation": {"episodes": 2, "embodiments": "matched", "pattern_episodes": 4,
                       "actions": "both"},
    }


PRESETS: Mapping[str, Callable[[], dict[str, Any]]] = MappingProxyType({
    "paper": paper_values,
    "quick": quick_values,
    "exploration": exploration_values,
    "exploration_quick": exploration_quick_values,
    "reproduction": reproduction_values,
    "reproduction_paper": reproduction_paper_values,
    "reproduction_sweep": reproduction_sweep_values,
    "chaos": chaos_values,
    "milestones": milestones_values,
    "milestones_quick": milestones_quick_values,
    "toward_infants": toward_infants_values,
    "toward_infants_quick": toward_infants_quick_values,
})


def preset(name: str) -> ExperimentSpec:
    """A built-in spec by name.

    Raises
    ------
    ValueError
        If ``name`` is not a preset.
    """
    if name not in PRESETS:
        raise ValueError(f"preset={name!r} is not an experiment preset; allowed: "
                         f"{sorted(PRESETS)}")
    return spec_from_dict(PRESETS[name]())


def load_spec(source: str | Path) -> ExperimentSpec:
    """A spec from a TOML file or a preset name (:data:`PRESETS`).

    Raises
    ------
    FileNotFoundError
        If ``source`` is neither an existing file nor a preset.
    ValueError
        If the TOML is malformed or invalid (see :func:`spec_from_dict`).
    """
    path = Path(source)
    if path.is_file():
        return read_spec_file(path)
    if str(source) in PRESETS:
        return preset(str(source))
    raise FileNotFoundError(f"{source} is neither a spec file nor a preset; presets: "
                            f"{sorted(PRESETS)}")
