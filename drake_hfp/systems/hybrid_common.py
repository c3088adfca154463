"""What the two hybrid controllers share: impact detection and the force loop (thesis ch. 4).

Discrete state of a hybrid controller (one vector, :class:`HybridState` slices):

=========  ====  ==========================================================
index      size  meaning
=========  ====  ==========================================================
mode       1     0 free motion, 1 contact (force control), 2 contact lost
t_switch   1     time of the impact switch t_sw, s (NaN before)
impacts    1     consecutive samples with |f| over the impact threshold
losses     1     the loss test's count of weak samples (up when weak, down otherwise; tool hybrid)
integral   6     ∫_{t_sw}^{t} (f_des − f) dt per controlled axis, N·s
f_prev     6     measured push per controlled axis at the previous sample, N
f_switch   1     measured push at the impact switch, N (soft transition)
normal     3     filtered push direction d_f in T (tool hybrid, alignment feed-forward)
normal_dt  3     its rate ḋ_f in T, 1/s
f_contact  3     low-passed contact-force estimate (sensed + tool inertia) in F, N (tool hybrid, loss test)
inertial   6     the tool's predicted inertial force m a_cm in F of the last two updates (newest last), N
loss_p     3     tool position p_TC at the declared loss, in T, m (the search's origin)
loss_axis  3     force axis in T at the declared loss (the search's direction)
search     1     distance searched along loss_axis since the loss, m
friction   1     friction coefficient μ̂ learned while sliding (tool hybrid, friction estimate)
n_est      3     the surface normal estimate the alignment turns to, push direction in T (friction estimate)
mu_now     1     this sample's friction reading |a_f|/|f_⊥| times the slip weight (friction estimate)
=========  ====  ==========================================================
"""

import dataclasses
import math

import numba
import numpy as np

from drake_hfp.checks import require_nonnegative

__all__ = [
    "FREE",
    "CONTACT",
    "LOST",
    "HybridState",
    "ImpactDetectionConfig",
    "ForceLoopConfig",
    "force_loop_nu",
    "impact_switch",
    "HYBRID_STATE",
    "HYBRID_INPUTS",
    "declare_mode_ports",
    "is_hybrid_config",
]

FREE, CONTACT, LOST = 0.0, 1.0, 2.0


class HybridState:
    """Slices of the hybrid controllers' discrete state vector (see module docstring)."""

    SIZE = 44
    MODE, T_SWITCH, IMPACTS, LOSSES = 0, 1, 2, 3
    INTEGRAL = slice(4, 10)
    F_PREV = slice(10, 16)
    F_SWITCH = 16
    NORMAL = slice(17, 20)
    NORMAL_RATE = slice(20, 23)
    F_CONTACT = slice(23, 26)
    INERTIAL = slice(26, 32)
    LOSS_P = slice(32, 35)
    LOSS_AXIS = slice(35, 38)
    SEARCH = 38
    FRICTION = 39
    NORMAL_ESTIMATE = slice(40, 43)
    FRICTION_READ = 43

    @classmethod
    def initial(cls) -> np.ndarray:
        x = np.zeros(cls.SIZE)
        x[cls.T_SWITCH] = math.nan
        return x


# The slots as plain module constants, for compiled code.
_MODE, _T_SWITCH, _IMPACTS, _LOSSES = HybridState.MODE, HybridState.T_SWITCH, HybridState.IMPACTS, HybridState.LOSSES
_INTEGRAL0, _INTEGRAL1 = HybridState.INTEGRAL.start, HybridState.INTEGRAL.stop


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


@numba.njit(cache=True)
def force_loop_nu(
    kpf, kvf, kif, kdv, integral_limit, f_des, fdot_des, f, f_prev, rate, integral, dt, advance
) -> tuple[float, float]:
    """(ν_c, updated integral) of the explicit force PID of one axis (eqs. 4.2.7, 4.3.5) plus damping.

    ν_c = Kpf (f_d − f) + Kvf (ḟ_d − ḟ) + Kif ∫_{t_sw} (f_d − f) dt − Kdv ḣ_c.

    Args:
        f_des, fdot_des: desired push (N) and its rate (N/s).
        f, f_prev: measured push now and one sample ago (N).
        rate: velocity along the axis, ḣ_c (m/s).
        integral: ∫(f_d − f) dt so far (N·s), clamped to ±integral_limit.
        dt: sample time (s); 0 at initialisation (nothing advances).
        advance: False at the switching sample t_sw, so that the integral
            ∫_{t_sw}^{t} is exactly zero there.
    """
    error = f_des - f
    if advance:
        integral = min(max(integral + error * dt, -integral_limit), integral_limit)
    fdot = (f - f_prev) / dt if dt > 0 else 0.0
    return kpf * error + kvf * (fdot_des - fdot) + kif * integral - kdv * rate, integral


@numba.njit(cache=True)
def impact_switch(x: np.ndarray, force_magnitude: float, t: float, threshold: float, samples: float, dt: float) -> bool:
    """Counts samples over the threshold in free motion and switches once (t_sw).

    On the switch the mode becomes CONTACT, t_switch = t and the force
    integral restarts at zero. Nothing advances when dt = 0 (initialisation).

    Returns:
        True when the switch happened at this sample.
    """
    if dt <= 0 or x[_MODE] != FREE:
        return False
    x[_IMPACTS] = x[_IMPACTS] + 1.0 if force_magnitude > threshold else 0.0
    if x[_IMPACTS] >= samples:
        x[_MODE] = CONTACT
        x[_T_SWITCH] = t
        x[_INTEGRAL0:_INTEGRAL1] = 0.0
        return True
    return False


HYBRID_STATE = {"extra_state_size": HybridState.SIZE, "extra_state_initial": HybridState.initial()}


#: The hybrids' input ports after the reference ones, in the control step's input layout.
HYBRID_INPUTS = (("wrench_C", 6), ("f_des", 1), ("f_des_dot", 1))


def declare_mode_ports(controller) -> None:
    """The output ports ``mode`` (1: 0 free, 1 contact, 2 contact lost) and ``t_switch`` (1: t_sw in s, NaN
    before the impact), from the held HybridState of a controller (its extra state).

    ``mode``, which a logger reads every step, is a state output port (the controller copies it at each update:
    no call into Python); ``t_switch``, read only on demand, is computed from the HybridState.
    """
    controller.declare_state_output("mode", HybridState.MODE)

    def calc_t_switch(context, output):
        output.SetAtIndex(0, controller._extra(context)[HybridState.T_SWITCH])

    controller.DeclareVectorOutputPort("t_switch", 1, calc_t_switch, {controller.all_state_ticket()})
