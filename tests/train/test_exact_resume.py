"""A run killed with SIGKILL and resumed from its checkpoint ends bit for bit as one that was
never interrupted; a checkpoint appears only complete; resume checks what it unpickles."""

import io
import json
import shutil
import textwrap
import zipfile

import pandas as pd
import pytest
import torch

from infantroll.train import RunError, make_config, resume, train
from infantroll.train.provenance import check_trusted, checkpoints

TINY = {"ppo.n_steps": 256, "ppo.batch_size": 128, "ppo.n_epochs": 2, "env.max_steps": 60}
CONFIG = make_config(9, steps=1536, checkpoint_every=512, seed=3).with_overrides(TINY)

# Trains CONFIG; right after its first checkpoint it says so and waits to be killed.
KILLED_RUN = textwrap.dedent("""
    import sys, time
    from infantroll.train import train
    from infantroll.train.callbacks import CheckpointCallback
    from infantroll.train.config import load_config

    original = CheckpointCallback._on_rollout_start

    def on_rollout_start(self):
        before = self._next
        original(self)
        if before is not None and self._next != before:  # a checkpoint was just written
            print("checkpoint", flush=True)
            time.sleep(120)

    CheckpointCallback._on_rollout_start = on_rollout_start
    train(load_config(sys.argv[1]), sys.argv[2], progress=False)
""")


def _weights(run):
    with zipfile.ZipFile(run / "model.zip") as archive:
        return torch.load(io.BytesIO(archive.read("policy.pth")), weights_only=True)


@pytest.fixture(scope="module")
def killed(tmp_path_factory, kill_after_checkpoint):
    """A run folder whose trainer was killed with SIGKILL right after its first checkpoint."""
    from infantroll.train import save_config

    folder = tmp_path_factory.mktemp("exact")
    save_config(folder / "config.toml", CONFIG)
    run = folder / "killed"
    kill_after_checkpoint(KILLED_RUN, folder / "config.toml", run)
    return run


def test_a_resumed_run_equals_an_uninterrupted_one_bit_for_bit(killed, tmp_path):
    assert [s for s, _ in checkpoints(killed)] == [512] and not (killed / "model.zip").exists()
    resume(killed, progress=False)
    full = train(CONFIG, tmp_path / "full", progress=False)
    ours, theirs = _weights(killed), _weights(full)
    assert ours.keys() == theirs.keys()
    for key in ours:
        assert torch.equal(ours[key], theirs[key]), key
    meta = json.loads((killed / "meta.json").read_text())
    assert meta["resumed_at"] == [{"timesteps": 512, "checkpoint": "step_000000512.zip",
                                   "exact": True, "time": meta["resumed_at"][0]["time"]}]
    # The training log numbers episodes on across the resume, as the full run does.
    a, b = pd.read_csv(killed / "progress.csv"), pd.read_csv(full / "progress.csv")
    assert a["timesteps"].tolist() == b["timesteps"].tolist() == [256 * i for i in range(1, 7)]
    assert a["episodes"].tolist() == b["episodes"].tolist()
    assert a["recent_return"].tolist() == b["recent_return"].tolist()


def test_a_checkpoint_is_visible_only_with_its_state_and_hash(killed):
    folder = killed / "checkpoints"
    names = sorted(p.name for p in folder.iterdir())
    stems = {n.split(".")[0] for n in names}
    for stem in stems:
        assert {f"{stem}.zip", f"{stem}.state.npz", f"{stem}.state.json"} <= set(names) or \
            f"{stem}.zip" not in names
    meta = json.loads((killed / "meta.json").read_text())
    for _, path in checkpoints(killed):
        check_trusted(killed, path, meta)  # the recorded hash matches


def test_resume_refuses_a_checkpoint_it_did_not_save_unless_trusted(killed, tmp_path):
    run = tmp_path / "swapped"
    shutil.copytree(killed, run)
    shutil.rmtree(run / "checkpoints")
    (run / "model.zip").unlink(missing_ok=True)
    meta = json.loads((run / "meta.json").read_text())
    meta.update(status="running", timesteps=0)
    (run / "meta.json").write_text(json.dumps(meta))
    # A checkpoint from elsewhere (here: another run's model) under a recorded name.
    (run / "checkpoints").mkdir()
    foreign = run / "checkpoints" / "step_000000512.zip"
    shutil.copyfile(killed / "model.zip", foreign)
    with pytest.raises(RunError, match=r"differs from the sha256 recorded.*--trust"):
        resume(run, progress=False)
    meta["sha256"].pop("checkpoints/step_000000512.zip")
    (run / "meta.json").write_text(json.dumps(meta))
    with pytest.raises(RunError, match="has no hash recorded in meta.json"):
        resume(run, progress=False)
    assert not (run / "model.zip").exists()  # refused before anything was written
