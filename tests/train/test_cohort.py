"""Cohort training: each member is its preset's learner, in a plain run folder, resumable."""

import io
import json
import textwrap
import zipfile

import numpy as np
import pandas as pd
import pytest
import torch

from infantroll.train import make_config, train
from infantroll.train.cohort import (
    CohortTrainer,
    StackedAdam,
    cohort_configs,
    cohort_support,
    member_dirs,
    resume_cohort,
    train_cohort,
)
from infantroll.train.config import load_config
from infantroll.train.run import checkpoints, prepare_run

pytestmark = pytest.mark.usefixtures("one_torch_thread")

TINY = {"ppo.n_steps": 256, "ppo.batch_size": 128, "ppo.n_epochs": 2, "env.max_steps": 60}
COHORT = cohort_configs(make_config(9, steps=1024, checkpoint_every=512, seed=5)
                        .with_overrides(TINY), 2)


def _weights(run):
    with zipfile.ZipFile(run / "model.zip") as archive:
        return torch.load(io.BytesIO(archive.read("policy.pth")), weights_only=True)


def _progress(run):
    return pd.read_csv(run / "progress.csv").drop(columns=["fps", "wall_s"])


@pytest.mark.parametrize("fused", [False, True])
@pytest.mark.parametrize("lrs", [(1e-2, 3e-3, 1e-3), (1e-3, 1e-3, 1e-3)])
def test_stacked_adam_equals_independent_torch_adams_and_masks_models(fused, lrs):
    gen = torch.Generator().manual_seed(0)
    shapes = [(5, 3), (3,), (40, 7)]  # 280 elements: the kernels' vector loops and tails
    start = [[torch.randn(s, generator=gen) for s in shapes] for _ in range(3)]
    params = [torch.nn.ParameterList([torch.nn.Parameter(t.clone()) for t in m]) for m in start]
    adams = [torch.optim.Adam(p, lr=lr, eps=1e-5, fused=fused)
             for p, lr in zip(params, lrs, strict=True)]
    stacked = [torch.stack([m[j] for m in start]).requires_grad_(True)
               for j in range(len(shapes))]
    adam = StackedAdam(stacked, eps=1e-5, fused=fused)
    masks = [[1, 1, 1], [1, 0, 1], [0, 0, 1], [1, 1, 1], [1, 1, 1]]
    for mask in masks:
        grads = [torch.randn((3, *s), generator=gen) for s in shapes]
        for k in range(3):
            if mask[k]:
                for p, g in zip(params[k], grads, strict=True):
                    p.grad = g[k].clone()
                adams[k].step()
        for p, g in zip(stacked, grads, strict=True):
            p.grad = g.clone()
        adam.step(list(lrs), np.array(mask, dtype=bool))
    assert list(adam.steps) == [4, 3, 5]
    for k in range(3):
        for j in range(len(shapes)):
            assert torch.equal(stacked[j][k], params[k][j]), (k, j)
            state = adams[k].state[params[k][j]]
            assert torch.equal(adam.exp_avg[j][k], state["exp_avg"])
            assert torch.equal(adam.exp_avg_sq[j][k], state["exp_avg_sq"])


