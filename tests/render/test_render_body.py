import numpy as np
import pytest
from PIL import Image

from infantroll.render import render_body_png

from .conftest import SKIN, SUIT, assert_shows_infant, colour_share

W, H = 160, 120


def test_one_age(tmp_path):
    path = render_body_png(tmp_path / "sub" / "body.png", 9, width=W, height=H)
    image = Image.open(path).convert("RGB")
    assert image.width == W and image.height > H  # caption band below
    assert_shows_infant(np.asarray(image)[:H])


def test_a_row_of_ages_shares_one_camera_distance(tmp_path):
    path = render_body_png(tmp_path / "row.png", 9, ages=(1, 9), width=W, height=H)
    image = np.asarray(Image.open(path).convert("RGB"))
    young, old = image[:H, :W], image[:H, -W:]
    assert image.shape[1] > 2 * W
    assert_shows_infant(young)
    assert_shows_infant(old)
    # The same distance for both panels makes the 9-month-old visibly bigger.
    body = [colour_share(p, SKIN) + colour_share(p, SUIT) for p in (young, old)]
    assert body[1] > 1.2 * body[0]


def test_bad_age_is_a_value_error(tmp_path):
    with pytest.raises(ValueError, match="body_age"):
        render_body_png(tmp_path / "x.png", 40, width=W, height=H)
    with pytest.raises(ValueError, match="ages"):
        render_body_png(tmp_path / "x.png", 9, ages=())
