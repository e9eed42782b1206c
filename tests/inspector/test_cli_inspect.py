from typer.testing import CliRunner

from infantroll.cli import app


def _run(args):
    result = CliRunner().invoke(app, args)
    return result.exit_code, result.output.strip().splitlines()


def test_inspect_writes_the_file_of_the_labelled_episodes(shipped_run, tmp_path, recording):
    out = tmp_path / "other.html"
    code, lines = _run(["inspect", str(shipped_run), "--label", "other", "--out", str(out)])
    assert recording.select(labels=["other"]) == [0]  # the shipped policy's episode 0
    assert code == 0 and lines[-1].replace("\n", "") == f"wrote {out}"
    assert out.stat().st_size > 600_000


def test_bad_inspect_input_is_one_line(shipped_run, tmp_path):
    code, lines = _run(["inspect", str(shipped_run), "--label", "TS", "--out", "x.html"])
    assert code == 2 and lines == ["error: no episode of body9_act9 carries TS; labels come "
                                   "from analysis/episodes.parquet"]
    code, lines = _run(["inspect", str(shipped_run), "--label", "sideways"])
    assert code == 2 and len(lines) == 1 and lines[0].startswith("error: --label 'sideways'")
    code, lines = _run(["inspect", str(shipped_run), "--episode", "7", "--out", "x.html"])
    assert code == 2 and lines == ["error: --episode 7 is not an episode of body9_act9 (0 to 1)"]
    code, lines = _run(["inspect", str(tmp_path), "--out", "x.html"])
    assert code == 2 and len(lines) == 1 and "infantroll evaluate" in lines[0]
    assert not (tmp_path / "x.html").exists()


def test_a_damaged_recording_is_one_line(shipped_run, tmp_path):
    import shutil

    run = tmp_path / "run"
    shutil.copytree(shipped_run, run)
    (run / "eval" / "body9_act9" / "trajectories.npz").write_bytes(b"not an archive")
    code, lines = _run(["inspect", str(run), "--out", str(tmp_path / "x.html")])
    assert code == 2 and len(lines) == 1 and "is damaged" in lines[0]
