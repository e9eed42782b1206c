"""A damaged newest checkpoint or resume state is detected; the one before it is used, and
the run still ends bit for bit as an uninterrupted one."""

import io
import json
import shutil
import zipfile

import pytest
import torch

from infantroll.train import make_config, resume, train
from infantroll.train.provenance import checkpoints

pytestmark = pytest.mark.slow  # trains a run of 768 steps first

CONFIG = make_config(9, steps=768, checkpoint_every=256, seed=3).with_overrides(
    {"ppo.n_steps": 128, "ppo.batch_size": 64, "ppo.n_epochs": 1, "env.max_steps": 30})


def _weights(run):
    with zipfile.ZipFile(run / "model.zip") as archive:
        return torch.load(io.BytesIO(archive.read("policy.pth")), weights_only=True)


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    """An uninterrupted run (checkpoints at 256 and 512)."""
    return train(CONFIG, tmp_path_factory.mktemp("full") / "run", progress=False)


def _interrupted(full, tmp_path):
    """``full`` as a kill right after its checkpoint at 512 leaves it."""
    run = tmp_path / "run"
    shutil.copytree(full, run)
    (run / "model.zip").unlink()
    meta = json.loads((run / "meta.json").read_text())
    meta.update(status="running", timesteps=512)
    (run / "meta.json").write_text(json.dumps(meta))
    return run


def _truncate(path):
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def _flip(path):
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x01
    path.write_bytes(bytes(data))


def _alter_a_number(path):
    # Still valid JSON, one number changed: only the recorded hash can tell.
    doc = json.loads(path.read_text())
    doc["state"]["metrics"] = {**doc["state"]["metrics"], "episodes": 10**6}
    path.write_text(json.dumps(doc))


@pytest.mark.parametrize(("suffix", "damage"), [
    (".zip", _flip), (".state.npz", _truncate), (".state.json", _alter_a_number)])
def test_a_damaged_checkpoint_is_skipped_for_the_one_before(full, tmp_path, suffix, damage):
    run = _interrupted(full, tmp_path)
    assert [s for s, _ in checkpoints(run)] == [256, 512]
    damage(run / "checkpoints" / f"step_000000512{suffix}")
    resume(run, progress=False)
    meta = json.loads((run / "meta.json").read_text())
    assert [r["checkpoint"] for r in meta["resumed_at"]] == ["step_000000256.zip"]
    assert meta["resumed_at"][0]["exact"] is True
    assert len(meta["discarded_checkpoints"]) == 1
    assert "step_000000512" in meta["discarded_checkpoints"][0]["why"]
    ours, theirs = _weights(run), _weights(full)
    for key in theirs:
        assert torch.equal(ours[key], theirs[key]), key
