"""One member of a cohort: its SB3 object, generators, logs and plain run folder.

Each member keeps what a plain run keeps besides its weights and Adam state (which the
cohort stacks): its SB3 ``PPO`` object (initial weights, saving, loading), a torch and a
numpy generator continuing the streams a plain run draws from, ``progress.csv``, the
episode metrics and ``meta.json``. Its checkpoints are plain ones, written by
:func:`infantroll.train.run.write_checkpoint`: ``step_<t>.zip`` is its SB3 object with the
member's weights and Adam state put back, and the state files hold its worlds, its
generators (where a plain run keeps torch's and numpy's global states) and its episode
counters. A cohort checkpoint at step ``t`` is the set of its members' step-``t``
checkpoints (:func:`common_checkpoint`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch

from infantroll.runfolder import PROGRESS_FILE, RunFolder
from infantroll.torchutil import host
from infantroll.train import provenance, run, sb3_state
from infantroll.train import state as exact
from infantroll.train.agent import agent_class, make_agent
from infantroll.train.cohort.optim import StackedAdam
from infantroll.train.cohort.policy import StackedPolicy
from infantroll.train.cohort.support import CohortError
from infantroll.train.config import TrainConfig
from infantroll.train.noise import ColoredNoiseProcess

#: Run folders of a cohort: ``DIR/seed<N>``.
MEMBER_DIR = "seed{seed}"


def member_dirs(out: Path, configs: Sequence[TrainConfig]) -> list[Path]:
    """``out/seed<N>`` of each member."""
    return [Path(out) / MEMBER_DIR.format(seed=c.seed) for c in configs]


def cohort_members(out: Path | str) -> list[Path]:
    """The member run folders ``out/seed<N>`` of a cohort folder, by seed."""
    found = [d for d in Path(out).glob("seed*") if (d / "config.toml").is_file()
             and d.name.removeprefix("seed").isdigit()]
    if not found:
        raise CohortError(f"{out} holds no cohort member folders (seed<N>/config.toml)")
    return sorted(found, key=lambda d: int(d.name.removeprefix("seed")))


def common_checkpoint(run_dirs: Sequence[Path]) -> int | None:
    """The newest step at which every member has a complete checkpoint (None: fresh)."""
    sets = []
    for d in run_dirs:
        sets.append({s for s, path in provenance.checkpoints(d)
                     if provenance.readable(path) and exact.has_state(path.with_suffix(""))})
    if not any(sets):
        return None
    common = set.intersection(*sets)
    if not common:
        raise CohortError("the members share no complete checkpoint; resume each alone "
                          "with `infantroll train --resume DIR/seed<N>`")
    return max(common)


def _on_cpu(config: TrainConfig) -> TrainConfig:
    """``config`` with ``ppo.device = "cpu"``: the SB3 objects of a cohort live on the CPU."""
    if config.ppo.device == "cpu":
        return config
    return replace(config, ppo=replace(config.ppo, device="cpu"))


@dataclass
class Member:
    """What the cohort keeps per model besides its stacked weights and Adam state."""

    config: TrainConfig
    run_dir: Path
    agent: Any  # its SB3 PPO object: initial weights, saving, loading
    torch_rng: torch.Generator
    numpy_rng: np.random.RandomState
    log: Any
    metrics: Any
    meta: dict[str, Any]
    num_timesteps: int = 0
    n_updates: int = 0
    last_obs: Any = None  # (N, obs_dim) tensor on the trainer's device: next rollout's start
    last_starts: Any = None  # (N,) bool tensor: whether each world's episode starts there

    @property
    def noise(self) -> ColoredNoiseProcess | None:
        """The coloured-noise process of its SB3 object (None: white noise).

        The cohort draws from it as the plain run's policy would (:mod:`.rollout`), so
        that its checkpoints save, and its resumes restore, the same process.
        """
        return getattr(self.agent, "noise_process", None)

    @property
    def curious(self) -> bool:
        """Whether its SB3 object adds an RND bonus (``ppo.intrinsic = "rnd"``)."""
        return getattr(self.agent, "rnd", None) is not None

    def intrinsic_rewards(self, next_obs: list[np.ndarray]) -> np.ndarray:
        """Its RND bonus ``(n_steps, N)`` (float32) of a rollout, as a plain run's buffer adds it.

        ``next_obs``: each step's next observations (the terminal one where an episode
        ended; :func:`~infantroll.train.exploration.next_observations`). RND lives in the
        SB3 object, so its checkpoints save it as a plain run's do.
        """
        return self.agent.intrinsic_rewards(np.stack(next_obs), np.float32)

    def start_noise(self, starts: np.ndarray) -> None:
        """As the plain run's training start: fresh sequences where episodes start."""
        if self.noise is not None:
            self.noise.reset(starts)

    def schedule_noise(self) -> None:
        """As the plain run's rollout start: the noise exponent of its schedule now."""
        schedule = getattr(self.agent, "noise_schedule", None)
        if self.noise is not None and schedule is not None:
            self.noise.beta = schedule.beta_at(self.num_timesteps)

    def mark_running(self, checkpoint: Path | None, record: Mapping[str, Any]) -> None:
        """``meta.json``: running, where this session started, and the cohort ``record``."""
        run.mark_running(self.run_dir, self.meta, self.num_timesteps, checkpoint, True,
                         {"cohort": dict(record)})

    def sync_agent(self, k: int, policy: StackedPolicy, adam: StackedAdam) -> Any:
        """The SB3 object with model ``k``'s weights, Adam state and counters put back."""
        agent = self.agent
        policy.copy_into(k, agent.policy)
        named = dict(agent.policy.named_parameters())
        adam.store_into(k, agent.policy.optimizer, [named[n] for n in policy.names])
        agent.num_timesteps = self.num_timesteps
        sb3_state.set_n_updates(agent, self.n_updates)
        sb3_state.set_rollout_start(agent, host(self.last_obs), host(self.last_starts))
        return agent

    def write_checkpoint(self, k: int, steps: int, policy: StackedPolicy, adam: StackedAdam,
                         env: Any) -> None:
        """Write the member's plain checkpoint of step ``steps`` (``env``: its worlds)."""
        agent = self.sync_agent(k, policy, adam)
        state = exact.capture(agent, env, self.metrics,
                              rng=exact.rng_state(self.torch_rng, self.numpy_rng))
        run.write_checkpoint(self.run_dir, self.meta, agent, steps, state, (self.log, None))

    def finish(self, k: int, policy: StackedPolicy, adam: StackedAdam,
               began: tuple[float, float], *, shared_by: int) -> None:
        """``model.zip``, the logs and ``meta.json`` status finished, as a plain run's.

        ``shared_by``: the members this process trained. Its CPU time is theirs together
        and cannot be told apart per member, so ``cpu_s_last_session`` is the process's
        and ``cpu_shared_by`` says by how many members it is shared.
        """
        agent = self.sync_agent(k, policy, adam)
        agent.logger.close()
        run.finish_run(self.run_dir, self.meta, agent, (self.log, None), began,
                       {"cpu_shared_by": shared_by})