def test_one_member_cohort_is_a_plain_paper_run(tmp_path):
    """K = 1: the rollout is the plain run's bit for bit, and one minibatch step of the
    update agrees with SB3's to float rounding, on every CPU.

    Only what is exact is tested exactly. The stacked matmuls' backward and the gradient
    norm's reduction order round differently from SB3's per-model kernels, and how they
    round depends on the CPU's kernels (``ATEN_CPU_CAPABILITY``). One Adam step keeps that
    at a few float32 ulps (measured: 3.0e-8, 1e-4 of a learning-rate step, under
    ``default`` and ``avx2``). A whole ``paper`` update (320 Adam steps) amplifies it to
    up to 9e-3 on an AVX2 CPU, so that is not a property of the code to test; the
    learning check (docs/cohort.md) is the evidence there.
    """
    one_step = {"ppo.n_epochs": 1, "ppo.batch_size": 2048}  # one minibatch of the rollout
    config = make_config(9, steps=2048, checkpoint_every=10**9, seed=0).with_overrides(one_step)
    plain = train(config, tmp_path / "plain", progress=False)
    [member] = train_cohort([config], tmp_path / "cohort", progress=False)
    assert member == tmp_path / "cohort" / "seed0"
    pd.testing.assert_frame_equal(_progress(member), _progress(plain))
    ours, theirs = _weights(member), _weights(plain)
    assert ours.keys() == theirs.keys()
    step = config.ppo.learning_rate  # Adam's first step moves each weight by about lr
    for key in ours:
        torch.testing.assert_close(ours[key], theirs[key], rtol=0, atol=1e-3 * step,
                                   msg=key)
    start = _initial(config)
    assert all(not torch.equal(ours[key], start[key]) for key in ours)  # the update moved all


@pytest.mark.parametrize("noise", [{"ppo.noise_beta": 1.0},
                                   {"ppo.noise_schedule": "infant"},
                                   {"ppo.intrinsic": "rnd", "ppo.intrinsic_coef": 0.5}])
def test_a_coloured_noise_or_rnd_member_explores_as_the_plain_run(tmp_path, noise):
    """Pink noise, the infant schedule (whose exponent changes at each rollout) and RND:
    the rollouts are the plain run's bit for bit (its ``noise_beta`` and ``intrinsic``
    columns included), over several episodes per world and rollouts, so the sequences'
    restarts at episode ends, the schedule and RND's bonus (its terminal observations
    and running statistics) are the plain run's too."""
    config = make_config(9, steps=1024, checkpoint_every=10**9, seed=1).with_overrides(
        {**TINY, **noise})
    plain = train(config, tmp_path / "plain", progress=False)
    [member] = train_cohort([config], tmp_path / "cohort", progress=False)
    ours, theirs = _progress(member), _progress(plain)
    pd.testing.assert_frame_equal(ours, theirs)
    assert ours["episodes"].iloc[-1] > 2 * config.ppo.n_envs  # sequences restarted
    betas = ours["noise_beta"].to_numpy()
    if noise.get("ppo.noise_schedule") == "infant":
        assert len(set(betas)) > 1  # the schedule moved
    elif "ppo.noise_beta" in noise:
        assert set(betas) == {1.0}
    else:
        assert (ours["intrinsic"] != 0).all() and set(betas) == {0.0}
    for key, value in _weights(member).items():
        torch.testing.assert_close(value, _weights(plain)[key], rtol=0, atol=1e-5, msg=key)


@pytest.mark.parametrize("explore", [{"ppo.noise_beta": 1.0}, {"ppo.intrinsic": "rnd"}])
def test_an_exploring_cohort_resumes_exactly(tmp_path, explore):
    """Stopped after its checkpoint and resumed, a pink-noise or RND cohort ends where
    the uninterrupted one does: the noise sequences, their positions and generators,
    and RND's networks, optimiser and statistics, are in the members' checkpoints."""
    configs = [c.with_overrides(explore) for c in COHORT]
    assert cohort_support(configs) is None
    full = train_cohort(configs, tmp_path / "full", progress=False)
    dirs = member_dirs(tmp_path / "stopped", configs)
    for c, d in zip(configs, dirs, strict=True):
        prepare_run(c, d)
    trainer = CohortTrainer(configs, dirs)
    trainer.total_timesteps = 768  # stops after the rollout that writes step 512's
    trainer.learn()
    trainer.close()
    for d in dirs:
        (d / "model.zip").unlink()
    assert all([s for s, _ in checkpoints(d)] == [512] for d in dirs)
    resumed = resume_cohort(dirs, progress=False)
    for ours, theirs in zip(resumed, full, strict=True):
        a, b = _weights(ours), _weights(theirs)
        assert all(torch.equal(a[key], b[key]) for key in a)
        pd.testing.assert_frame_equal(_progress(ours), _progress(theirs))


