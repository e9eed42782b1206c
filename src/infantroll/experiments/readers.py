"""Typed readers of the values in an experiment spec, each failing in one line.

Every reader takes the raw (parsed TOML) value and the key it came from, and returns
the value in its Python type or raises a ValueError that names the key, the value and
what is allowed. :mod:`infantroll.experiments.spec` reads a whole spec with them.
"""

from __future__ import annotations

import math
import re
from typing import Any

from infantroll.body.growth import check_age
from infantroll.train.config import TrainConfig
from infantroll.typed import check_value

_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


def read_int(value: Any, key: str, *, minimum: int = 0) -> int:
    """An integer >= ``minimum`` (a bool is refused)."""
    # bool is an int subclass in Python; `episodes = true` is a mistake, not 1.
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ValueError(f"{key}={value!r} is not allowed; expected an integer >= {minimum}")
    return int(value)


def read_float(value: Any, key: str, *, positive: bool = False) -> float:
    """A finite number >= 0 (> 0 if ``positive``), as a float."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{key}={value!r} is not allowed; expected a number")
    out = float(value)
    if not math.isfinite(out) or out < 0 or (positive and out == 0):
        raise ValueError(f"{key}={value!r} is not allowed; expected a finite number "
                         f"{'> 0' if positive else '>= 0'}")
    return out


def read_str(value: Any, key: str) -> str:
    """A string."""
    if not isinstance(value, str):
        raise ValueError(f"{key}={value!r} is not allowed; expected a string")
    return value


def read_seeds(value: Any, key: str, limit: int) -> tuple[int, ...]:
    """Seeds given as a list of distinct integers, or as a count ``n`` (0..n-1).

    A count above ``limit`` (the spec's ``max_runs``) is refused before it is expanded.
    """
    if isinstance(value, int) and not isinstance(value, bool):
        count = read_int(value, key, minimum=1)
        if count > limit:  # before range(): a count of 10**12 must not be expanded
            raise ValueError(too_many(f"{key}={count}", count, limit))
        return tuple(range(count))
    if not isinstance(value, list | tuple) or not value:
        raise ValueError(f"{key}={value!r} is not allowed; expected a non-empty list of "
                         "seeds or a count")
    seeds = tuple(read_int(v, f"{key}[{i}]") for i, v in enumerate(value))
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"{key}={list(seeds)} lists a seed twice")
    return seeds


def too_many(what: str, runs: int, limit: int) -> str:
    """The message refusing ``what`` for planning more than ``limit`` training runs."""
    return (f"{what} plans {runs} training runs, more than max_runs={limit}; set "
            f"max_runs = {runs} at the top of the spec if the study is meant to be that "
            "large")


def read_floats(value: Any, key: str, *, positive: bool = False) -> tuple[float, ...]:
    """A list of numbers, each read by :func:`read_float`."""
    if not isinstance(value, list | tuple):
        raise ValueError(f"{key}={value!r} is not allowed; expected a list of numbers")
    return tuple(read_float(v, f"{key}[{i}]", positive=positive) for i, v in enumerate(value))


def read_table(value: Any, key: str) -> dict[str, Any]:
    """A TOML table (a dict)."""
    if not isinstance(value, dict):
        raise ValueError(f"{key} must be a table, got {value!r}")
    return value


def check_name(name: str, key: str) -> str:
    """A name that is safe as a folder name (letters, digits, ``_``, ``.``, ``-``)."""
    if not _NAME_RE.match(name):
        raise ValueError(f"{key}={name!r} is not allowed; use letters, digits, '_', '.', "
                         "'-' (it names a folder)")
    return name


def read_preset(name: Any, key: str) -> str:
    """The name of a PPO preset (:data:`infantroll.train.PPO_PRESETS`)."""
    return check_value(TrainConfig, "preset", name, key)


def read_age(value: Any, key: str) -> float:
    """An age in months, within the range the body can be grown at."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{key}={value!r} is not a number of months")
    return check_age(value, key)