def _agent(config: TrainConfig, run_dir: Path, env: Any, meta: dict[str, Any],
           checkpoint: Path | None, *, trust: bool
           ) -> tuple[Any, dict[str, Any] | None, tuple[torch.Generator, np.random.RandomState]]:
    """The member's SB3 object, its saved resume state (None: fresh) and generators."""
    if checkpoint is None:
        agent = make_agent(_on_cpu(config), env)
        # make_agent seeded torch's and numpy's global generators with the seed and drew
        # the initial weights: the model's streams continue from here.
        return agent, None, exact.generators(exact.rng_state())
    if not trust:
        provenance.check_trusted(run_dir, checkpoint, meta)
    agent = agent_class(config).load(checkpoint, env=env, device="cpu")
    if not exact.has_state(checkpoint.with_suffix("")):
        raise CohortError(f"{checkpoint} has no resume state; continue it with "
                          f"`infantroll train --resume {run_dir}`")
    saved = exact.load_state(checkpoint.with_suffix(""))
    return agent, saved, exact.generators(saved["rng"])


def load_member(config: TrainConfig, run_dir: Path, env: Any, step: int | None, *,
                trust: bool, device: torch.device) -> tuple[Member, Path | None]:
    """The member of ``run_dir`` on ``env``, fresh or from its checkpoint of ``step``.

    Returns it and the checkpoint it continues from (None: fresh). Its rollout start
    (``last_obs``, ``last_starts``) is on ``device``; a fresh member's is set at the first
    reset.
    """
    from stable_baselines3.common.logger import Logger

    from infantroll.train.callbacks import EpisodeMetricsCallback
    from infantroll.train.progress import ProgressLog, TrainingProgressBar

    meta = provenance.read_meta(run_dir)
    checkpoint = None if step is None else RunFolder(run_dir).checkpoint(step)
    agent, saved, (gen, rs) = _agent(config, run_dir, env, meta, checkpoint, trust=trust)
    start = int(agent.num_timesteps)
    log = ProgressLog.load(run_dir / PROGRESS_FILE, up_to=start)
    bar = TrainingProgressBar(config.total_timesteps, start, enabled=False)
    metrics = EpisodeMetricsCallback(log, bar, n_envs=config.ppo.n_envs)
    agent.set_logger(Logger(folder=None, output_formats=[]))
    metrics.init_callback(agent)
    member = Member(config, run_dir, agent, gen, rs, log, metrics, meta,
                    num_timesteps=start, n_updates=sb3_state.n_updates(agent))
    if saved is not None:
        exact.set_vec_env_state(env, saved["vec_env"])
        metrics.set_state(saved["metrics"])
        exact.restore_exploration(agent, saved)
        member.last_obs = torch.tensor(np.asarray(saved["last_obs"], dtype=np.float32),
                                       device=device)
        member.last_starts = torch.tensor(np.asarray(saved["last_episode_starts"],
                                                     dtype=bool), device=device)
    return member, checkpoint
