import math

import numpy as np
import pytest
from PIL import Image

from infantroll.env import RollConfig
from infantroll.render.episode import first_sample, key_frames, roll_angle_deg
from infantroll.render.images import compose_row, write_png
from infantroll.render.video import frame_indices, write_mp4


@pytest.mark.parametrize("n, fps, expected", [
    (41, 25, list(range(0, 41, 4))),
    (40, 25, list(range(0, 40, 4))),
    (1, 25, [0]),
    (5, 100, [0, 1, 2, 3, 4]),
    (11, 30, [0, 3, 7, 10]),
])
def test_frame_indices_play_in_real_time(n, fps, expected):
    assert frame_indices(n, 100.0, fps).tolist() == expected


def test_frame_rate_above_the_control_rate_is_refused():
    with pytest.raises(ValueError, match="fps=101"):
        frame_indices(10, 100.0, 101)


def test_key_frames_follow_the_task_thresholds():
    keys = key_frames(RollConfig(side_lying_rho=0.4, success_rho=0.9))
    assert [k.name for k in keys] == ["start", "rho025", "side_lying", "rolled"]
    assert [k.threshold for k in keys][1:] == [0.25, 0.4, 0.9]
    assert keys[1].file == "key_rho025.png" and "60°" in keys[1].title
    assert roll_angle_deg(0.5) == pytest.approx(90.0)


def test_first_sample_is_the_first_crossing_or_none():
    rho = np.array([0.0, 0.3, 0.2, 0.6, 0.97])
    assert first_sample(rho, -math.inf) == 0
    assert first_sample(rho, 0.25) == 1
    assert first_sample(rho, 0.5) == 3
    assert first_sample(rho, 0.99) is None


def test_row_draws_missing_panels_and_captions(tmp_path):
    panel = np.full((40, 60, 3), 200, dtype=np.uint8)
    row = compose_row([panel, None], ["start", "rolled"], missing_note="not reached")
    assert row.size[0] > 120 and row.size[1] > 40
    path = write_png(tmp_path / "row.png", row)
    missing = np.asarray(Image.open(path))[:40, 70:]
    assert missing.min() < 100  # the note is drawn on the grey stand-in


def test_mp4_is_written_atomically_and_counts_frames(tmp_path):
    frames = (np.full((32, 48, 3), v, dtype=np.uint8) for v in (0, 128, 255))
    assert write_mp4(tmp_path / "a.mp4", frames, 25) == 3
    assert [p.name for p in tmp_path.iterdir()] == ["a.mp4"]
    with pytest.raises(ValueError, match="no frames"):
        write_mp4(tmp_path / "b.mp4", iter(()), 25)
    assert [p.name for p in tmp_path.iterdir()] == ["a.mp4"]
