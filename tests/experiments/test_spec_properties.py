"""Property-based tests of the spec and run-settings parsers (hypothesis).

Valid inputs round-trip; each kind of invalid input raises the documented ValueError
(SettingError for a setting) with a one-line message. Derandomized, so CI sees the
same examples on every run.
"""

import math

import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from infantroll.experiments.spec import read_spec_file, spec_from_dict
from infantroll.train.config import TrainConfig

PROPERTY = settings(max_examples=40, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])

NAMES = st.from_regex(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,12}", fullmatch=True)
AGES = st.sampled_from([0.5, 1.0, 2.0, 3.0, 4.5, 6.0, 9.0, 12.0, 24.0])
SEEDS = st.one_of(st.integers(1, 6),
                  st.lists(st.integers(0, 2**31), min_size=1, max_size=5, unique=True))


@st.composite
def valid_specs(draw):
    """A spec dict that :func:`spec_from_dict` accepts."""
    ages = draw(st.lists(AGES, min_size=1, max_size=3, unique=True))
    conditions = []
    for age in ages:
        condition = {"body_age": age}
        if draw(st.booleans()):
            condition["alpha"] = draw(st.floats(0, 1, allow_nan=False))
        conditions.append(condition)
    timesteps = draw(st.integers(64, 10**7))
    return {"name": draw(NAMES), "seeds": draw(SEEDS), "timesteps": timesteps,
            "preset": draw(st.sampled_from(["paper", "fast"])), "conditions": conditions,
            "evaluation": {"episodes": draw(st.integers(1, 200))}}


#: One way each to break a valid spec: (what, how to change the dict).
BREAKS = {
    "unknown key": lambda d, v: {**d, "colour": v},
    "timesteps not an integer": lambda d, v: {**d, "timesteps": v},
    "seed negative": lambda d, v: {**d, "seeds": [-1 - abs(int(v)) if isinstance(v, int)
                                                  else -1]},
    "seed repeated": lambda d, v: {**d, "seeds": [3, 3]},
    "no conditions": lambda d, v: {**d, "conditions": []},
    "body_age not a valid age": lambda d, v: {**d, "conditions": [{"body_age": v}]},
    "alpha not finite": lambda d, v: {**d, "conditions": [{"body_age": 9, "alpha": v}]},
}
JUNK = st.one_of(st.sampled_from([math.nan, math.inf, -math.inf, -1.0, 1e9, True, "x"]),
                 st.text(max_size=5), st.lists(st.integers(), max_size=2))


def _one_line_error(values):
    try:
        spec_from_dict(values)
    except ValueError as err:
        message = str(err)
        assert message and "\n" not in message, message
        return message
    raise AssertionError(f"accepted {values!r}")


@PROPERTY
@given(valid_specs())
def test_a_valid_spec_round_trips_through_its_dict_and_toml(tmp_path_factory, values):
    spec = spec_from_dict(values)
    assert spec_from_dict(spec.to_dict()) == spec
    path = tmp_path_factory.mktemp("spec") / "experiment.toml"
    path.write_text(spec.to_toml())
    assert read_spec_file(path) == spec
    assert spec.n_runs == len(spec.seeds) * len(values["conditions"])


@PROPERTY
@given(valid_specs(), st.sampled_from(sorted(BREAKS)), JUNK)
def test_a_broken_spec_is_a_one_line_value_error(values, kind, junk):
    broken = BREAKS[kind](values, junk)
    if kind == "body_age not a valid age" and isinstance(junk, float) \
            and 0.5 <= junk <= 24:
        return  # an age in the supported range is no break
    if kind == "alpha not finite" and isinstance(junk, float) and 0 <= junk <= 1e9 \
            and math.isfinite(junk):
        broken["conditions"][0]["alpha"] = math.nan
    if kind == "timesteps not an integer" and isinstance(junk, list) and not junk:
        broken["timesteps"] = "x"
    _one_line_error(broken)


#: Run settings with the values allowed (strategy) and values that are not.
SETTINGS = {
    "env.alpha": (st.floats(0, 10, allow_nan=False), [-0.1, math.nan, math.inf, "a"]),
    "env.body_age": (st.floats(0.5, 24, allow_nan=False), [0.1, 40.0, math.nan, True]),
    "ppo.learning_rate": (st.floats(1e-6, 1e-2), [0.0, -1e-4, math.inf]),
    "ppo.gamma": (st.floats(0, 1, allow_nan=False), [1.5, -0.1, math.nan]),
    "ppo.n_epochs": (st.integers(1, 50), [0, -3, 2.5, "ten"]),
    "seed": (st.integers(0, 2**31), [-1, 1.5, math.nan]),
}


@st.composite
def valid_overrides(draw):
    """A dict of dotted run settings, each with an allowed value."""
    keys = draw(st.lists(st.sampled_from(sorted(SETTINGS)), min_size=1, unique=True))
    return {k: draw(SETTINGS[k][0]) for k in keys}


@PROPERTY
@given(valid_overrides())
def test_valid_settings_round_trip_through_config_toml(tmp_path_factory, overrides):
    from infantroll.train.config import load_config, save_config

    config = TrainConfig().with_overrides(overrides)
    # The saved form resolves an actuation age that follows the body age (None) to that
    # age, so the identity is the dict: equal once read back, and a fixed point after.
    again = TrainConfig.from_dict(config.to_dict())
    assert again.to_dict() == config.to_dict() and not config.differences(again)
    assert TrainConfig.from_dict(again.to_dict()) == again
    path = tmp_path_factory.mktemp("cfg") / "config.toml"
    save_config(path, config)
    assert load_config(path) == again
    assert tomli_w.dumps(config.to_dict()) == path.read_text()


@PROPERTY
@given(valid_overrides(), st.sampled_from(sorted(SETTINGS)), st.data())
def test_a_bad_setting_is_a_one_line_error_naming_it(overrides, key, data):
    bad = data.draw(st.sampled_from(SETTINGS[key][1]))
    try:
        TrainConfig().with_overrides({**overrides, key: bad})
    except ValueError as err:
        message = str(err)
        assert "\n" not in message and key in message, message
    else:
        raise AssertionError(f"{key}={bad!r} accepted")
