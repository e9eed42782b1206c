"""Cohort members' TensorBoard logs: a plain run's scalars, computed per model."""

import json

import numpy as np
import pytest
import torch
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from infantroll.train import make_config, train
from infantroll.train.cohort import cohort_configs, train_cohort
from infantroll.train.cohort.logs import UpdateLog

pytestmark = pytest.mark.usefixtures("one_torch_thread")

TINY = {"ppo.n_steps": 256, "ppo.batch_size": 128, "ppo.n_epochs": 2, "env.max_steps": 60}


def _scalars(run):
    """``{tag: {step: value}}`` of a run folder's TensorBoard log."""
    [events] = {p.parent for p in (run / "tb").rglob("events.out.tfevents.*")}
    acc = EventAccumulator(str(events))
    acc.Reload()
    return {tag: {e.step: e.value for e in acc.Scalars(tag)} for tag in acc.Tags()["scalars"]}


def test_members_write_the_tags_of_a_plain_run_at_its_steps(tmp_path):
    config = make_config(9, steps=768, checkpoint_every=10**9, seed=5).with_overrides(TINY)
    plain = _scalars(train(config, tmp_path / "plain", progress=False))
    members = train_cohort(cohort_configs(config, 2), tmp_path / "cohort", progress=False)
    assert {"train/approx_kl", "train/explained_variance", "rollout/ep_rew_mean",
            "time/fps"} <= plain.keys()
    for run in members:
        logged = _scalars(run)
        assert logged.keys() == plain.keys()
        assert all(logged[tag].keys() == plain[tag].keys() for tag in plain)
        meta = json.loads((run / "meta.json").read_text())
        assert meta["cpu_shared_by"] == 2


def test_a_one_member_cohort_logs_the_plain_runs_values(tmp_path):
    """K = 1, one minibatch per update: the first rollout's scalars are the plain run's
    bit for bit, the first update's ``train/*`` values equal to float rounding (its
    losses are evaluated before any step; ``std`` after one Adam step)."""
    one_step = {"ppo.n_epochs": 1, "ppo.batch_size": 2048}
    config = make_config(9, steps=4096, checkpoint_every=10**9, seed=0).with_overrides(one_step)
    plain = _scalars(train(config, tmp_path / "plain", progress=False))
    [member] = train_cohort([config], tmp_path / "cohort", progress=False)
    ours = _scalars(member)
    assert ours.keys() == plain.keys()
    for tag in plain:
        if tag.startswith(("rollout/", "reward/")):
            assert ours[tag][2048] == plain[tag][2048], tag
        elif tag.startswith("train/"):
            # The losses are of order 1 (normalised advantages): the policy-gradient
            # loss, a mean of terms near 0, agrees to float32 rounding of order-1 terms.
            assert ours[tag].keys() == plain[tag].keys() == {4096}, tag
            assert ours[tag][4096] == pytest.approx(plain[tag][4096], rel=1e-5, abs=1e-6), tag


def test_update_log_averages_as_sb3s_train_and_stops_counting_a_stopped_model():
    """Two models, two epochs of two minibatches; model 1's KL stops it at epoch 1's
    first minibatch, which SB3 still counts (and whose loss it logs last)."""
    from stable_baselines3.common.logger import Logger

    class FakeMember:
        def __init__(self):
            self.agent = type("Agent", (), {})()
            self.agent.logger = Logger(folder=None, output_formats=[])
            self.n_updates = 2

    log = UpdateLog(2, torch.device("cpu"))
    counted = [[True, True], [True, True], [True, True], [True, False]]
    for i, rows in enumerate(counted):
        value = torch.tensor([float(i), 10.0 + i])
        parts = {"kl": value / 100, "pg": value, "value": value + 1, "entropy": -value,
                 "clip": value / 10}
        log.minibatch(i // 2, np.array(rows), value * 2, parts)
    members = [FakeMember(), FakeMember()]
    buf = {"values": torch.tensor([[[0.0, 1.0], [0.0, 1.0]], [[1.0, 2.0], [1.0, 2.0]]]),
           "returns": torch.tensor([[[0.0, 1.0], [0.0, 2.0]], [[1.0, 2.0], [2.0, 2.0]]])}
    log.record(members, buf, [1e-3, 2e-3], 0.2, torch.zeros(2, 3))
    first, second = (m.agent.logger.name_to_value for m in members)
    assert first["train/policy_gradient_loss"] == pytest.approx(1.5)  # minibatches 0-3
    assert second["train/policy_gradient_loss"] == pytest.approx(11.0)  # 0-2
    assert first["train/approx_kl"] == pytest.approx(0.025)  # its last epoch: 2 and 3
    assert second["train/approx_kl"] == pytest.approx(0.12)  # its last epoch: 2 only
    assert first["train/loss"] == 6.0 and second["train/loss"] == 24.0
    assert second["train/value_loss"] == pytest.approx(12.0)
    assert second["train/entropy_loss"] == pytest.approx(-11.0)
    assert second["train/clip_fraction"] == pytest.approx(1.1)
    assert first["train/learning_rate"] == 1e-3 and second["train/learning_rate"] == 2e-3
    assert first["train/explained_variance"] == 1.0
    assert second["train/explained_variance"] == pytest.approx(1 - 0.25 / 0.75)
    assert first["train/std"] == 1.0 and first["train/clip_range"] == 0.2
