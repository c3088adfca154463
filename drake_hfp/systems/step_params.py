"""A controller's parameters in its compiled control step's parameter vector (``control_step.P_*`` slots).

:func:`base_params` (the effort limits), :func:`set_gains` (PD gains and the
damped inverse) and :func:`hybrid_params` (the force loop and impact
detection both hybrids have).
"""

import numpy as np

from drake_hfp.robot import NUM_JOINTS
from drake_hfp.systems import control_step
from drake_hfp.systems.gains import DampedLeastSquaresConfig, PDGains

__all__ = ["base_params", "set_gains", "hybrid_params"]


def base_params(effort_limits: np.ndarray) -> np.ndarray:
    """The parameter vector of a control step with the effort limits set (``control_step.P_*`` slots)."""
    p = np.zeros(control_step.P_SIZE)
    p[control_step.P_EFFORT : control_step.P_EFFORT + NUM_JOINTS] = effort_limits
    return p


def set_gains(p: np.ndarray, gains: PDGains, dls: DampedLeastSquaresConfig | None = None) -> None:
    """The PD gains (eqs. 3.2.4, 3.3.9, 3.4.9) and the damped inverse's parameters into a step's parameters."""
    cs = control_step
    p[cs.P_KP : cs.P_KP + 6], p[cs.P_KV : cs.P_KV + 6] = gains.kp_array, gains.kv_array
    if dls is not None:
        p[cs.P_DLS_W0], p[cs.P_DLS_LMAX] = dls.manipulability_threshold, dls.max_damping


def hybrid_params(p: np.ndarray, config) -> np.ndarray:
    """The force-loop and impact parameters both hybrids have, into a control step's parameters; returns p."""
    cs = control_step
    force, impact = config.force, config.impact
    p[cs.P_HYBRID] = 1.0
    p[cs.P_KPF], p[cs.P_KVF], p[cs.P_KIF], p[cs.P_KDV] = force.kpf, force.kvf, force.kif, force.kdv
    p[cs.P_ILIM] = force.integral_limit
    p[cs.P_IMPACT_F], p[cs.P_IMPACT_N] = impact.force_threshold, impact.samples
    return p
