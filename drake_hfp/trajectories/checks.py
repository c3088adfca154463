"""The checks of a trajectory's parameters: one TrajectoryError naming the segment and the field."""

import math

import numpy as np

from drake_hfp.trajectories.segments import TrajectoryError

__all__ = ["positive_number", "finite_vector", "format_pose"]


def positive_number(label: str, name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise TrajectoryError(f"{label}: {name} must be a number > 0; got {value!r}") from None
    if math.isnan(v):
        raise TrajectoryError(f"{label}: {name} is not set; give a finite number > 0")
    if not (math.isfinite(v) and v > 0):
        raise TrajectoryError(f"{label}: {name} must be a finite number > 0; got {value!r}")
    return v


def finite_vector(label: str, name: str, value, size: int) -> np.ndarray:
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TrajectoryError(f"{label}: {name} must be {size} numbers; got {value!r}") from None
    if v.shape != (size,) or not np.all(np.isfinite(v)):
        raise TrajectoryError(f"{label}: {name} must be {size} finite numbers; got {value!r}")
    return v


def format_pose(y, digits: int = 6) -> str:
    return "[" + ", ".join(f"{v:.{digits}g}" for v in y) + "]"
