from pathlib import Path

import imageio.v2 as imageio
import pytest
from typer.testing import CliRunner

from infantroll.cli import app
from infantroll.render import render_run
from infantroll.render.run import default_out
from infantroll.train.config import make_config, save_config

from .conftest import SIZE, assert_shows_infant


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """A run folder with an untrained (random) PPO policy and 8-step episodes."""
    from stable_baselines3 import PPO

    from infantroll.env import RollEnv

    run = tmp_path_factory.mktemp("runs") / "tiny"
    run.mkdir()
    config = make_config(9, max_steps=8)
    save_config(run / "config.toml", config)
    env = RollEnv(**config.env.to_dict())
    PPO("MlpPolicy", env, n_steps=64, batch_size=64, device="cpu", seed=0).save(
        run / "model.zip")
    env.close()
    return run


def test_render_run_replays_into_the_default_folder(tiny_run):
    out = render_run(tiny_run, **SIZE)
    assert out == tiny_run / "render" / "body9_act9_ep0"
    with imageio.get_reader(out / "roll.mp4") as reader:
        frames = [frame for frame in reader]  # list() trips on len() == inf
    assert len(frames) == 3  # 9 samples (8 steps) at 100 Hz -> samples 0, 4, 8 at 25 fps
    assert_shows_infant(imageio.imread(out / "key_start.png"))
    assert (out / "strip.png").is_file()


def test_default_folder_names_the_embodiment_episode_and_camera():
    assert default_out(Path("r"), "body6_act9", 3, "side") == Path("r/render/body6_act9_ep3")
    assert default_out(Path("r"), "body6_act9", 3, "top") == Path(
        "r/render/body6_act9_ep3_top")


def test_bad_arguments_fail_fast(tmp_path, tiny_run):
    with pytest.raises(FileNotFoundError, match="not a folder"):
        render_run(tmp_path / "missing")
    with pytest.raises(FileNotFoundError, match="config.toml"):
        render_run(tmp_path)
    save_config(tmp_path / "config.toml", make_config(9))
    with pytest.raises(FileNotFoundError, match="model.zip"):
        render_run(tmp_path)
    with pytest.raises(ValueError, match="episode=-1"):
        render_run(tiny_run, episode=-1)
    with pytest.raises(ValueError, match="allowed: side"):
        render_run(tiny_run, camera="front")


def test_cli_render_and_body_png(tiny_run, tmp_path):
    runner = CliRunner()
    result = runner.invoke(app, ["render", str(tiny_run), "--episode", "1",
                                 "--camera", "top", "--out", str(tmp_path / "r")])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "r" / "roll.mp4").is_file()
    result = runner.invoke(app, ["body", "--body-age", "3", "--png", str(tmp_path / "b.png")])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "b.png").is_file()
    result = runner.invoke(app, ["render", str(tiny_run), "--camera", "front"])
    assert result.exit_code == 2 and "allowed: side" in result.output
