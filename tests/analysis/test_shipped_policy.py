"""On-policy check of the timing rule on the shipped 9-month policy."""

from infantroll.analysis.pipeline import analyze_run
from infantroll.report.demo import install_shipped_run
from infantroll.rollouts.evaluate import evaluate


def test_synchronous_contralateral_arm_is_not_labelled_following(tmp_path):
    # The old analysis called CA "following" in most of these rolls because its fit
    # ended on the search box; now such fits are not determined.
    import pandas as pd

    run = install_shipped_run(tmp_path / "run")
    evaluate(run, 12)
    episodes = pd.read_parquet(analyze_run(run) / "episodes.parquet")
    rolls = episodes[episodes["included"]]
    sync = rolls[(rolls["t_vpeak_CA"] - rolls["t_torso"]).abs() <= 0.083]
    assert len(sync) >= 8
    assert (sync["timing_CA"] == "following").mean() <= 0.10
    assert (rolls["timing_source_CA"] == "velocity_peak").any()
