import json
import math

import imageio.v2 as imageio
import numpy as np
import pytest
from PIL import Image

from infantroll.env import RollEnv
from infantroll.render import render_episode
from infantroll.runfolder import RENDER_META_FILE, STRIP_FILE, VIDEO_FILE

from .conftest import SIZE, assert_shows_infant, zero_policy

KEY_FILES = ("key_start.png", "key_rho025.png", "key_side_lying.png", "key_rolled.png")


def _read_video(path):
    with imageio.get_reader(path) as reader:
        return [frame for frame in reader], reader.get_meta_data()


def test_video_reads_back_with_one_frame_per_4_samples(still_render):
    frames, meta = _read_video(still_render.video)
    # 40 steps -> 41 samples at 100 Hz; 25 fps shows samples 0, 4, ..., 40.
    assert still_render.trace.length == 40
    assert len(frames) == still_render.frames == 11
    assert frames[0].shape == (SIZE["height"], SIZE["width"], 3)
    assert meta["fps"] == pytest.approx(25)
    assert_shows_infant(frames[-1])


def test_start_frame_shows_the_infant_and_missing_keys_are_skipped(still_render):
    folder = still_render.folder
    assert_shows_infant(Image.open(folder / "key_start.png").convert("RGB"))
    for name in KEY_FILES[1:]:
        assert not (folder / name).exists(), name
    assert still_render.key_samples == {"start": 0, "rho025": None, "side_lying": None,
                                        "rolled": None}
    strip = Image.open(folder / STRIP_FILE)
    assert strip.width > 4 * SIZE["width"] and strip.height > SIZE["height"]


def test_a_roll_reaches_every_key_frame_at_its_first_sample(forced_render):
    result = forced_render
    rho = result.trace.rho
    assert result.trace.success
    for name, threshold in (("rho025", 0.25), ("side_lying", 0.5), ("rolled", 0.95)):
        i = result.key_samples[name]
        assert rho[i] >= threshold and np.all(rho[:i] < threshold), name
    for name in KEY_FILES:
        assert_shows_infant(Image.open(result.folder / name).convert("RGB"))
    frames, _ = _read_video(result.video)
    assert len(frames) == math.ceil((result.trace.length + 1) / 4)


def test_meta_records_what_was_rendered(forced_render):
    meta = json.loads((forced_render.folder / RENDER_META_FILE).read_text())
    assert meta["camera"] == "top" and meta["seed"] == 1000 and meta["frames"] > 0
    assert meta["key_frames"]["side_lying"]["file"] == "key_side_lying.png"
    assert meta["key_frames"]["side_lying"]["time_s"] == pytest.approx(
        forced_render.key_samples["side_lying"] * 0.01)
    assert (forced_render.folder / VIDEO_FILE).stat().st_size > 0


@pytest.fixture(scope="module")
def env():
    env = RollEnv(max_steps=4)
    yield env
    env.close()


def test_unknown_camera_names_the_scene_cameras(env, tmp_path):
    with pytest.raises(ValueError, match=r"camera='front'.*side \| top \| corner \| closeup"):
        render_episode(env, zero_policy, 1000, tmp_path, camera="front")
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("kwargs, match", [
    ({"fps": 0}, "fps=0"), ({"fps": 200}, "fps=200"),
    ({"width": 161}, "width=161"), ({"height": 2000}, "height=2000"),
])
def test_bad_settings_fail_before_the_episode(env, tmp_path, kwargs, match):
    with pytest.raises(ValueError, match=match):
        render_episode(env, zero_policy, 1000, tmp_path, **kwargs)


def test_a_milestone_task_has_only_its_start_as_a_key_frame():
    from infantroll.env.config import RollConfig
    from infantroll.render.episode import key_frames

    assert [k.name for k in key_frames(RollConfig(task="sit", start="seated"))] == ["start"]
    assert [k.name for k in key_frames(RollConfig())] == ["start", "rho025", "side_lying",
                                                          "rolled"]
