"""Anthropometric growth functions: infant measurements as smooth functions of age.

Each measurement m (cm) is fitted as ``m(age) = a * ln(age + b) + c`` (age in months,
b >= 0.1) to the Snyder et al. (1977) group means, the method of the MIMo growth work
(Lopez et al., "MIMo grows").

The fitted parameters are shipped in ``data/growth_functions.csv`` because fitting costs
about a second and every training process builds bodies; ``python -m
infantroll.body.growth`` refits them from the measurements and rewrites that file, and
a test checks that the shipped parameters equal a fresh fit.
"""

from __future__ import annotations

import csv
import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from types import MappingProxyType

import numpy as np

#: Ages (months) at which the seven infant groups and the child row are placed.
FIT_AGES = np.array([1.0, 3.0, 7.0, 10.0, 13.5, 17.5, 21.5, 33.0])
#: Body ages the growth functions are trusted for (the data span 2 weeks to 33 months).
MIN_AGE_MONTHS = 0.5
MAX_AGE_MONTHS = 24.0
_DATA_FILE = "snyder1977_infant_means.csv"
_FIT_FILE = "growth_functions.csv"
_GROUP_COLUMNS = ("m0_2", "m3_5", "m6_8", "m9_11", "m12_15", "m16_19", "m20_23", "child_33")


@dataclass(frozen=True)
class GrowthFunction:
    """One fitted measurement: ``a * ln(age + b) + c`` in cm."""

    name: str
    a: float
    b: float
    c: float
    reference_cm: float | None

    def __call__(self, age_months: float) -> float:
        """Measurement in cm at ``age_months``."""
        return self.a * math.log(age_months + self.b) + self.c


def _logarithmic(age: np.ndarray, a: float, b: float, c: float) -> np.ndarray:
    return a * np.log(age + b) + c


def _read_csv(name: str) -> list[dict[str, str]]:
    text = resources.files("infantroll.body").joinpath("data", name).read_text()
    lines = [line for line in text.splitlines() if line and not line.startswith("#")]
    return list(csv.DictReader(lines))


def _fit(row: dict[str, str]) -> GrowthFunction:
    from scipy.optimize import OptimizeWarning, curve_fit  # only needed when refitting

    means = np.array([float(row[column]) for column in _GROUP_COLUMNS])
    with warnings.catch_warnings():
        # Near-linear series (e.g. rump-knee length) drive b large; that is expected.
        warnings.simplefilter("ignore", OptimizeWarning)
        (a, b, c), _ = curve_fit(
            _logarithmic,
            FIT_AGES,
            means,
            p0=(1.0, 1.0, means[0]),
            bounds=([-np.inf, 0.1, -np.inf], [np.inf, np.inf, np.inf]),
            maxfev=10000,
        )
    ref = row["reference_cm"].strip()
    return GrowthFunction(row["measurement"], float(a), float(b), float(c),
                          float(ref) if ref else None)


def fit_growth_functions() -> dict[str, GrowthFunction]:
    """Fit every measurement afresh from the Snyder et al. (1977) group means."""
    return {row["measurement"]: _fit(row) for row in _read_csv(_DATA_FILE)}


@lru_cache(maxsize=1)
def growth_functions() -> Mapping[str, GrowthFunction]:
    """The shipped fitted growth functions by measurement name (read once, cached)."""
    functions = {}
    for row in _read_csv(_FIT_FILE):
        ref = row["reference_cm"].strip()
        functions[row["measurement"]] = GrowthFunction(
            row["measurement"], float(row["a"]), float(row["b"]), float(row["c"]),
            float(ref) if ref else None)
    return MappingProxyType(functions)


def _write_fit_file() -> Path:
    path = Path(__file__).with_name("data") / _FIT_FILE
    lines = ["# Fitted m(age) = a * ln(age + b) + c (cm, months); regenerate with",
             "# `python -m infantroll.body.growth` from snyder1977_infant_means.csv.",
             "measurement,a,b,c,reference_cm"]
    for f in fit_growth_functions().values():
        ref = "" if f.reference_cm is None else repr(f.reference_cm)
        lines.append(f"{f.name},{f.a!r},{f.b!r},{f.c!r},{ref}")
    path.write_text("\n".join(lines) + "\n")
    return path


def check_age(age_months: float, what: str = "body_age") -> float:
    """Return ``age_months`` as float or raise ``ValueError`` naming the allowed range."""
    if isinstance(age_months, bool | str):  # float(True) == 1.0 would build a 1-month body
        raise ValueError(f"{what}={age_months!r} is not a number of months")
    try:
        value = float(age_months)
    except (TypeError, ValueError):
        raise ValueError(f"{what}={age_months!r} is not a number of months") from None
    if not (MIN_AGE_MONTHS <= value <= MAX_AGE_MONTHS):  # also rejects NaN
        raise ValueError(
            f"{what}={age_months!r} months is outside the supported range "
            f"[{MIN_AGE_MONTHS}, {MAX_AGE_MONTHS}] months of the growth data"
        )
    return value


@lru_cache(maxsize=64)
def measurements_at(age_months: float) -> Mapping[str, float]:
    """Every measurement (cm) at ``age_months``."""
    age = check_age(age_months)
    return MappingProxyType({name: f(age) for name, f in growth_functions().items()})


if __name__ == "__main__":
    print(f"wrote {_write_fit_file()}")
