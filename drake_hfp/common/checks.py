"""Range checks of config fields, for the configs' ``validate()`` methods (messages name the field)."""

from collections.abc import Iterable

import numpy as np

__all__ = ["require_positive", "require_nonnegative", "unit_direction"]


def require_positive(config, names: Iterable[str]) -> None:
    """Raises ValueError('<name> must be > 0; got <value>') for the first named field that is not > 0."""
    for name in names:
        value = getattr(config, name)
        if not value > 0:
            raise ValueError(f"{name} must be > 0; got {value}")


def require_nonnegative(config, names: Iterable[str]) -> None:
    """Raises ValueError('<name> must be >= 0; got <value>') for the first named field that is not >= 0."""
    for name in names:
        value = getattr(config, name)
        if not value >= 0:
            raise ValueError(f"{name} must be >= 0; got {value}")


def unit_direction(config, name: str) -> np.ndarray:
    """The field ``name`` as a unit 3-vector; ValueError('<name> needs 3 finite entries, not all 0; got …')."""
    value = getattr(config, name)
    v = np.asarray(value, dtype=float)
    norm = np.linalg.norm(v) if v.shape == (3,) else 0.0
    if v.shape != (3,) or not np.all(np.isfinite(v)) or not norm >= 1e-9:
        raise ValueError(f"{name} needs 3 finite entries, not all 0; got {value}")
    return v / norm
