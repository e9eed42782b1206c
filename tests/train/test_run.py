import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from infantroll.rollouts.evaluate import evaluate
from infantroll.rollouts.records import load_evaluation, load_summary
from infantroll.train import RunError, load_config, make_config, resume, run_status, train
from infantroll.train.provenance import checkpoints

TINY = {"ppo.n_steps": 256, "ppo.batch_size": 64, "env.max_steps": 100}


def _tiny(steps=1024, every=512, **kw):
    return make_config(9, steps=steps, checkpoint_every=every, **kw).with_overrides(TINY)


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    return train(_tiny(), tmp_path_factory.mktemp("runs") / "tiny", progress=False)


def test_a_tiny_run_writes_every_file(finished_run):
    for name in ("config.toml", "meta.json", "body.xml", "progress.csv", "model.zip"):
        assert (finished_run / name).is_file(), name
    assert list((finished_run / "tb").rglob("events.out.tfevents*"))
    assert [s for s, _ in checkpoints(finished_run)] == [512]
    meta = json.loads((finished_run / "meta.json").read_text())
    assert meta["status"] == "finished" and meta["timesteps"] == 1024 and meta["seed"] == 0
    assert {"mujoco", "stable-baselines3", "torch"} <= set(meta["versions"])
    progress = pd.read_csv(finished_run / "progress.csv")
    assert progress["timesteps"].tolist() == [256, 512, 768, 1024]
    assert {"fps", "recent_success", "recent_rho_max", "recent_reward_effort"} <= set(progress)
    assert load_config(finished_run / "config.toml").total_timesteps == 1024
    assert run_status(finished_run).finished


def test_evaluation_is_reproducible_and_complete(finished_run):
    first = load_evaluation(evaluate(finished_run, episodes=2))
    again = load_evaluation(evaluate(finished_run, episodes=2))
    np.testing.assert_array_equal(first.rho, again.rho)
    np.testing.assert_array_equal(first.sites, again.sites)
    pd.testing.assert_frame_equal(first.episodes, again.episodes)
    assert first.episodes["seed"].tolist() == [1000, 1001]
    assert first.ctrl.shape[2] == 46 and first.sites.shape[2:] == (5, 3)
    summary = load_summary(finished_run / "eval" / "body9_act9")
    assert summary["episodes"] == 2 and "model_successful" in summary


def test_evaluation_on_another_embodiment(finished_run):
    out = evaluate(finished_run, episodes=1, body_age=3, actuation_age=1)
    assert out.name == "body3_act1"
    summary = load_summary(out)
    assert (summary["body_age"], summary["actuation_age"]) == (3, 1)
    assert summary["trained_body_age"] == 9


def test_refuses_to_overwrite_a_finished_run(finished_run):
    with pytest.raises(RunError, match="finished"):
        train(_tiny(), finished_run, progress=False)
    with pytest.raises(RunError, match="finished"):
        resume(finished_run, progress=False)


def test_missing_run_folder_is_a_clear_error(tmp_path):
    with pytest.raises(RunError, match="not a run folder"):
        resume(tmp_path / "nope", progress=False)
    with pytest.raises(FileNotFoundError, match="not a run folder"):
        evaluate(tmp_path / "nope")


def test_corrupt_checkpoints_are_a_clear_error(tmp_path):
    run = train(_tiny(steps=512, every=256), tmp_path / "c", progress=False)
    (run / "model.zip").unlink()
    meta = json.loads((run / "meta.json").read_text())
    meta["status"] = "running"
    (run / "meta.json").write_text(json.dumps(meta))
    for _, path in checkpoints(run):
        path.write_bytes(b"not a zip")
    with pytest.raises(RunError, match="corrupt"):
        resume(run, progress=False)


@pytest.mark.slow
def test_resume_after_kill_9_reaches_the_configured_total(tmp_path):
    run = tmp_path / "killed"
    cmd = [sys.executable, "-m", "infantroll", "train", "--steps", "2048",
           "--checkpoint-every", "256", "--out", str(run), "--no-progress"]
    cmd += [arg for key, value in TINY.items() for arg in ("--set", f"{key}={value}")]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    deadline = time.time() + 240
    while time.time() < deadline and not checkpoints(run):
        if proc.poll() is not None:
            pytest.fail(f"training exited early: {proc.stderr.read().decode()[-2000:]}")
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert checkpoints(run) and not (run / "model.zip").exists()
    resume(run, progress=False)
    status = run_status(run)
    assert status.finished and status.timesteps == 2048
    from stable_baselines3 import PPO

    assert PPO.load(run / "model.zip").num_timesteps == 2048
    meta = json.loads((run / "meta.json").read_text())
    assert meta["resumed_at"]
    progress = pd.read_csv(run / "progress.csv")
    assert progress["timesteps"].is_monotonic_increasing
    assert progress["timesteps"].iloc[-1] == 2048


def test_cli_errors_are_one_line_without_traceback(tmp_path):
    result = subprocess.run([sys.executable, "-m", "infantroll", "train", "--steps", "0",
                             "--out", str(tmp_path / "x")], capture_output=True, text=True)
    assert result.returncode != 0
    assert result.stderr.strip().splitlines() == [
        "error: total_timesteps=0 is not allowed; expected an integer > 0"]
    result = subprocess.run([sys.executable, "-m", "infantroll", "evaluate",
                             str(tmp_path / "missing")], capture_output=True, text=True)
    assert result.returncode != 0 and "Traceback" not in result.stderr
    assert "not a run folder" in result.stderr


def test_the_env_is_closed_when_training_raises(tmp_path, monkeypatch):
    import infantroll.train.run as run
    from infantroll.train.callbacks import EpisodeMetricsCallback

    closed = []
    make = run.make_vec_env

    def spying_env(config):
        env = make(config)
        close = env.close
        env.close = lambda: (closed.append(True), close())
        return env

    def broken(self):
        raise RuntimeError("callback broke")

    monkeypatch.setattr(run, "make_vec_env", spying_env)
    monkeypatch.setattr(EpisodeMetricsCallback, "_on_step", broken)
    with pytest.raises(RuntimeError, match="callback broke"):
        train(_tiny(steps=256, every=256), tmp_path / "r", progress=False)
    assert closed == [True]
    assert json.loads((tmp_path / "r" / "meta.json").read_text())["status"] == "running"
