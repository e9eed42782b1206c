"""Cohort training: K PPO models learn in lockstep, each its preset's learner.

A cohort is ``K`` run configurations that share every PPO setting and the budget (they
differ in seed, and may differ in the task, e.g. the body age). Each model keeps what a
plain run has: its own policy and value networks, Adam state, rollout buffer, RNG
streams, seed and run folder (``config.toml``, ``progress.csv`` with the same columns,
checkpoints, ``meta.json``, ``model.zip``). What is batched:

* the physics of all ``K x N`` worlds: one :class:`~infantroll.env.cohort.CohortWorlds`
  step per control step (a thread pool of native ``mj_step`` calls);
* the policy passes: the ``K`` networks are stacked tensors, one batched matmul per
  layer for all models (:class:`~.policy.StackedPolicy`), forward and backward; per control step
  only the policy network runs (the actions), the values and log-probabilities of a
  rollout's steps are computed once, after it;
* the update: per-model minibatches are gathered into ``(K, batch, ...)`` tensors and one
  loss of all models is differentiated; advantage normalisation, the losses, gradient
  clipping (each model's own norm), Adam (:class:`~.optim.StackedAdam`, torch's fused kernel,
  per-model step counts) and SB3's KL early stop act per model. A model whose stop
  fired is masked (no gradient, no Adam step, no further minibatch permutations) while
  the others finish the update.

Per model, the random streams are the ones a plain run draws from, each in its own
generator: the policy is initialised by the model's own SB3 ``PPO`` object (built by
:func:`infantroll.train.make_agent`, which seeds everything with the model's seed),
actions are sampled from a ``torch.Generator`` that continues torch's global stream from
there, minibatch permutations come from a ``numpy.random.RandomState`` seeded as SB3
seeds numpy's global one, and world ``i`` is reset with ``seed + i``. So with ``K = 1`` the
rollout (actions, observations, rewards) is a plain run's bit for bit, and the weights
after an update equal its weights up to float rounding in the rollout's batched values,
the batched matmuls' backward, the gradient norm and the fused Adam
(``tests/train/test_cohort.py``; ``docs/cohort.md``).

The trainer's tensors (stacked weights, Adam moments, rollout buffer, GAE, minibatches)
live on one device, the worlds' (:func:`~.trainer.trainer_device`): the Warp device with
``ppo.backend = "warp"``, whose worlds hand over observations, rewards and dones as
torch tensors there; the CPU with CPU MuJoCo's numpy worlds, where the same code gives
the numbers of the earlier numpy trainer bit for bit. The RNGs, the episode bookkeeping
and every SB3 object stay on the host (:class:`~.trainer.CohortTrainer`).

Checkpoints are plain ones: each model's ``step_<t>.zip`` is its SB3 ``PPO`` object with
the model's weights and Adam state put back, and its state files hold its worlds, its
generators (in the fields where a plain run keeps torch's and numpy's global states)
and its episode counters. A cohort checkpoint at step ``t`` is the set of its members'
step-``t`` checkpoints; :func:`~.api.resume_cohort` continues from the newest step that every
member has complete, and ``infantroll train --resume DIR/seed<N>`` continues one member
alone, exactly, as a plain run.

The package, one idea per module:

* :mod:`.support`: what the cohort implements (the PPO allow-lists, :func:`cohort_support`);
* :mod:`.policy`: the stacked networks and their passes (:class:`StackedPolicy`);
* :mod:`.optim`: the stacked Adam and its fused-kernel check (:class:`StackedAdam`);
* :mod:`.members`: one member's SB3 object, generators, run folder and checkpoints;
* :mod:`.rollout`: one rollout of every model, timeout bootstraps, GAE;
* :mod:`.update`: PPO's update of every model (losses, clipping, the KL stop);
* :mod:`.trainer`: :class:`CohortTrainer`, which builds the members and runs the loop;
* :mod:`.processes`: a cohort's groups in pinned processes of their own;
* :mod:`.api`: the entry points (:func:`train_cohort`, :func:`train_members`,
  :func:`resume_cohort`) and the placement of a cohort's groups in threads or
  processes.
"""

from infantroll.train.cohort.api import (
    DEFAULT_GROUPS,
    DEFAULT_PROCESSES,
    cohort_configs,
    resume_cohort,
    train_cohort,
    train_members,
)
from infantroll.train.cohort.members import MEMBER_DIR, Member, cohort_members, member_dirs
from infantroll.train.cohort.optim import FUSED_ADAM, StackedAdam, fused_adam_check
from infantroll.train.cohort.policy import StackedPolicy
from infantroll.train.cohort.support import (
    COHORT_PPO_CONDITIONS,
    COHORT_PPO_FIELDS,
    CohortError,
    check_ready,
    cohort_ppo_support,
    cohort_support,
)
from infantroll.train.cohort.trainer import CohortTrainer, hands_tensors, trainer_device

__all__ = ["COHORT_PPO_CONDITIONS", "COHORT_PPO_FIELDS", "DEFAULT_GROUPS", "DEFAULT_PROCESSES",
           "FUSED_ADAM", "MEMBER_DIR", "CohortError", "CohortTrainer", "Member", "StackedAdam",
           "StackedPolicy", "check_ready", "cohort_configs", "cohort_members",
           "cohort_ppo_support", "cohort_support", "fused_adam_check", "hands_tensors",
           "member_dirs", "resume_cohort", "train_cohort", "train_members", "trainer_device"]
