"""Experiment grids: specs, jobs on a process pool or a Ray cluster, aggregated tables.

* :func:`load_spec`, :func:`spec_from_dict`, :func:`preset` - typed experiment specs
  (``quick`` and ``paper`` built in);
* :func:`expand_jobs`, :func:`run_job` - one job per (condition, seed): train, evaluate
  on each embodiment, analyse;
* :func:`run_experiment` - run them all (``local``, ``ray`` or ``inline`` backend),
  resumably, with retries, then :func:`aggregate` into ``tables/*.parquet``;
* :func:`load_results`, :func:`merge_results` - the compact results folder every
  experiment keeps up to date (:mod:`infantroll.experiments.results`);
* :func:`estimate_wall_time`, :func:`measured_costs`, :func:`study_cost` - what the
  study costs on N nodes.
"""

from infantroll.experiments.costs import (
                                          ANCHOR_COSTS,
                                          RunCosts,
                                          WallTimeEstimate,
                                          estimate_wall_time,
                                          measured_costs,
                                          study_cost,
)
from infantroll.experiments.jobs import Evaluation, Job, JobResult, expand_jobs, run_job
from infantroll.experiments.presets import PRESETS, load_spec, preset
from infantroll.experiments.results import load_results, merge_results
from infantroll.experiments.runner import ExperimentFailed, run_experiment
from infantroll.experiments.spec import (
                                          Condition,
                                          EvaluationPlan,
                                          ExperimentSpec,
                                          Sweep,
                                          save_spec,
                                          spec_from_dict,
)
from infantroll.experiments.tables import RESULT_TABLES, TABLES, aggregate, load_tables

__all__ = [
    "ANCHOR_COSTS",
    "PRESETS",
    "RESULT_TABLES",
    "TABLES",
    "Condition",
    "Evaluation",
    "EvaluationPlan",
    "ExperimentFailed",
    "ExperimentSpec",
    "Job",
    "JobResult",
    "RunCosts",
    "Sweep",
    "WallTimeEstimate",
    "aggregate",
    "estimate_wall_time",
    "expand_jobs",
    "load_spec",
    "load_results",
    "load_tables",
    "measured_costs",
    "merge_results",
    "preset",
    "run_experiment",
    "run_job",
    "save_spec",
    "spec_from_dict",
    "study_cost",
]