def test_rollout_pass_samples_sb3s_actions_and_values_them_once_per_rollout(tmp_path):
    """Per step only the actions are computed (bit for bit SB3's, from each model's own
    generator); the values and log-probabilities of the whole rollout come from one
    batched pass, equal to SB3's per-step ``policy(obs)`` up to float rounding."""
    from infantroll.train.agent import policy_kwargs

    configs = cohort_configs(make_config(9, preset="fast", steps=256, seed=3), 2)
    dirs = member_dirs(tmp_path, configs)
    for c, d in zip(configs, dirs, strict=True):
        prepare_run(c, d)
    trainer = CohortTrainer(configs, dirs)
    k, n, dim = 2, configs[0].ppo.n_envs, trainer.worlds.observation_space.shape[0]
    steps, nu = 5, trainer.low.shape[0]
    obs = torch.randn((steps, k, n, dim), generator=torch.Generator().manual_seed(1))
    gens = [torch.Generator().manual_seed(10 + j) for j in range(k)]
    eps = torch.empty((k, n, nu))
    sampled = [trainer.policy.sample(obs[t], gens, eps) for t in range(steps)]
    actions = torch.stack([a for a, _ in sampled])
    values, log_probs = trainer.policy.rollout_values(obs, actions,
                                                      torch.stack([m for _, m in sampled]))
    assert values.shape == log_probs.shape == (steps, k, n)
    for j, member in enumerate(trainer.members):
        agent = member.agent
        policy = type(agent.policy)(agent.observation_space, agent.action_space,
                                    lambda _: 0.0, **policy_kwargs(member.config))
        trainer.policy.copy_into(j, policy)
        torch.manual_seed(10 + j)
        for t in range(steps):
            with torch.no_grad():
                want_a, want_v, want_lp = policy(obs[t, j])
            assert torch.equal(actions[t, j], want_a)
            torch.testing.assert_close(values[t, j], want_v[:, 0], rtol=1e-5, atol=1e-6)
            torch.testing.assert_close(log_probs[t, j], want_lp, rtol=1e-5, atol=1e-4)
    trainer.close()


def _initial(config):
    from infantroll.env.batched import BatchedRollEnv
    from infantroll.train.run import make_agent

    agent = make_agent(config, BatchedRollEnv(1, config.env))
    return {k: v.detach() for k, v in agent.policy.state_dict().items()}


def test_members_learn_as_if_alone_with_per_model_kl_stops(tmp_path):
    """A member of a cohort of two ends where it would in a cohort of its own, also when
    the KL early stops of the two fire at different minibatches."""
    base = make_config(9, preset="fast", steps=512, checkpoint_every=10**9, seed=2) \
        .with_overrides({"ppo.n_steps": 32, "ppo.batch_size": 64, "ppo.n_epochs": 4,
                         "ppo.target_kl": 0.005, "env.max_steps": 40})
    pair = cohort_configs(base, 2)
    dirs = member_dirs(tmp_path / "pair", pair)
    for c, d in zip(pair, dirs, strict=True):
        prepare_run(c, d)
    trainer = CohortTrainer(pair, dirs)
    trainer.learn()
    updates = [m.n_updates for m in trainer.members]
    assert updates[0] != updates[1] and max(updates) < 2 * 4, updates  # stops fired
    [alone] = train_cohort([pair[1]], tmp_path / "alone", progress=False)
    pd.testing.assert_frame_equal(_progress(alone), _progress(dirs[1]))
    for key, value in _weights(alone).items():
        assert torch.allclose(value, _weights(dirs[1])[key], rtol=0, atol=1e-6), key


