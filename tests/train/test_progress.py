"""progress.csv bookkeeping: the training's wall time over resumed sessions."""

import pandas as pd

from infantroll.train.progress import training_wall_s


def test_training_wall_sums_every_sessions_last_row():
    # wall_s restarts with each session: 30 s, then a resume (from a checkpoint) 20 s more,
    # then another 5 s.
    progress = pd.DataFrame({"timesteps": [1, 2, 3, 4, 5, 6],
                             "wall_s": [10.0, 30.0, 8.0, 20.0, 1.0, 5.0]})
    assert training_wall_s(progress) == 55.0
    assert training_wall_s(progress.iloc[:2]) == 30.0  # one session: its last row


def test_training_wall_is_none_without_wall_times():
    assert training_wall_s(pd.DataFrame({"timesteps": [1]})) is None
    assert training_wall_s(pd.DataFrame({"wall_s": [float("nan")]})) is None
