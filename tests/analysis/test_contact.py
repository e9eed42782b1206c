import numpy as np
import pytest

from infantroll.analysis.contact import weight_bearing, weight_bearing_table


def test_shares_follow_a_known_weight_shift():
    # 0.2 s on the back (segment a), then 0.2 s on the side (b and c equally), 100 Hz.
    touch = np.zeros((40, 3))
    touch[:20, 0] = 60.0
    touch[20:, 1:] = 30.0
    frame = weight_bearing(touch, 0.01, ["a", "b", "c"], window_s=0.1)
    assert frame["t_s"].unique().tolist() == pytest.approx([0.0, 0.1, 0.2, 0.3])
    first = frame[frame["t_s"] == 0.0].set_index("segment")
    last = frame[np.isclose(frame["t_s"], 0.3)].set_index("segment")
    assert first.loc["a", "share"] == 1.0 and first.loc["a", "force_n"] == 60.0
    assert last.loc["b", "share"] == last.loc["c", "share"] == 0.5


def test_padding_is_dropped_and_airborne_windows_have_no_share():
    touch = np.full((2, 30, 2), np.nan)
    touch[0, :10] = 0.0
    touch[1, :25] = [[1.0, 3.0]] * 25
    table = weight_bearing_table(touch, 0.01, ["x", "y"], window_s=0.1)
    assert table[table["episode"] == 0]["share"].isna().all()
    one = table[table["episode"] == 1]
    assert len(one) == 6  # 3 windows (10 + 10 + 5 samples) x 2 segments
    assert one[one["segment"] == "y"]["share"].tolist() == pytest.approx([0.75] * 3)


def test_bad_shape_is_an_error():
    with pytest.raises(ValueError, match="touch has shape"):
        weight_bearing(np.zeros((5, 2)), 0.01, ["a", "b", "c"])