# Trains COHORT (two groups, one thread each); once both groups wrote their first
# checkpoint it says so and waits to be killed.
KILLED = textwrap.dedent("""
    import sys, threading, time
    from infantroll.train.cohort import CohortTrainer, cohort_configs, train_cohort
    from infantroll.train.config import load_config

    original = CohortTrainer._checkpoint
    lock, written = threading.Lock(), []

    def checkpoint(self, steps):
        original(self, steps)
        with lock:
            written.append(steps)
            if len(written) == 2:
                print("checkpoint", flush=True)
        time.sleep(120)

    CohortTrainer._checkpoint = checkpoint
    train_cohort(cohort_configs(load_config(sys.argv[1]), 2), sys.argv[2], progress=False,
                 groups=2)
""")


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    """COHORT trained without interruption, as two stacked groups in two threads."""
    return train_cohort(COHORT, tmp_path_factory.mktemp("full") / "cohort", progress=False,
                        groups=2)


def test_a_killed_cohort_resumes_to_the_same_weights(full, tmp_path, kill_after_checkpoint):
    from infantroll.train import save_config

    save_config(tmp_path / "config.toml", COHORT[0])
    out = tmp_path / "killed"
    kill_after_checkpoint(KILLED, tmp_path / "config.toml", out)
    dirs = member_dirs(out, COHORT)
    assert all([s for s, _ in checkpoints(d)] == [512] for d in dirs)
    assert not any((d / "model.zip").exists() for d in dirs)
    resumed = resume_cohort(dirs, progress=False)
    for ours, theirs in zip(resumed, full, strict=True):
        a, b = _weights(ours), _weights(theirs)
        assert all(torch.equal(a[key], b[key]) for key in a)
        pd.testing.assert_frame_equal(_progress(ours), _progress(theirs))
        meta = json.loads((ours / "meta.json").read_text())
        assert meta["status"] == "finished" and meta["resumed_at"][0]["timesteps"] == 512
        assert meta["cohort"]["groups"] == 2 and meta["cohort"]["seeds"] == [5, 6]
        assert meta["cohort"]["adam"] == "fused" and meta["cohort"]["values"] == "per rollout"


def test_cohort_run_folders_load_and_evaluate_as_plain_runs(full):
    from stable_baselines3 import PPO

    from infantroll.rollouts.evaluate import evaluate
    from infantroll.train.config import load_config
    from infantroll.train.policy import load_policy_weights

    run = full[1]
    assert load_config(run / "config.toml") == COHORT[1]
    model = PPO.load(run / "model.zip", device="cpu")
    assert model.num_timesteps == 1024
    policy = load_policy_weights(COHORT[1], run / "model.zip")
    obs = torch.zeros((1, *policy.observation_space.shape))
    with torch.no_grad():
        assert torch.equal(policy(obs, deterministic=True)[0],
                           model.policy(obs, deterministic=True)[0])
    out = evaluate(run, episodes=1)
    assert (out / "summary.json").is_file()
    plain_columns = set(_progress(full[0]).columns)
    assert {"timesteps", "episodes", "recent_success", "recent_rho_max"} <= plain_columns


def test_unsupported_settings_train_each_model_alone(tmp_path, monkeypatch):
    from infantroll.train import cohort, run

    grown = [c.with_overrides({"growth.body_from": 3.0, "growth.body_to": 9.0})
             for c in COHORT]
    assert "growth" in cohort_support(grown)
    assert "PPO settings" in cohort_support([COHORT[0], COHORT[1].with_overrides(
        {"ppo.learning_rate": 1e-4})])
    with pytest.raises(ValueError, match="repeat"):
        train_cohort([COHORT[0], COHORT[0]], tmp_path / "same")
    calls = []
    monkeypatch.setattr(run, "train", lambda c, d, **kw: calls.append((c.seed, d)) or d)
    with pytest.warns(UserWarning, match="growth"):
        got = cohort.train_cohort(grown, tmp_path, progress=False)
    assert calls == [(5, tmp_path / "seed5"), (6, tmp_path / "seed6")] and len(got) == 2


