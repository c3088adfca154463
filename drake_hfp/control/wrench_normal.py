"""The surface normal from the whole wrench (docs/wrench_normal.md): a ball tip on a six-axis sensor.

Every contact force on the ball acts at its surface, a lever arm ρ from its centre C along the push
direction d (unit, from C toward the contact point). The moment about C is then τ = ρ d × f whatever the
friction in f, static or sliding (Bicchi, Salisbury & Brock, "Contact sensing from force measurements",
IJRR 1993), so d is known from (f, τ) without knowing μ:

* d's part normal to f is the lean λ = (f × τ) / (ρ |f|²) (:func:`lean_into`);
* d = −√(1 − |λ|²) f̂ + λ (:func:`push_direction_into`): the push is against f, leaned by λ.

Before that the wrench is corrected for the tool's own motion (the gravity-compensated sensor reads the
environment's wrench less the inertial one): m a_cm on the force and r × m a_cm + I α + ω × I ω on the
moment about C (:func:`inertial_moment_into`), from the tool's measured acceleration
(:func:`~drake_hfp.control.contact_loss.measure_inertia`). The lever is the
radius less the contact's depth (:func:`contact_lever`), refined while sliding from n · v = 0 on the ball
centre's velocity (:func:`lever_sample`, :func:`refined_lever`). The lean is trusted only as far as its
gate (:func:`lean_gate`): by the force magnitude, by the inertial share of the moment and by the time
since the switch; an untrusted sample leaves the held normal where it was (:func:`update_held_normal`).
"""

import math

import numba
import numpy as np

__all__ = [
    "inertial_moment_into",
    "contact_lever",
    "lean_into",
    "lean_gate",
    "push_direction_into",
    "lever_sample",
    "refined_lever",
    "update_held_normal",
]


@numba.njit(cache=True)
def inertial_moment_into(mass_accel, r, inertia, omega, alpha, out) -> None:
    """out ← r × (m a_cm) + I α + ω × (I ω): the moment about C of the tool's own inertial forces.

    ``mass_accel`` is m a_cm (:func:`~drake_hfp.control.contact_loss.inertial_force_into`), ``r`` the
    load's centre of mass from C, ``inertia`` its 3×3 rotational inertia about that centre; all in one
    tool frame, ω and α the tool's angular velocity and acceleration in it (Euler's equation about the
    centre of mass, shifted to C).
    """
    Iw = np.empty(3)
    Ia = np.empty(3)
    for i in range(3):
        Iw[i] = inertia[i, 0] * omega[0] + inertia[i, 1] * omega[1] + inertia[i, 2] * omega[2]
        Ia[i] = inertia[i, 0] * alpha[0] + inertia[i, 1] * alpha[1] + inertia[i, 2] * alpha[2]
    out[0] = r[1] * mass_accel[2] - r[2] * mass_accel[1] + Ia[0] + omega[1] * Iw[2] - omega[2] * Iw[1]
    out[1] = r[2] * mass_accel[0] - r[0] * mass_accel[2] + Ia[1] + omega[2] * Iw[0] - omega[0] * Iw[2]
    out[2] = r[0] * mass_accel[1] - r[1] * mass_accel[0] + Ia[2] + omega[0] * Iw[1] - omega[1] * Iw[0]


@numba.njit(cache=True)
def contact_lever(radius: float, modulus: float, force: float) -> float:
    """ρ = r − δ: the ball's radius less its sink δ = √(|f| / (π E)) under a press |f| (N).

    A compliant ball of hydroelastic modulus E pressed into a rigid surface sinks by δ with
    |f| = π E δ² (its linear pressure field, small δ; docs/contact_physics.md); its contact patch is a
    disc at r − δ from the centre, where the friction acts. ``modulus`` 0 (a rigid ball): ρ = r.
    """
    if modulus <= 0.0 or force <= 0.0:
        return radius
    return max(radius - math.sqrt(force / (math.pi * modulus)), 0.5 * radius)


@numba.njit(cache=True)
def lean_into(f, tau, rho, out) -> float:
    """out ← λ = (f × τ) / (ρ |f|²), the push direction's part normal to f; returns |λ| (0 for f = 0).

    From τ = ρ d × f: for d = d∥ + λ (λ ⟂ f), f × τ = ρ f × (λ × f) = ρ |f|² λ. The moment's part along
    f (a spin about the normal) drops out.
    """
    f2 = f[0] * f[0] + f[1] * f[1] + f[2] * f[2]
    if f2 == 0.0 or rho <= 0.0:
        out[0] = out[1] = out[2] = 0.0
        return 0.0
    k = 1.0 / (rho * f2)
    out[0] = (f[1] * tau[2] - f[2] * tau[1]) * k
    out[1] = (f[2] * tau[0] - f[0] * tau[2]) * k
    out[2] = (f[0] * tau[1] - f[1] * tau[0]) * k
    return math.sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2])


