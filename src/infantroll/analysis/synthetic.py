"""Synthetic rolls with known patterns, for tests, benchmarks and smoke runs.

Every marker follows a logistic curve (or stays still), so the expected support and
movement pattern of each roll is known by construction.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
import pandas as pd

from infantroll.analysis._checks import one_of
from infantroll.analysis.patterns import DIRECTIONS, LIMB_SITES
from infantroll.analysis.sigmoid import logistic
from infantroll.constants import ACTUATOR_NAMES
from infantroll.rollouts.records import SITE_KEYS, EvaluationRecord

#: How a synthetic limb moves relative to the torso.
LIMB_KINDS: tuple[str, ...] = ("stationary", "synchronous", "leading", "following", "backward")

#: Limb kinds (IL, IA, CA, CL) that produce each movement pattern and, where it differs,
#: each support pattern (``IAb``/``ILb`` move the other ipsilateral limb backward).
PATTERN_LIMBS: Mapping[str, tuple[str, str, str, str]] = MappingProxyType({
    "A": ("stationary", "stationary", "synchronous", "synchronous"),
    "B": ("stationary", "stationary", "synchronous", "following"),
    "C": ("synchronous", "stationary", "synchronous", "synchronous"),
    "D": ("synchronous", "stationary", "synchronous", "following"),
    "E": ("stationary", "synchronous", "synchronous", "following"),
    "F": ("synchronous", "synchronous", "synchronous", "synchronous"),
    "TS": ("stationary", "stationary", "synchronous", "synchronous"),
    "IA": ("synchronous", "stationary", "synchronous", "synchronous"),
    "IAb": ("backward", "stationary", "synchronous", "synchronous"),
    "IL": ("stationary", "synchronous", "synchronous", "following"),
    "ILb": ("stationary", "backward", "synchronous", "following"),
    "NS": ("synchronous", "synchronous", "synchronous", "synchronous"),
})


@dataclass(frozen=True)
class RollShape:
    """Timing and size of a synthetic roll (s and mm)."""

    t_torso: float = 0.30
    tau: float = 0.04
    lag_s: float = 0.15
    torso_mm: float = 80.0
    limb_mm: float = 120.0
    drift_mm: float = 3.0


def limb_curve(t: np.ndarray, kind: str, shape: RollShape | None = None) -> np.ndarray:
    """Displacement (mm, positive = rolling direction) of one limb of ``kind``."""
    one_of(kind, "kind", LIMB_KINDS)
    shape = shape or RollShape()
    if kind == "stationary":
        # A slow drift rather than a constant, so fits and filters see a real signal.
        return shape.drift_mm * (t - t[0]) / max(float(t[-1] - t[0]), 1e-9)
    shift = {"leading": -shape.lag_s, "following": shape.lag_s}.get(kind, 0.0)
    amp = -shape.limb_mm if kind == "backward" else shape.limb_mm
    return logistic(t, t_mid=shape.t_torso + shift, tau=shape.tau, amplitude=amp)


def synthetic_roll(
    limbs: str | Sequence[str],
    *,
    direction: str = "left",
    duration_s: float = 0.6,
    fs: float = 100.0,
    shape: RollShape | None = None,
    noise_mm: float = 0.0,
    torso_noise_only: bool = False,
    seed: int = 0,
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Time vector and site displacements of a roll with known patterns.

    Parameters
    ----------
    limbs : str or sequence of 4 str
        A key of :data:`PATTERN_LIMBS` or the kinds of (IL, IA, CA, CL).
    direction : {"left", "right"}
        Side rolled onto.
    duration_s, fs : float
        Length (s) and sampling rate (Hz).
    shape : RollShape or None
        Timing and amplitudes; None uses :class:`RollShape` defaults.
    noise_mm : float
        SD of Gaussian noise added to every marker.
    torso_noise_only : bool
        Replace the torso by pure noise of SD ``max(noise_mm, 20)`` mm (a roll whose
        torso fit must fail).
    seed : int
        Noise seed.

    Returns
    -------
    t : numpy.ndarray
        Times in s.
    lateral_mm : dict of str to numpy.ndarray
        Displacements keyed by site (positive = infant's left), as
        :func:`~infantroll.analysis.classify.classify_roll` expects.
    """
    one_of(direction, "direction", DIRECTIONS)
    shape = shape or RollShape()
    kinds = PATTERN_LIMBS[limbs] if isinstance(limbs, str) else tuple(limbs)
    if len(kinds) != 4:
        raise ValueError(f"limbs needs 4 kinds (IL, IA, CA, CL), got {kinds!r}")
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration_s * fs))) / fs
    oriented = {"TR": logistic(t, t_mid=shape.t_torso, tau=shape.tau, amplitude=shape.torso_mm)}
    oriented.update({limb: limb_curve(t, kind, shape)
                     for limb, kind in zip(("IL", "IA", "CA", "CL"), kinds, strict=True)})
    if torso_noise_only:
        oriented["TR"] = rng.normal(0.0, max(noise_mm, 20.0), t.size)
    sign = 1.0 if direction == "left" else -1.0
    lateral = {}
    for limb, site in LIMB_SITES[direction].items():
        noise = rng.normal(0.0, noise_mm, t.size) if noise_mm > 0 else 0.0
        lateral[site] = sign * oriented[limb] + noise
    return t, lateral


