"""A controller's parameters in its compiled control step's parameter vector (``vectors.PARAMETERS``).

:func:`base_params` (the effort limits), :func:`set_gains` (PD gains and the
damped inverse) and :func:`hybrid_params` (the force loop and impact
detection both hybrids have).
"""

import numpy as np

from drake_hfp.control import vectors
from drake_hfp.control.gains import DampedLeastSquaresConfig, PDGains
from drake_hfp.control.vectors import P

__all__ = ["base_params", "set_gains", "set_gain_arrays", "set_posture_task", "hybrid_params"]


def base_params(effort_limits: np.ndarray) -> np.ndarray:
    """The parameter vector of a control step with the n joints' effort limits set (``vectors.P`` slots).

    Raises:
        ValueError: for an arm of more than ``vectors.MAX_JOINTS`` joints.
    """
    effort_limits = np.asarray(effort_limits, dtype=float)
    if effort_limits.size > vectors.MAX_JOINTS:
        raise ValueError(
            f"robot: the arm has {effort_limits.size} joints; the control step takes at most {vectors.MAX_JOINTS}"
        )
    p = np.zeros(vectors.P_SIZE)
    p[P.EFFORT][: effort_limits.size] = effort_limits
    return p


def set_gains(
    p: np.ndarray, gains: PDGains, dls: DampedLeastSquaresConfig | None = None, *, size_scale: float = 1.0
) -> None:
    """The PD gains (eqs. 3.2.4, 3.3.9, 3.4.9) and the damped inverse's parameters into a step's parameters.

    The damped inverse's threshold and damping are given for the PUMA's size; an arm ``size_scale`` times
    its reach gets the threshold × s³ and the damping × s (:func:`drake_hfp.robots.loading.size_scale`).
    """
    set_gain_arrays(p, gains.kp_array, gains.kv_array)
    if dls is not None:
        p[P.DLS_W0], p[P.DLS_LMAX] = dls.manipulability_threshold * size_scale**3, dls.max_damping * size_scale


def set_gain_arrays(p: np.ndarray, kp: np.ndarray, kv: np.ndarray) -> None:
    """Kp and Kv per axis (6 task axes, or n joints) into the leading entries of their slots."""
    p[P.KP][: len(kp)], p[P.KV][: len(kv)] = kp, kv


def set_posture_task(p: np.ndarray, q_nominal: np.ndarray, kp: float, kv: float) -> None:
    """The null-space posture task of a redundant arm (n > 6): q_nom (rad) and its gains (1/s², 1/s)."""
    q_nominal = np.asarray(q_nominal, dtype=float)
    p[P.POSTURE][: q_nominal.size] = q_nominal
    p[P.NULL_KP], p[P.NULL_KV] = kp, kv


def hybrid_params(p: np.ndarray, config) -> np.ndarray:
    """The force-loop and impact parameters both hybrids have, into a control step's parameters; returns p."""
    force, impact = config.force, config.impact
    p[P.HYBRID] = 1.0
    p[P.KPF], p[P.KVF], p[P.KIF], p[P.KDV] = force.kpf, force.kvf, force.kif, force.kdv
    p[P.ILIM] = force.integral_limit
    p[P.IMPACT_F], p[P.IMPACT_N] = impact.force_threshold, impact.samples
    return p