@numba.njit(cache=True)
def lean_gate(force: float, low: float, full: float, inertial: float, lever: float, max_share: float, ramp: float):
    """g ∈ [0, 1], how much of this sample's normal is trusted: g_f g_i g_t.

    * g_f: the force, a smooth step (3s² − 2s³) from ``low`` to ``full`` N (the moment's lever noise grows
      as 1/|f|);
    * g_i: the inertial share of the moment, c = |M_in| / (ρ |f|), the tool's inertial moment against the
      largest a contact can make (a 90° lean): 1 − c / ``max_share``, clipped to [0, 1] (a lean read
      through a large inertial correction carries that correction's error);
    * g_t: ``ramp`` ∈ [0, 1], the time since the switch over the settling time (the impact's transient).

    ``lever`` is ρ |f|, N·m.
    """
    if full <= low:
        g_f = 1.0 if force >= full else 0.0
    else:
        s = min(max((force - low) / (full - low), 0.0), 1.0)
        g_f = s * s * (3.0 - 2.0 * s)
    share = inertial / lever if lever > 0.0 else 1.0
    g_i = min(max(1.0 - share / max_share, 0.0), 1.0) if max_share > 0.0 else 1.0
    return g_f * g_i * min(max(ramp, 0.0), 1.0)


@numba.njit(cache=True)
def push_direction_into(f, lean, gate: float, max_sin: float, out) -> float:
    """out ← d = −√(1 − |g λ|²) f̂ + g λ, the push direction (unit, toward the contact point); returns |g λ|.

    The trusted lean g λ is clipped to ``max_sin`` (the sine of the widest friction cone believed): a
    larger one is not friction (an edge's moment, a collision above the ball). f = 0: out = 0.
    """
    norm = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    if norm == 0.0:
        out[0] = out[1] = out[2] = 0.0
        return 0.0
    l0, l1, l2 = gate * lean[0], gate * lean[1], gate * lean[2]
    s = math.sqrt(l0 * l0 + l1 * l1 + l2 * l2)
    if s > max_sin:
        k = max_sin / s
        l0, l1, l2, s = l0 * k, l1 * k, l2 * k, max_sin
    c = math.sqrt(1.0 - s * s) / norm
    out[0] = -c * f[0] + l0
    out[1] = -c * f[1] + l1
    out[2] = -c * f[2] + l2
    return s


@numba.njit(cache=True)
def lever_sample(v, f, tau, rho0: float) -> tuple[float, float]:
    """(e, B) of one sample for the lever's refinement from n · v = 0: ρ solves A = ρ B, e = A − ρ₀ B.

    A sliding ball's centre moves tangent to the surface, so v · d = 0 for the true lever. With
    d = −c f̂ + (f × τ)/(ρ |f|²): A = v · (f × τ) / |f|², B = c v · f̂ (c = √(1 − |λ|²) at ρ₀). The least-squares
    correction over the samples is Δ = Σ e B / Σ B² (:func:`refined_lever`); B carries the information:
    it is the speed times the lean, 0 at rest or without friction.
    """
    f2 = f[0] * f[0] + f[1] * f[1] + f[2] * f[2]
    if f2 == 0.0 or rho0 <= 0.0:
        return 0.0, 0.0
    c0 = f[1] * tau[2] - f[2] * tau[1]
    c1 = f[2] * tau[0] - f[0] * tau[2]
    c2 = f[0] * tau[1] - f[1] * tau[0]
    a = (v[0] * c0 + v[1] * c1 + v[2] * c2) / f2
    lean2 = (c0 * c0 + c1 * c1 + c2 * c2) / (rho0 * rho0 * f2 * f2)
    c = math.sqrt(max(1.0 - lean2, 0.0))
    b = c * (v[0] * f[0] + v[1] * f[1] + v[2] * f[2]) / math.sqrt(f2)
    return a - rho0 * b, b


@numba.njit(cache=True)
def refined_lever(rho0: float, sums, prior: float, radius: float) -> float:
    """ρ = ρ₀ + ⟨e B⟩ / (P + ⟨B²⟩), clipped to [ρ₀ − δ, r] (δ = r − ρ₀ the sink: the contact is at most twice as
    deep as the ball's law says, and never outside the ball): the prior P weighs ρ₀ until the ball has slid."""
    rho = rho0 + sums[0] / (prior + sums[1])
    return min(max(rho, 2.0 * rho0 - radius), radius)


@numba.njit(cache=True)
def update_held_normal(held, sample, k: float) -> None:
    """d ← normalise(d + k (d_sample − d)) in place, k = g α: the held normal moves toward this sample's.

    An untrusted sample (g = 0) leaves d where it was: the normal is held through an inertial transient,
    and the alignment then turns the tool to a fixed direction, not after a force that follows the tool.
    """
    n2 = 0.0
    for i in range(3):
        held[i] += k * (sample[i] - held[i])
        n2 += held[i] * held[i]
    if n2 > 0.0:
        norm = math.sqrt(n2)
        for i in range(3):
            held[i] /= norm
