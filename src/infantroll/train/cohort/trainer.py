"""The cohort trainer: ``K`` PPO learners in lockstep, built, looped and saved.

:class:`CohortTrainer` builds (or loads) every member (:mod:`.members`), stacks their
networks (:mod:`.policy`) and Adam states (:mod:`.optim`) on one device, and alternates
a rollout of all models (:mod:`.rollout`) with their update (:mod:`.update`),
checkpointing each member as a plain run would.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import torch

from infantroll.env.worlds import Worlds
from infantroll.train.cohort import logs, optim, rollout, update
from infantroll.train.cohort.members import Member, common_checkpoint, load_member
from infantroll.train.cohort.optim import StackedAdam
from infantroll.train.cohort.policy import StackedPolicy
from infantroll.train.cohort.rollout import Buffer
from infantroll.train.cohort.support import CohortError, cohort_support
from infantroll.train.config import TrainConfig


def trainer_device(worlds: Worlds) -> torch.device:
    """The device a cohort trainer keeps its tensors on: ``worlds.device`` or the CPU.

    Worlds whose ``device`` is a ``torch.device`` (:class:`~infantroll.env.warp.WarpWorlds`)
    hand over torch tensors there; any other worlds (CPU MuJoCo's
    :class:`~infantroll.env.cohort.CohortWorlds`) hand over numpy arrays, used on the CPU.
    """
    return worlds.device if worlds.device is not None else torch.device("cpu")


def hands_tensors(worlds: Worlds) -> bool:
    """Whether ``worlds`` take and return torch tensors (a ``torch.device`` attribute)."""
    return isinstance(getattr(worlds, "device", None), torch.device)


def _make_worlds(configs: list[TrainConfig], threads: int | None) -> Worlds:
    """The physics of every model's ``n_envs`` worlds: Warp's or CPU MuJoCo's."""
    p = configs[0].ppo
    if p.backend == "warp":
        from infantroll.env.warp import WarpWorlds

        return WarpWorlds([c.env for c in configs], p.n_envs, device=p.warp_device)
    from infantroll.env.cohort import CohortWorlds

    return CohortWorlds([c.env for c in configs], p.n_envs, threads=threads)


def _fused_adam(device: torch.device) -> bool:
    """Whether to step Adam through torch's fused kernel on ``device``.

    :data:`~.optim.FUSED_ADAM` where that kernel still is torch's public fused Adam
    there (:func:`~.optim.fused_adam_check`); else the unfused path, with a warning.
    """
    if optim.FUSED_ADAM and (why := optim.fused_adam_check(device.type)):
        warnings.warn(f"cohort training: {why}; stepping Adam unfused (torch's "
                      "single-tensor algorithm, the same up to rounding)", stacklevel=3)
        return False
    return optim.FUSED_ADAM


