import json

import pytest

from infantroll.render.run import _check_evaluated


def test_an_episode_beyond_the_evaluated_ones_is_refused(tmp_path):
    folder = tmp_path / "eval" / "body9_act9"
    folder.mkdir(parents=True)
    (folder / "summary.json").write_text(json.dumps({"episodes": 40}))
    _check_evaluated(tmp_path, "body9_act9", 39)
    with pytest.raises(ValueError, match=r"episode=999 is beyond the 40 episodes evaluated "
                                         r"on body9_act9 \(0 to 39\)"):
        _check_evaluated(tmp_path, "body9_act9", 999)
    _check_evaluated(tmp_path, "body3_act3", 999)  # never evaluated there: a fresh replay
