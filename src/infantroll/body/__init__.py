"""The infant body: an age-parameterised MuJoCo infant grown in memory with MjSpec."""

from infantroll.body.builder import build_model, build_spec
from infantroll.body.growth import MAX_AGE_MONTHS, MIN_AGE_MONTHS, check_age, growth_functions
from infantroll.body.layout import grow, strength_ratio
from infantroll.body.scene import PHYSICS_PRESETS, SceneOptions, solver_options
from infantroll.body.stats import BodyStats, body_stats

__all__ = [
    "MAX_AGE_MONTHS",
    "MIN_AGE_MONTHS",
    "PHYSICS_PRESETS",
    "BodyStats",
    "SceneOptions",
    "body_stats",
    "build_model",
    "build_spec",
    "check_age",
    "grow",
    "growth_functions",
    "solver_options",
    "strength_ratio",
]
