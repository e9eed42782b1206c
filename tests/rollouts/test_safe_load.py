"""Policies are loaded from config.toml plus weights only: same actions, no unpickling."""

import base64
import json
import pickle
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch

from infantroll.env import RollEnv
from infantroll.report.demo import install_shipped_run
from infantroll.rollouts.episode import load_policy, run_episode
from infantroll.train.config import load_config
from infantroll.train.policy import load_policy_weights


class _Touch:
    """Unpickling this creates a file: a stand-in for arbitrary code in a model file."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return (Path.touch, (Path(self.path),))


@pytest.fixture(scope="module")
def shipped(tmp_path_factory):
    return install_shipped_run(tmp_path_factory.mktemp("shipped") / "run")


def test_the_shipped_policy_acts_exactly_as_sb3_loads_it(shipped):
    from stable_baselines3 import PPO

    sb3 = PPO.load(shipped / "model.zip", device="cpu")
    safe = load_policy(shipped)

    def sb3_policy(obs):
        return sb3.predict(obs, deterministic=True)[0]

    env = RollEnv(**load_config(shipped / "config.toml").env.to_dict())
    try:
        ours, theirs = run_episode(env, safe, 1000), run_episode(env, sb3_policy, 1000)
    finally:
        env.close()
    assert ours.length == theirs.length and ours.success == theirs.success
    np.testing.assert_array_equal(ours.ctrl, theirs.ctrl)
    np.testing.assert_array_equal(ours.rho, theirs.rho)
    for key, value in sb3.policy.state_dict().items():
        assert torch.equal(value, load_policy_weights(load_config(shipped / "config.toml"),
                                                      shipped / "model.zip")
                           .state_dict()[key])


def _rewrite(model: Path, replace: dict[str, bytes]) -> None:
    with zipfile.ZipFile(model) as archive:
        entries = {name: archive.read(name) for name in archive.namelist()}
    entries.update(replace)
    with zipfile.ZipFile(model, "w") as archive:
        for name, blob in entries.items():
            archive.writestr(name, blob)


def test_code_in_a_model_file_is_never_run(shipped, tmp_path):
    run = tmp_path / "foreign"
    shutil.copytree(shipped, run)
    marker = tmp_path / "pwned"
    data = json.loads(zipfile.ZipFile(run / "model.zip").read("data"))
    data["policy_class"][":serialized:"] = base64.b64encode(pickle.dumps(_Touch(marker))).decode()
    _rewrite(run / "model.zip", {"data": json.dumps(data).encode()})
    load_policy(run)  # reads only policy.pth
    assert not marker.exists()

    buffer = __import__("io").BytesIO()
    torch.save({"evil": _Touch(marker)}, buffer)
    _rewrite(run / "model.zip", {"policy.pth": buffer.getvalue()})
    with pytest.raises(ValueError, match="not a readable PPO model"):
        load_policy(run)
    assert not marker.exists()


def test_weights_of_another_network_are_refused(shipped, tmp_path):
    run = tmp_path / "other"
    shutil.copytree(shipped, run)
    text = (run / "config.toml").read_text().replace("    64,\n    64,\n", "    32,\n")
    (run / "config.toml").write_text(text)
    with pytest.raises(ValueError, match="does not hold the network config.toml describes"):
        load_policy(run)


def test_loading_a_policy_does_not_import_the_training_loop():
    import subprocess
    import sys

    code = ("import sys, infantroll.rollouts.evaluate, infantroll.rollouts.episode; "
            "print('infantroll.train.run' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"
