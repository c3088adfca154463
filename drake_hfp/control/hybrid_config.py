"""What the two hybrid controllers share: their configs, the state and mode ports (thesis ch. 4).

The hybrid state and the shared laws (impact detection, the force loop) are in
:mod:`drake_hfp.control.hybrid`; the mode ports are declared by
:func:`drake_hfp.systems.controllers.base.declare_mode_ports`.
"""

import dataclasses

from drake_hfp.common.checks import require_nonnegative
from drake_hfp.control.hybrid import (
    HybridState,
    initial_hybrid_state,
)

__all__ = ["ImpactDetectionConfig", "ForceLoopConfig", "HYBRID_STATE", "HYBRID_INPUTS", "is_hybrid_config"]


@dataclasses.dataclass
class ImpactDetectionConfig:
    """Impact detection: the switch from position to force control (§4.2–4.3, t_sw)."""

    # Contact force magnitude |f| above which a sample counts as contact, N (> 0).
    force_threshold: float = 1.0
    # Consecutive samples over the threshold that make an impact (>= 1).
    samples: int = 2

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raises ValueError naming the field when a value is out of range."""
        if not self.force_threshold > 0:
            raise ValueError(f"force_threshold must be > 0 N; got {self.force_threshold}")
        if int(self.samples) != self.samples or self.samples < 1:
            raise ValueError(f"samples must be an integer >= 1; got {self.samples}")


@dataclasses.dataclass
class ForceLoopConfig:
    """Explicit force PID along a controlled axis (eqs. 4.2.7, 4.3.5), plus velocity damping.

    ν_c = Kpf (f_d − f) + Kvf (ḟ_d − ḟ) + Kif ∫_{t_sw} (f_d − f) dt − Kdv ḣ_c

    f is the measured push of the tool along the axis (N), ḟ its backward
    difference over one sample, ν_c the commanded acceleration along the axis.
    The damping term −Kdv ḣ_c is this project's addition: on a contact of
    stiffness K it acts like Kvf·K without differentiating the measured
    force. The closed loop on a spring K is
    s³ + (Kdv + Kvf K) s² + Kpf K s + Kif K = 0.

    Defaults, measured on the §5.3 table (ball 1 MPa, K ≈ 1.1e4 N/m at 10 N):
    Kvf = 0 — the backward difference of a 1 kHz sensor signal, seen through
    the plant's sampled outputs, the sensor and the controller (three samples
    of delay), made the loop unstable at every Kvf tried (0.002 gave 20 N RMS
    error and saturated torques); with Kvf = 0 and Kpf = 0.3, Kif = 3,
    Kdv = 80 the press holds 10 N with 0.003 N RMS error. Kvf is kept for
    fidelity to eq. 4.3.5 and for smooth, filtered sensors.
    """

    # Proportional force gain Kpf, (m/s²)/N (>= 0).
    kpf: float = 0.3
    # Force-rate gain Kvf, (m/s²)/(N/s) (>= 0).
    kvf: float = 0.0
    # Integral force gain Kif, (m/s²)/(N·s) (>= 0).
    kif: float = 3.0
    # Velocity damping Kdv along the controlled axis, 1/s (>= 0).
    kdv: float = 80.0
    # Anti-windup: |∫(f_d − f) dt| is clamped to this, N·s (> 0).
    integral_limit: float = 20.0

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raises ValueError naming the field when a gain is out of range."""
        require_nonnegative(self, ("kpf", "kvf", "kif", "kdv"))
        if not self.integral_limit > 0:
            raise ValueError(f"integral_limit must be > 0 N·s; got {self.integral_limit}")


def is_hybrid_config(config) -> bool:
    """True for a hybrid controller's config (TaskHybridConfig, ToolHybridConfig): its declared ``KIND``."""
    return config.KIND.hybrid


HYBRID_STATE = {"extra_state_size": HybridState.SIZE, "extra_state_initial": initial_hybrid_state()}


#: The hybrids' input ports after the reference ones, in the control step's input layout.
HYBRID_INPUTS = (("wrench_C", 6), ("f_des", 1), ("f_des_dot", 1))
