"""A controller's parameters in its compiled control step's parameter vector (``control_step.PARAMETERS``).

:func:`base_params` (the effort limits), :func:`set_gains` (PD gains and the
damped inverse) and :func:`hybrid_params` (the force loop and impact
detection both hybrids have).
"""

import numpy as np

from drake_hfp.control import control_step
from drake_hfp.control.control_step import P
from drake_hfp.systems.gains import DampedLeastSquaresConfig, PDGains

__all__ = ["base_params", "set_gains", "hybrid_params"]


def base_params(effort_limits: np.ndarray) -> np.ndarray:
    """The parameter vector of a control step with the effort limits set (``control_step.P`` slots)."""
    p = np.zeros(control_step.P_SIZE)
    p[P.EFFORT] = effort_limits
    return p


def set_gains(p: np.ndarray, gains: PDGains, dls: DampedLeastSquaresConfig | None = None) -> None:
    """The PD gains (eqs. 3.2.4, 3.3.9, 3.4.9) and the damped inverse's parameters into a step's parameters."""
    p[P.KP], p[P.KV] = gains.kp_array, gains.kv_array
    if dls is not None:
        p[P.DLS_W0], p[P.DLS_LMAX] = dls.manipulability_threshold, dls.max_damping


def hybrid_params(p: np.ndarray, config) -> np.ndarray:
    """The force-loop and impact parameters both hybrids have, into a control step's parameters; returns p."""
    force, impact = config.force, config.impact
    p[P.HYBRID] = 1.0
    p[P.KPF], p[P.KVF], p[P.KIF], p[P.KDV] = force.kpf, force.kvf, force.kif, force.kdv
    p[P.ILIM] = force.integral_limit
    p[P.IMPACT_F], p[P.IMPACT_N] = impact.force_threshold, impact.samples
    return p