def test_a_milestone_task_trains_as_a_cohort(tmp_path):
    configs = [c.with_overrides({"env.task": "head_lift", "env.max_steps": 120})
               for c in COHORT]
    assert configs[0].env.start == "prone" and configs[0].env.hold_s == 1.0
    assert cohort_support(configs) is None
    runs = train_cohort(configs, tmp_path, progress=False, processes=1)
    assert [r.name for r in runs] == ["seed5", "seed6"]
    assert all((r / "model.zip").is_file() for r in runs)


def test_a_warp_cohort_of_a_milestone_task_is_refused_before_any_folder(tmp_path):
    from infantroll.train.cohort import CohortError

    configs = [c.with_overrides({"env.task": "sit", "ppo.backend": "warp"}) for c in COHORT]
    with pytest.raises(CohortError, match="implements env.task='roll' with env.hold_s=0 only"):
        train_cohort(configs, tmp_path / "out", progress=False)
    assert not (tmp_path / "out").exists()


def test_a_motor_delay_trains_as_a_cohort(tmp_path):
    configs = [c.with_overrides({"env.motor_delay_ms": 10}) for c in COHORT]
    assert cohort_support(configs) is None
    runs = train_cohort(configs, tmp_path, progress=False, processes=1)
    assert [r.name for r in runs] == ["seed5", "seed6"]
    assert all((r / "model.zip").is_file() for r in runs)
    for r in runs:  # trained as one cohort, not each member alone
        assert json.loads((r / "meta.json").read_text())["cohort"]["size"] == 2
        assert load_config(r / "config.toml").env.motor_delay_ms == 10.0


@pytest.mark.parametrize("switch", [{"env.motor_delay_ms": 10}, {"env.sensor_delay_ms": 10},
                                    {"env.touch": "segments"}])
def test_a_warp_cohort_with_delays_or_touch_is_refused_before_any_folder(tmp_path, switch):
    from infantroll.train.cohort import CohortError

    configs = [c.with_overrides({**switch, "ppo.backend": "warp"}) for c in COHORT]
    name = next(iter(switch))
    with pytest.raises(CohortError, match=rf"Warp worlds do not implement {name}\b"):
        train_cohort(configs, tmp_path / "out", progress=False)
    assert not (tmp_path / "out").exists()


def test_cli_cohort_trains_seed_folders(tmp_path):
    from typer.testing import CliRunner

    from infantroll.cli import app

    args = ["train", "--cohort", "2", "--seed", "3", "--steps", "128", "--set",
            "ppo.n_steps=128", "--set", "ppo.batch_size=64", "--set", "ppo.n_epochs=1",
            "--out", str(tmp_path / "c"), "--no-progress"]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in (tmp_path / "c").iterdir()) == ["seed3", "seed4"]
    assert all((tmp_path / "c" / s / "model.zip").is_file() for s in ("seed3", "seed4"))


_TENSOR_NUMPY = torch.Tensor.numpy  # before any test patches it


class TorchWorlds:
    """CohortWorlds handing over torch tensors on ``device``, as the Warp worlds do."""

    def __init__(self, inner, device="cpu"):
        self.inner, self.device = inner, torch.device(device)
        self.step_actions = []

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def _out(self, array):
        return torch.from_numpy(array).to(self.device)

    def reset(self):
        return self._out(self.inner.reset())

    def step(self, actions):
        assert actions.device == self.device
        self.step_actions.append(type(actions))
        obs, rewards, dones, infos = self.inner.step(_TENSOR_NUMPY(actions.cpu()))
        return self._out(obs), self._out(rewards), self._out(dones), infos


DEVICE_PATH = make_config(9, preset="fast", steps=512, checkpoint_every=10**9, seed=4) \
    .with_overrides({"ppo.n_steps": 32, "ppo.batch_size": 64, "ppo.n_epochs": 2,
                     "env.max_steps": 20})


