"""The rolling task: a seeded Gymnasium environment over the infant body."""

from infantroll.env.config import RollConfig
from infantroll.env.observation import LIMIT_THRESHOLD, ObservationReader
from infantroll.env.roll import RollEnv

ENV_ID = "infantroll/Roll-v0"

__all__ = ["ENV_ID", "LIMIT_THRESHOLD", "ObservationReader", "RollConfig", "RollEnv"]
