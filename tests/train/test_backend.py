"""ppo.backend / ppo.warp_device: off by default, validated, saved, and refused where unbuilt."""

import pytest

from infantroll.train import load_config, make_config, save_config


def test_backend_fields_default_to_cpu_mujoco_and_round_trip(tmp_path):
    default = make_config(9).ppo
    assert (default.backend, default.warp_device) == ("mujoco", "cuda")
    cfg = make_config(9).with_overrides({"ppo.backend": "warp", "ppo.warp_device": "cuda:1"})
    save_config(tmp_path / "config.toml", cfg)
    loaded = load_config(tmp_path / "config.toml")
    assert loaded == cfg and loaded.ppo.backend == "warp"
    assert "warp_device" in (tmp_path / "config.toml").read_text()


@pytest.mark.parametrize("overrides, message", [
    ({"ppo.backend": "jax"}, r"ppo.backend='jax' is not allowed; expected one of \['mujoco', "
                             r"'warp'\]"),
    ({"ppo.warp_device": "gpu"}, r"ppo.warp_device='gpu' is not allowed; expected \"cuda\""),
    ({"ppo.warp_device": "cuda:x"}, r"ppo.warp_device='cuda:x' is not allowed"),
])
def test_bad_backend_values_name_the_value(overrides, message):
    with pytest.raises(ValueError, match=message):
        make_config(9).with_overrides(overrides)


def test_warp_without_cohort_training_fails_in_one_line(tmp_path):
    from infantroll.train.run import train

    cfg = make_config(9, steps=64).with_overrides({"ppo.backend": "warp"})
    with pytest.raises(ValueError, match=r"needs cohort training \(--cohort K\)") as err:
        train(cfg, tmp_path / "run", progress=False)
    assert "\n" not in str(err.value)
    assert not (tmp_path / "run").exists()


def test_missing_gpu_extra_fails_in_one_line_naming_the_install(monkeypatch):
    import importlib.util

    from infantroll.env import warp as warp_env

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "mujoco_warp" else real(name, *a))
    with pytest.raises(RuntimeError, match=r'not installed; run: pip install -e "\.\[gpu\]"') \
            as err:
        warp_env.WarpWorlds([], 1, device="cpu")
    assert "\n" not in str(err.value)


def _cli_train(tmp_path, *settings):
    from typer.testing import CliRunner

    from infantroll.cli import app

    args = ["train", "--cohort", "2", "--steps", "128", "--out", str(tmp_path / "c"),
            "--no-progress", "--set", "ppo.backend=warp"]
    for setting in settings:
        args += ["--set", setting]
    return CliRunner().invoke(app, args)


def _one_error_line(result) -> str:
    assert result.exit_code == 2, result.output
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), result.output
    return lines[0]


def test_cli_warp_without_the_gpu_extra_is_one_line_and_makes_no_folder(tmp_path, monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "mujoco_warp" else real(name, *a))
    line = _one_error_line(_cli_train(tmp_path, "ppo.warp_device=cpu"))
    assert 'needs MuJoCo Warp, which is not installed; run: pip install -e ".[gpu]"' in line
    assert not (tmp_path / "c").exists()


@pytest.mark.parametrize("cuda_build", [None, "12.4"])
def test_cli_warp_on_cuda_without_cuda_is_one_line_and_makes_no_folder(
        tmp_path, monkeypatch, cuda_build):
    """A CPU-only torch (``torch.version.cuda`` None), or a CUDA build on a machine without
    a GPU: refused before any run folder exists."""
    import torch

    from infantroll.env.warp import ready as warp_env

    monkeypatch.setattr(warp_env, "require_warp", lambda: None)  # as if the extra were there
    monkeypatch.setattr(warp_env, "check_versions", lambda: None)
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    monkeypatch.setattr(torch.version, "cuda", cuda_build)
    line = _one_error_line(_cli_train(tmp_path, "ppo.warp_device=cuda"))
    build = "a CPU-only torch" if cuda_build is None else "no CUDA device"
    assert f"ppo.warp_device='cuda': this machine has {build}" in line
    assert "use ppo.warp_device=cpu" in line
    assert not (tmp_path / "c").exists()


def test_cli_warp_with_a_mismatched_mujoco_warp_is_one_line_and_makes_no_folder(
        tmp_path, monkeypatch):
    from infantroll.env.warp import ready as warp_env

    monkeypatch.setattr(warp_env, "require_warp", lambda: None)
    monkeypatch.setattr(warp_env, "installed_versions", lambda: ("4.2.0", "4.1.0"))
    line = _one_error_line(_cli_train(tmp_path, "ppo.warp_device=cpu"))
    assert "MuJoCo Warp 4.1.0 does not fit MuJoCo 4.2.0" in line and "pip install" in line
    assert not (tmp_path / "c").exists()


def test_resuming_a_warp_cohort_checks_the_machine_before_taking_the_locks(
        tmp_path, monkeypatch):
    from infantroll.env.warp import ready as warp_env
    from infantroll.train.cohort import resume_cohort

    cfg = make_config(9, steps=64).with_overrides({"ppo.backend": "warp",
                                                   "ppo.warp_device": "cpu"})
    run = tmp_path / "seed0"
    run.mkdir()
    save_config(run / "config.toml", cfg)
    monkeypatch.setattr(warp_env, "installed_versions", lambda: ("4.2.0", "4.1.0"))
    monkeypatch.setattr(warp_env, "require_warp", lambda: None)
    with pytest.raises(ValueError, match="does not fit MuJoCo 4.2.0"):
        resume_cohort([run], progress=False)
    assert sorted(p.name for p in run.iterdir()) == ["config.toml"]
