import json

from infantroll.report.demo import install_shipped_run, run_demo
from infantroll.train import load_config


def test_shipped_policy_is_a_complete_run_folder(tmp_path):
    run = install_shipped_run(tmp_path / "policy")
    config = load_config(run / "config.toml")
    assert (config.env.body_age, config.env.resolved_actuation_age) == (9, 9)
    assert config.preset == "paper" and config.total_timesteps == 1_000_000
    meta = json.loads((run / "meta.json").read_text())
    assert meta["status"] == "finished"


def test_shipped_policy_still_rolls(tmp_path):
    """Guards against silent drift of the body or the env: >= 8 of 10 demo episodes roll."""
    result = run_demo(tmp_path / "demo", episodes=10, video=False)
    assert result.summary["successes"] >= 8, result.summary
    assert (tmp_path / "demo" / "report.md").is_file()
    assert (tmp_path / "demo" / "rho.png").stat().st_size > 1000
