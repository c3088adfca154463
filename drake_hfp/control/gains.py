"""The controllers' gains: PD gains of the error dynamics and the singularity-robust inverse (thesis ch. 3).

* :class:`PDGains` (eqs. 3.2.4, 3.3.9, 3.4.9) and :class:`CartesianGainsConfig`
  (the task and tool computed-torque configs' gains and inverse);
* :func:`damped_solve` is the singularity-robust inverse of thesis §3.3
  (eqs. 3.3.4–3.3.6 with J* a damped least-squares inverse,
  :class:`DampedLeastSquaresConfig`).
"""

import dataclasses

import numpy as np

from drake_hfp.control import linalg

__all__ = ["check_gain_vector", "PDGains", "DampedLeastSquaresConfig", "damped_solve", "CartesianGainsConfig"]


def check_gain_vector(name: str, values, size: int = 6) -> np.ndarray:
    """A gain vector as an array, or a ValueError naming the field."""
    array = np.asarray(values, dtype=float)
    if array.shape != (size,):
        raise ValueError(f"{name} needs {size} entries; got {len(np.atleast_1d(array))}")
    if np.any(array < 0) or not np.all(np.isfinite(array)):
        raise ValueError(f"{name} entries must be finite and >= 0; got {list(array)}")
    return array


@dataclasses.dataclass
class PDGains:
    """Diagonal PD gains of an error e'' + Kv e' + Kp e = 0 loop (eqs. 3.2.4, 3.3.9, 3.4.9).

    Order: joints 1–6 for joint space; (x, y, z, rx, ry, rz) — or (x, y, z,
    O, A, T) for the task controller — in Cartesian spaces. Defaults give
    ω_n = 20 rad/s, ζ = 1 (settling ≈ 0.3 s) on every axis.
    """

    # Position gains Kp (1/s²), >= 0.
    kp: list[float] = dataclasses.field(default_factory=lambda: [400.0] * 6)
    # Velocity gains Kv (1/s), >= 0.
    kv: list[float] = dataclasses.field(default_factory=lambda: [40.0] * 6)

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raises ValueError naming the field when a gain is out of range."""
        check_gain_vector("kp", self.kp)
        check_gain_vector("kv", self.kv)

    @property
    def kp_array(self) -> np.ndarray:
        return check_gain_vector("kp", self.kp)

    @property
    def kv_array(self) -> np.ndarray:
        return check_gain_vector("kv", self.kv)


@dataclasses.dataclass
class DampedLeastSquaresConfig:
    """Singularity-robust inverse of a square Jacobian (thesis §3.3, refs. [63]–[65]).

    Damping is switched in when the manipulability w = |det J| falls below
    ``manipulability_threshold`` (Nakamura & Hanafusa 1986):
    λ² = max_damping² (1 − w/w₀)², and x = Jᵀ (J Jᵀ + λ² I)⁻¹ b. Above the
    threshold the exact solve J x = b is used. For the PUMA's tool Jacobian
    (translational rows in m) w ≈ 0.1 m³ at the nominal posture and
    w ≈ 0.11·|sin q5| near the wrist singularity, so the default threshold
    0.01 m³ switches damping in about 5° from q5 = 0. The task controller's
    OAT Jacobian J0 = diag(I, Φ⁻¹)·J has |det J0| = |det J| / |cos A|
    (det Φ = −cos A), the same near A = 0 and larger towards the OAT
    singularity A = ±π/2, where the task controllers stop anyway.
    """

    # Manipulability |det J| below which damping is switched in (> 0).
    manipulability_threshold: float = 0.01
    # Damping factor λ reached at w = 0 (>= 0; units of J's singular values).
    max_damping: float = 0.04

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raises ValueError naming the field when a value is out of range."""
        if not self.manipulability_threshold > 0:
            raise ValueError(f"manipulability_threshold must be > 0; got {self.manipulability_threshold}")
        if not self.max_damping >= 0:
            raise ValueError(f"max_damping must be >= 0; got {self.max_damping}")


def damped_solve(J: np.ndarray, b: np.ndarray, config: DampedLeastSquaresConfig) -> tuple[np.ndarray, float]:
    """Solves J x = b, damped near singular J (eqs. 3.3.4–3.3.6; :func:`linalg.damped_solve_into`).

    Returns:
        (x, λ²): the solution and the damping used (0 for the exact solve).
    """
    J = np.ascontiguousarray(J, dtype=float)
    n = J.shape[0]
    x = np.empty(n)
    lam2 = linalg.damped_solve_into(
        J,
        np.ascontiguousarray(b, dtype=float),
        config.manipulability_threshold,
        config.max_damping,
        x,
        np.empty((n, n)),
        np.empty((n, n)),
        np.empty(n),
    )
    return x, lam2


@dataclasses.dataclass
class CartesianGainsConfig:
    """PD gains and the damped inverse of a Cartesian computed-torque law.

    The task and tool computed-torque configs are this pair; their own
    docstrings give the order of the six axes.
    """

    # PD gains on the six-axis pose error (eqs. 3.3.6, 3.4.6).
    gains: PDGains = dataclasses.field(default_factory=PDGains)
    # Singularity-robust inverse of the Cartesian Jacobian (eqs. 3.3.4–3.3.6).
    dls: DampedLeastSquaresConfig = dataclasses.field(default_factory=DampedLeastSquaresConfig)
