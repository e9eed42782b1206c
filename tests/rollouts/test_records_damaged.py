import pytest

from infantroll.rollouts.records import load_evaluation
from infantroll.runfolder import TRAJECTORIES_FILE


@pytest.mark.parametrize("payload", [b"\x00\x01 not an archive", b"PK\x03\x04 truncated"])
def test_a_damaged_trajectory_file_says_so(tmp_path, payload):
    (tmp_path / "episodes.parquet").write_bytes(b"x")
    (tmp_path / TRAJECTORIES_FILE).write_bytes(payload)
    with pytest.raises(ValueError) as err:
        load_evaluation(tmp_path)
    assert "is damaged or not an evaluation file" in str(err.value)
    assert "pickled" not in str(err.value)