class CohortTrainer:
    """``K`` PPO learners in lockstep (see :mod:`infantroll.train.cohort`).

    ``CohortTrainer(members_configs, run_dirs, worlds=None)`` builds (or, for run folders
    with checkpoints, loads) every member; :meth:`learn` trains all to the budget and
    writes their run folders. ``worlds`` may be any
    :class:`~infantroll.env.worlds.Worlds` (mypy checks :class:`~infantroll.env.cohort.CohortWorlds`
    and :class:`~infantroll.env.warp.WarpWorlds` against it); its ``envs[k]`` is an SB3
    ``VecEnv`` for model ``k``'s PPO object.

    The trainer's tensors (stacked weights, Adam moments, rollout buffer, GAE, minibatches)
    live on :attr:`device` (:func:`trainer_device`): the Warp device for
    ``ppo.backend = "warp"``, whose worlds hand over observations, rewards and dones as
    torch tensors there, which the policies read without a host copy; the CPU otherwise.
    ``ppo.device`` does not move a Warp cohort (it may be ``"cpu"`` or ``ppo.warp_device``;
    :func:`~.support.cohort_support`). What stays on the host: the per-model RNGs (CPU
    generators), the episode infos and metrics (with the ``(K, N)`` done flags each step,
    the one per-step device-to-host copy), the truncated episodes' terminal observations
    (the infos carry them; their values are computed on the device), and every SB3
    object, checkpoint and saved model (weights and moments are copied to the CPU when
    saved).
    """

    def __init__(self, configs: Sequence[TrainConfig], run_dirs: Sequence[Path], *,
                 trust: bool = True, progress: bool = False, worlds: Worlds | None = None,
                 threads: int | None = None, cohort: dict[str, Any] | None = None) -> None:
        reason = cohort_support(configs)
        if reason:
            raise CohortError(reason)
        self.configs = list(configs)
        self.ppo = self.configs[0].ppo
        self.total_timesteps = self.configs[0].total_timesteps
        torch.set_num_threads(self.ppo.torch_threads)
        self.worlds: Worlds = (worlds if worlds is not None
                               else _make_worlds(self.configs, threads))
        self.device = trainer_device(self.worlds)
        #: Torch worlds take the commands as device tensors; numpy worlds as arrays.
        self.torch_worlds = hands_tensors(self.worlds)
        self.k = len(self.configs)
        self.progress = progress
        self.bar: Any = None  # the progress bar while learn() runs with progress on
        self.fused_adam = _fused_adam(self.device)
        self._cohort = cohort or {"seeds": [c.seed for c in self.configs], "groups": 1,
                                  "group": 0}
        self.members: list[Member] = []
        self.start = self._build_members([Path(d) for d in run_dirs], trust=trust)
        self.policy = StackedPolicy([m.agent.policy for m in self.members], self.device)
        self.adam = self._stacked_adam()
        space = self.worlds.action_space
        self.low = torch.as_tensor(space.low, device=self.device)
        self.high = torch.as_tensor(space.high, device=self.device)
        self._check_rollout_pass()

    # -- building ----------------------------------------------------------------------
    def _build_members(self, run_dirs: list[Path], *, trust: bool) -> int:
        """Build (or load) every member, one after the other; the timestep they start at.

        One after the other: a fresh member's SB3 object seeds torch's and numpy's global
        generators, which its own generators continue.
        """
        step = common_checkpoint(run_dirs)
        for k, (config, run_dir) in enumerate(zip(self.configs, run_dirs, strict=True)):
            member, checkpoint = load_member(config, run_dir, self.worlds.envs[k], step,
                                             trust=trust, device=self.device)
            member.mark_running(checkpoint, {
                **self._cohort, "size": len(self._cohort["seeds"]), "group_size": self.k,
                "index_in_group": k, "adam": "fused" if self.fused_adam else "single-tensor",
                "values": "per rollout"})
            self.members.append(member)
        starts = [m.num_timesteps for m in self.members]
        if len(set(starts)) != 1:
            raise CohortError(f"members start at different timesteps {starts}")
        return starts[0]

    def _stacked_adam(self) -> StackedAdam:
        """The members' Adam states, stacked.

        Torch's fused kernel for every preset: for `fast` it is the preset's own Adam;
        for `paper` (SB3's single-tensor Adam) the same algorithm up to rounding, in one
        pass over each stacked tensor instead of seven (a third of the unfused update).
        """
        policies = [m.agent.policy for m in self.members]
        group = policies[0].optimizer.param_groups[0]
        if group.get("weight_decay", 0) or group.get("amsgrad", False):
            raise CohortError("the cohort's Adam has no weight decay or amsgrad")
        adam = StackedAdam(self.policy.params, betas=tuple(group["betas"]),
                           eps=float(group["eps"]), fused=self.fused_adam)
        for k, policy in enumerate(policies):
            named = dict(policy.named_parameters())
            adam.load_from(k, policy.optimizer, [named[name] for name in self.policy.names])
        return adam

    def _check_rollout_pass(self) -> None:
        """Warn if the stacked rollout pass samples other actions than SB3's own.

        Only on the CPU: SB3's pass is the CPU's kernels, which another device's kernels
        need not match in the last bits.
        """
        from stable_baselines3.common.policies import ActorCriticPolicy

        from infantroll.train.agent import policy_kwargs
        from infantroll.train.exploration import NOISE_KWARGS

        if self.device.type != "cpu":
            return
        rng = torch.get_rng_state()
        try:
            obs = torch.randn((self.k, self.ppo.n_envs, *self.worlds.observation_space.shape),
                              generator=torch.Generator().manual_seed(0))
            gens = [torch.Generator().manual_seed(k) for k in range(self.k)]
            eps = torch.empty((self.k, self.ppo.n_envs, self.low.shape[0]))
            got, _ = self.policy.sample(obs, gens, eps)
            same = True
            for k, m in enumerate(self.members):
                # SB3's own policy, whose draws are torch's normal ones (a coloured-noise
                # member's network is the same; its draws are its process's).
                kwargs = {key: value for key, value in policy_kwargs(m.config).items()
                          if key not in NOISE_KWARGS}
                policy = ActorCriticPolicy(m.agent.observation_space, m.agent.action_space,
                                           lambda _: 0.0, **kwargs)
                self.policy.copy_into(k, policy)
                torch.manual_seed(k)
                with torch.no_grad():
                    want, _, _ = policy(obs[k])
                same &= torch.equal(got[k], want.reshape(got[k].shape))
        finally:
            torch.set_rng_state(rng)
        if not same:
            warnings.warn("infantroll.train.cohort: the stacked rollout pass samples other "
                          "actions than SB3's in the last bits with this torch version; "
                          "every model is still its preset's learner, equal to a plain run "
                          "only up to rounding", stacklevel=3)

    # -- one rollout, one update ---------------------------------------------------------
    def tensor(self, x: Any, dtype: torch.dtype | None) -> torch.Tensor:
        """A worlds' output as a tensor on :attr:`device` (no copy where it is one already)."""
        return torch.as_tensor(x, dtype=dtype, device=self.device)

    def _collect(self, obs: torch.Tensor, starts: torch.Tensor
                 ) -> tuple[Buffer, torch.Tensor, torch.Tensor]:
        """One rollout of every model (:func:`.rollout.collect`)."""
        return rollout.collect(self, obs, starts)

    def _update(self, buf: Buffer) -> None:
        """PPO's update of every model on the rollout ``buf`` (:func:`.update.update`)."""
        update.update(self, buf)

    # -- the loop ----------------------------------------------------------------------
    def _first_obs(self) -> tuple[torch.Tensor, torch.Tensor]:
        """Where the first rollout starts: the worlds' reset, or the members' saved start."""
        if self.start == 0:
            obs = self.tensor(self.worlds.reset(), torch.float32)
            starts = torch.ones((self.k, self.ppo.n_envs), dtype=torch.bool, device=self.device)
            self._keep_start(obs, starts)
            return obs, starts
        return (torch.stack([m.last_obs for m in self.members]),
                torch.stack([m.last_starts for m in self.members]))

    def _keep_start(self, obs: torch.Tensor, starts: torch.Tensor) -> None:
        """Each member's copy of where the next rollout starts (what a checkpoint saves)."""
        for j, m in enumerate(self.members):
            m.last_obs, m.last_starts = obs[j].clone(), starts[j].clone()

    def learn(self) -> list[Path]:
        """Train every member to the budget; returns the run folders."""
        from infantroll.train.progress import TrainingProgressBar

        began = time.perf_counter(), time.process_time()
        logs.start(self.members)
        obs, starts = self._first_obs()
        for j, m in enumerate(self.members):
            m.start_noise(rollout.host_flags(starts[j]))
        every = self.configs[0].checkpoint_every
        next_checkpoint = None
        bar = TrainingProgressBar(self.k * self.total_timesteps, self.k * self.start,
                                  enabled=self.progress)
        self.bar = bar if self.progress else None
        iteration = 0  # SB3's count of this session's rollouts (time/iterations)
        with bar:
            while self.members[0].num_timesteps < self.total_timesteps:
                steps = self.members[0].num_timesteps
                # As CheckpointCallback: at the start of the rollout after the update
                # that crossed a multiple of ``checkpoint_every``.
                if next_checkpoint is None:
                    next_checkpoint = (steps // every + 1) * every
                elif steps >= next_checkpoint:
                    self._checkpoint(steps)
                    next_checkpoint = (steps // every + 1) * every
                buf, obs, starts = self._collect(obs, starts)
                self._keep_start(obs, starts)
                iteration += 1
                logs.dump_rollout(self.members, iteration)
                self._update(buf)
        for k, m in enumerate(self.members):
            m.finish(k, self.policy, self.adam, began, shared_by=self.k)
        return [m.run_dir for m in self.members]

    def _checkpoint(self, steps: int) -> None:
        """Every member's plain checkpoint of step ``steps``."""
        for k, m in enumerate(self.members):
            m.write_checkpoint(k, steps, self.policy, self.adam, self.worlds.envs[k])

    def close(self) -> None:
        """Release the worlds' threads."""
        close = getattr(self.worlds, "close", None)
        if callable(close):
            close()