def synthetic_evaluation(
    specs: Sequence[str | None],
    *,
    directions: Sequence[str] | None = None,
    dt: float = 0.01,
    heading_rad: float = 0.3,
    t_side_lying: float = 0.445,
    seed: int = 0,
) -> EvaluationRecord:
    """An :class:`EvaluationRecord` whose episodes are synthetic rolls.

    Parameters
    ----------
    specs : sequence of str or None
        Per episode: a key of :data:`PATTERN_LIMBS`, ``"noise"`` (successful roll whose
        torso is noise), ``"short"`` (successful but side-lying within 0.1 s) or None
        (a failed episode).
    directions : sequence of {"left", "right"} or None
        Side per episode; None rolls every episode to the left.
    dt : float
        Control step in s.
    heading_rad : float
        Yaw of the infant at reset; the lateral axis is rotated accordingly.
    t_side_lying : float
        Time at which rho passes 0.5 in successful episodes (between samples, so the
        crop is unambiguous).
    seed : int
        Seed of the control noise.

    Returns
    -------
    EvaluationRecord
        Ready for :func:`infantroll.rollouts.records.save_evaluation`.
    """
    directions = list(directions) if directions is not None else ["left"] * len(specs)
    if len(directions) != len(specs):
        raise ValueError(f"got {len(directions)} directions for {len(specs)} specs")
    rng = np.random.default_rng(seed)
    axis = np.array([-np.sin(heading_rad), np.cos(heading_rad), 0.0])
    forward = np.array([np.cos(heading_rad), np.sin(heading_rad), 0.0])
    episodes = [_episode(spec, d, i, dt=dt, t_side=t_side_lying, axis=axis, forward=forward,
                         noise_seed=seed * 100_003 + i)
                for i, (spec, d) in enumerate(zip(specs, directions, strict=True))]
    n_max = max(e["length"] for e in episodes) + 1
    n_ep = len(episodes)
    rho = np.full((n_ep, n_max), np.nan)
    sites = np.full((n_ep, n_max, len(SITE_KEYS), 3), np.nan)
    ctrl = np.full((n_ep, n_max, len(ACTUATOR_NAMES)), np.nan)
    for i, e in enumerate(episodes):
        n = e["length"] + 1
        rho[i, :n] = e["rho"]
        sites[i, :n] = e["sites"]
        ctrl[i, :n] = rng.uniform(-1.0, 1.0, (n, len(ACTUATOR_NAMES)))
        ctrl[i, 0] = 0.0
    table = pd.DataFrame([{k: e[k] for k in ("episode", "seed", "success", "length",
                                              "t_side_lying", "t_success", "rho_max",
                                              "return")} for e in episodes])
    return EvaluationRecord(episodes=table, rho=rho, ctrl=ctrl, sites=sites,
                            lateral_axis=np.tile(axis, (n_ep, 1)),
                            length=np.array([e["length"] for e in episodes], dtype=np.int64),
                            dt=dt)


def _episode(spec: str | None, direction: str, index: int, *, dt: float, t_side: float,
             axis: np.ndarray, forward: np.ndarray, noise_seed: int) -> dict[str, Any]:
    success = spec is not None
    side_at = 0.08 if spec == "short" else t_side
    if success:
        # rho rises through 0.5 at side_at and reaches 0.95 about 0.15 s later.
        t_success = side_at + 0.05 * np.log(19.0)
        length = int(np.ceil(t_success / dt)) + 1
    else:
        length = 100
    t = np.arange(length + 1) * dt
    if success:
        rho = logistic(t, t_mid=side_at, tau=0.05)
    else:
        rho = 0.4 * logistic(t, t_mid=0.3, tau=0.05)
    pattern = "A" if spec in (None, "short", "noise") else spec
    _, lateral = synthetic_roll(pattern, direction=direction, duration_s=t.size * dt,
                                fs=1.0 / dt, torso_noise_only=spec == "noise", seed=noise_seed)
    base = np.array([[0.30, 0.0, 0.10], [0.25, 0.08, 0.08], [0.25, -0.08, 0.08],
                     [-0.05, 0.05, 0.05], [-0.05, -0.05, 0.05]])
    lateral_m = np.stack([lateral[k] for k in SITE_KEYS], axis=1) / 1000.0
    # Movement along the body axis and upwards must not leak into the lateral measure.
    lift = 0.02 * logistic(t, t_mid=0.3, tau=0.04)
    sites = (base[None] + lateral_m[..., None] * axis + (0.5 * lift)[:, None, None] * forward
             + lift[:, None, None] * np.array([0.0, 0.0, 1.0]))
    hits = np.flatnonzero(rho >= 0.5)
    s_hits = np.flatnonzero(rho >= 0.95)
    return {
        "episode": index, "seed": 1000 + index, "success": success, "length": length,
        "t_side_lying": float(t[hits[0]]) if hits.size else float("nan"),
        "t_success": float(t[s_hits[0]]) if s_hits.size else float("nan"),
        "rho_max": float(np.max(rho)), "return": float(500.0 if success else 30.0),
        "rho": rho, "sites": sites,
    }
