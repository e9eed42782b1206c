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
