"""The hybrid controllers' state and shared laws: impact detection and the force loop (thesis ch. 4).

The discrete state of a hybrid controller is one vector; :data:`HYBRID_STATE_LAYOUT` declares its
slots, each with its meaning (``HYBRID_STATE_LAYOUT.table()`` prints them), and :data:`HybridState`
names them (``x[HybridState.MODE]``, ``x[HybridState.INTEGRAL]``).

The config dataclasses (:class:`~drake_hfp.control.hybrid_config.ImpactDetectionConfig`,
:class:`~drake_hfp.control.hybrid_config.ForceLoopConfig`) stay with the systems.
"""

import math

import numba
import numpy as np

from drake_hfp.control.layout import Layout

__all__ = [
    "HYBRID_STATE_LAYOUT",
    "HybridState",
    "initial_hybrid_state",
    "force_loop_nu",
    "count_impacts",
    "impact_switch",
    "FREE",
    "CONTACT",
    "LOST",
]


FREE, CONTACT, LOST = 0.0, 1.0, 2.0


#: The hybrid controllers' discrete state vector (the table above), one declared field list.
HYBRID_STATE_LAYOUT = Layout(
    "HybridState",
    (
        ("MODE", 1, "0 free motion, 1 contact (force control), 2 contact lost"),
        ("T_SWITCH", 1, "time of the impact switch t_sw, s (NaN before)"),
        ("IMPACTS", 1, "consecutive samples with |f| over the impact threshold"),
        ("LOSSES", 1, "the loss test's count of weak samples (up when weak, down otherwise; tool hybrid)"),
        ("INTEGRAL", 6, "∫_{t_sw}^{t} (f_des − f) dt per controlled axis, N·s"),
        ("F_PREV", 6, "measured push per controlled axis at the previous sample, N"),
        ("F_SWITCH", 1, "measured push at the impact switch, N (soft transition)"),
        ("NORMAL", 3, "filtered push direction d_f in T (tool hybrid, alignment feed-forward)"),
        ("NORMAL_RATE", 3, "its rate ḋ_f in T, 1/s"),
        ("F_CONTACT", 3, "low-passed contact-force estimate (sensed + tool inertia) in F, N (loss test)"),
        ("INERTIAL", 6, "the tool's predicted inertial force m a_cm in F of the last two updates (newest last), N"),
        (
            "MEASURED_INERTIA",
            6,
            "the tool's inertial force m a_cm and moment about C in F from its measured acceleration, N, N·m",
        ),
        ("HDOT_PREV", 6, "the tool's twist ḣ in F at the last update (its measured acceleration)"),
        ("LEVER", 2, "wrench normal: the lever's sliding sums ⟨g e B⟩, ⟨g B²⟩ (e = A − ρ₀ B, n · v = 0)"),
        ("LOSS_P", 3, "tool position p_TC at the declared loss, in T, m (the search's origin)"),
        ("LOSS_AXIS", 3, "force axis in T at the declared loss (the search's direction)"),
        ("SEARCH", 1, "distance searched along loss_axis since the loss, m"),
        ("FRICTION", 1, "friction coefficient μ̂ learned while sliding"),
        ("NORMAL_ESTIMATE", 3, "the surface normal estimate the alignment turns to, push direction in T"),
        ("FRICTION_READ", 1, "this sample's friction reading |a_f|/|f_⊥| times the slip weight"),
        ("EPISODE", 1, "1 while a loss episode is open (from a declared loss until it closes in contact), else 0"),
        ("REGAINS", 1, "contacts regained in the open loss episode"),
        ("EPISODE_CONTACT", 1, "time in admitted contact since the episode's last regain, s (closes it)"),
        ("HELD", 1, "1 once the episode backed off and holds (a regain on a side face, or one too many)"),
    ),
)

#: The slots of the hybrid state (``x[HybridState.MODE]``, ``x[HybridState.INTEGRAL]``; ``HybridState.SIZE``).
HybridState = HYBRID_STATE_LAYOUT.slots


def initial_hybrid_state() -> np.ndarray:
    """The hybrid state at the start of a run: free motion, t_sw = NaN, everything else zero."""
    x = np.zeros(HybridState.SIZE)
    x[HybridState.T_SWITCH] = math.nan
    return x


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
def count_impacts(x: np.ndarray, force_magnitude: float, threshold: float, samples: float) -> bool:
    """The impact counter: consecutive samples with |f| over the threshold; True once there are ``samples``.

    The one count of the impact switch t_sw (free motion → contact) and of the regained contact
    (contact lost → contact, the tool hybrid's loss test).
    """
    x[HybridState.IMPACTS] = x[HybridState.IMPACTS] + 1.0 if force_magnitude > threshold else 0.0
    return x[HybridState.IMPACTS] >= samples


@numba.njit(cache=True)
def impact_switch(x: np.ndarray, force_magnitude: float, t: float, threshold: float, samples: float, dt: float) -> bool:
    """Counts samples over the threshold in free motion and switches once (t_sw).

    On the switch the mode becomes CONTACT, t_switch = t and the force
    integral restarts at zero. Nothing advances when dt = 0 (initialisation).

    Returns:
        True when the switch happened at this sample.
    """
    if dt <= 0 or x[HybridState.MODE] != FREE:
        return False
    if count_impacts(x, force_magnitude, threshold, samples):
        x[HybridState.MODE] = CONTACT
        x[HybridState.T_SWITCH] = t
        x[HybridState.INTEGRAL] = 0.0
        return True
    return False
