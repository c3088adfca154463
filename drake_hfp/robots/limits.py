"""An arm's joint limits: the band a joint keeps from them, the nearest limit of a posture."""

import math

import numpy as np

__all__ = ["JOINT_LIMIT_BAND", "nearest_limit"]

#: How near a position limit a joint counts as at it, rad (1°).
JOINT_LIMIT_BAND = math.radians(1.0)


def nearest_limit(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(distance to the nearer limit, rad — negative beyond it; True where that limit is the upper one)."""
    below, above = q - lower, upper - q
    return np.minimum(below, above), above < below