def _trainer(tmp_path, name, wrap):
    from infantroll.env.cohort import CohortWorlds

    configs = cohort_configs(DEVICE_PATH, 2)
    dirs = member_dirs(tmp_path / name, configs)
    for c, d in zip(configs, dirs, strict=True):
        prepare_run(c, d)
    worlds = CohortWorlds([c.env for c in configs], DEVICE_PATH.ppo.n_envs)
    return CohortTrainer(configs, dirs, worlds=wrap(worlds)), dirs


def test_the_device_path_keeps_every_tensor_on_the_worlds_device_without_host_copies(
        tmp_path, host_copy_guard):
    """Worlds that hand over torch tensors (the Warp path, here on the CPU): observations,
    rewards and dones go into the policies and buffers as tensors, the only host
    transfers are the done flags per step, the KL stop's (K,) values per minibatch and
    the logged values once per update, and the run is the numpy path's bit for bit."""
    from infantroll.train import cohort

    plain, plain_dirs = _trainer(tmp_path, "numpy", lambda w: w)
    assert plain.device == torch.device("cpu") and not plain.torch_worlds
    plain.learn()

    trainer, dirs = _trainer(tmp_path, "torch", TorchWorlds)
    device = trainer.worlds.device
    assert cohort.trainer_device(trainer.worlds) == trainer.device == device
    host_copy_guard.watch(trainer)
    buffers = []
    collect = trainer._collect

    def keep(*args):
        out = collect(*args)
        buffers.append(out)
        return out

    trainer._collect = keep
    trainer.learn()

    k, n = trainer.k, trainer.ppo.n_envs
    rollouts = 512 // (n * 32)
    assert len(buffers) == rollouts and set(trainer.worlds.step_actions) == {torch.Tensor}
    for buf, obs, starts in buffers:
        assert set(buf) == {"obs", "actions", "rewards", "starts", "values", "log_probs",
                            "advantages", "returns"}
        assert all(isinstance(t, torch.Tensor) and t.device == device
                   for t in (*buf.values(), obs, starts))
    state = [*trainer.policy.params, *trainer.adam.exp_avg, *trainer.adam.exp_avg_sq,
             *(m.last_obs for m in trainer.members), *(m.last_starts for m in trainer.members)]
    assert all(t.device == device for t in state)
    flags = [c for c in host_copy_guard.calls if c[1] == "host_flags"]
    assert len(flags) == rollouts * 32 and all(c[0] == "_collect" and c[2] is torch.Tensor
                                               and c[3] == (k, n) for c in flags)
    kl = [c for c in host_copy_guard.calls if c[1] == "host"]  # fast: ppo.target_kl = 0.4
    assert kl and all(c[0] == "_update" and c[3] == (k,) for c in kl)
    logged = [c for c in host_copy_guard.calls if c[1] == "log_host"]
    assert len(logged) == rollouts and all(c[0] == "_update" for c in logged)
    assert len(host_copy_guard.calls) == len(flags) + len(kl) + len(logged)

    for ours, theirs in zip(dirs, plain_dirs, strict=True):
        a, b = _weights(ours), _weights(theirs)
        assert all(torch.equal(a[key], b[key]) for key in a)
        pd.testing.assert_frame_equal(_progress(ours), _progress(theirs))
    assert _progress(dirs[0])["episodes"].iloc[-1] >= 2 * n  # 20-step episodes: truncations


def test_host_copy_guard_catches_a_numpy_conversion_in_the_rollout(tmp_path, host_copy_guard):
    from infantroll.train import cohort

    trainer, _ = _trainer(tmp_path, "guarded", TorchWorlds)
    host_copy_guard.watch(trainer)
    original = cohort.StackedPolicy.sample

    def sample_then_numpy(self, obs, gens, eps):
        out = original(self, obs, gens, eps)
        np.asarray(out[0])  # what a stray np.* call on a tensor does
        return out

    cohort.StackedPolicy.sample = sample_then_numpy
    try:
        with pytest.raises(AssertionError, match="during the trainer's _collect"):
            trainer.learn()
    finally:
        cohort.StackedPolicy.sample = original


def test_ppo_device_of_a_cohort():
    from infantroll.train.cohort import members

    base = COHORT[0]
    assert "ppo.device other than cpu" in cohort_support(
        [base.with_overrides({"ppo.device": "cuda"})])
    warp = {"ppo.backend": "warp", "ppo.warp_device": "cuda"}
    for device in ("cpu", "cuda"):  # the Warp device trains either way
        assert cohort_support([base.with_overrides({**warp, "ppo.device": device})]) is None
    reason = cohort_support([base.with_overrides({**warp, "ppo.device": "cuda:1"})])
    assert "ppo.device='cuda:1'" in reason and "ppo.warp_device='cuda'" in reason
    on_warp = base.with_overrides({**warp, "ppo.device": "cuda"})
    # the SB3 objects (initial weights, saving) are built on the CPU
    assert members._on_cpu(on_warp) == on_warp.with_overrides({"ppo.device": "cpu"})


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")
def test_the_device_path_on_cuda(tmp_path, host_copy_guard):
    """On a GPU: CPU MuJoCo's worlds handing over CUDA tensors; the trainer runs there,
    with no other host copies, into run folders SB3 loads on the CPU."""
    from stable_baselines3 import PPO

    trainer, dirs = _trainer(tmp_path, "cuda", lambda w: TorchWorlds(w, "cuda"))
    assert trainer.device.type == "cuda"
    host_copy_guard.watch(trainer)
    trainer.learn()
    assert all(t.device == trainer.device for t in (*trainer.policy.params,
                                                     *trainer.adam.exp_avg_sq))
    assert {c[1] for c in host_copy_guard.calls} == {"host_flags", "host"}
    for d in dirs:
        model = PPO.load(d / "model.zip", device="cpu")
        assert model.num_timesteps == 512
        assert all(torch.isfinite(v).all() for v in model.policy.state_dict().values())


def test_every_ppo_field_is_on_the_cohorts_allow_list_or_checked():
    """A PPO field added later must be put on one list or the other on purpose; until
    then the cohort refuses it away from its default (never silently ignores it)."""
    from dataclasses import fields

    from infantroll.train.cohort import COHORT_PPO_CONDITIONS, COHORT_PPO_FIELDS
    from infantroll.train.config import PPOConfig

    names = {f.name for f in fields(PPOConfig)}
    assert not COHORT_PPO_FIELDS & set(COHORT_PPO_CONDITIONS)
    assert names == COHORT_PPO_FIELDS | set(COHORT_PPO_CONDITIONS)


def test_a_ppo_field_the_cohort_does_not_know_is_refused_unless_at_its_default(
        tmp_path, monkeypatch):
    from dataclasses import dataclass, replace

    from infantroll.train import cohort, run
    from infantroll.train.config import PPOConfig
    from infantroll.typed import setting

    @dataclass(frozen=True)
    class FuturePPO(PPOConfig):
        future_switch: bool = setting(False, doc="A switch the cohort was not written for.")

    base = COHORT[0]
    at_default = replace(base, ppo=FuturePPO(**vars(base.ppo)))
    assert cohort_support([at_default]) is None
    on = replace(base, ppo=FuturePPO(**vars(base.ppo), future_switch=True))
    reason = cohort_support([on])
    assert "ppo.future_switch=True (not implemented by the cohort trainer)" in reason
    calls = []
    monkeypatch.setattr(run, "train", lambda c, d, **kw: calls.append(c.seed) or d)
    with pytest.warns(UserWarning, match="future_switch"):  # the plain trainer takes it
        cohort.train_members([on], [tmp_path / "seed5"], progress=False)
    assert calls == [5]


def test_the_allow_list_keeps_what_the_deny_list_accepted():
    """Settings that change nothing without their switch stay cohort settings (no
    existing study's cohort is split), the switches themselves are refused as before."""
    base = COHORT[0]
    for quiet in ({"ppo.noise_beta_to": 1.0}, {"ppo.sde_sample_freq": 4},
                  {"ppo.intrinsic_coef": 0.5}, {"ppo.lean_passes": False},
                  {"ppo.fused_adam": True}, {"ppo.lr_schedule": "linear"},
                  {"ppo.log_std_init": -1.0}, {"ppo.target_kl": 0.4}):
        assert cohort_support([base.with_overrides(quiet)]) is None, quiet
    for loud, why in (({"ppo.use_sde": True}, "gSDE (ppo.use_sde)"),
                      ({"ppo.vec_env": "dummy"}, "ppo.vec_env='dummy'")):
        assert cohort_support([base.with_overrides(loud)]) == f"model 0 (seed 5) uses {why}"
    both = base.with_overrides({"ppo.use_sde": True, "growth.body_from": 3.0,
                                "growth.body_to": 9.0})
    assert cohort_support([both]) == "model 0 (seed 5) uses growth, gSDE (ppo.use_sde)"
    # Coloured noise and RND, once refused, are the cohort's own (its members' SB3
    # objects draw the noise and hold RND); RND not with Warp's device worlds.
    for explore in ({"ppo.noise_beta": 1.0}, {"ppo.noise_schedule": "infant"},
                    {"ppo.intrinsic": "rnd"}):
        assert cohort_support([base.with_overrides(explore)]) is None, explore
    warp = base.with_overrides({"ppo.intrinsic": "rnd", "ppo.backend": "warp"})
    assert cohort_support([warp]) == \
        "model 0 (seed 5) uses ppo.intrinsic with ppo.backend='warp'"


def test_the_fused_adam_kernel_is_checked_against_torchs_public_adam(monkeypatch):
    from infantroll.train import cohort

    assert cohort.fused_adam_check("cpu") is None  # torch >= 2.4: the kernel is torch's Adam
    real = StackedAdam._step_fused

    def drifted(self, lrs, idx):  # the private call no longer means what Adam means
        real(self, [2 * lr for lr in lrs], idx)

    try:
        cohort.fused_adam_check.cache_clear()
        monkeypatch.setattr(StackedAdam, "_step_fused", drifted)
        assert "no longer equals torch.optim.Adam(fused=True) on cpu" in \
            cohort.fused_adam_check("cpu")
        cohort.fused_adam_check.cache_clear()
        monkeypatch.delattr(torch, "_fused_adam_")
        why = cohort.fused_adam_check("cpu")
        assert "fused Adam kernel is not usable on cpu (AttributeError" in why
        assert "\n" not in why
    finally:
        monkeypatch.undo()
        cohort.fused_adam_check.cache_clear()
    assert cohort.fused_adam_check("cpu") is None


def test_a_cohort_steps_adam_unfused_where_the_fused_kernel_fails_its_check(
        tmp_path, monkeypatch):
    from infantroll.train.cohort import optim

    monkeypatch.setattr(optim, "fused_adam_check", lambda device: "the kernel is gone")
    configs = cohort_configs(make_config(9, steps=64, seed=3).with_overrides(
        {"ppo.n_steps": 64, "ppo.batch_size": 32, "ppo.n_epochs": 1}), 2)
    dirs = member_dirs(tmp_path, configs)
    for c, d in zip(configs, dirs, strict=True):
        prepare_run(c, d)
    with pytest.warns(UserWarning, match="the kernel is gone; stepping Adam unfused"):
        trainer = CohortTrainer(configs, dirs)
    try:
        assert not trainer.fused_adam and not trainer.adam.fused
        trainer.learn()
    finally:
        trainer.close()
    for d in dirs:
        meta = json.loads((d / "meta.json").read_text())
        assert meta["cohort"]["adam"] == "single-tensor"
