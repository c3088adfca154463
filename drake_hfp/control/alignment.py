"""The tool hybrid's alignment: the error of eq. 4.4.8, the loop on it, the tilt-rate governor, and the
surface normal's estimate and feed-forward (docs/surface_following.md).
"""

import math

import numba
import numpy as np

from drake_hfp.control.friction import friction_belief, normal_within_cone
from drake_hfp.control.hybrid import CONTACT
from drake_hfp.control.linalg import damped_solve_into, damped_wide_solve_into, mul3, mul3t, rotate_pairs_into
from drake_hfp.control.surface import force_weight, normal_rate, roll_keep, scaled_roll, update_normal_filter
from drake_hfp.control.vectors import P, W, X

__all__ = [
    "alignment_error",
    "contact_direction",
    "update_normal_estimate",
    "alignment_nu",
    "tilt_rate_limit",
    "GOVERNOR_ONSET",
    "Z_AXIS",
]


@numba.njit(cache=True)
def alignment_error(f_C: np.ndarray, min_force: float) -> np.ndarray:
    """Rotation vector (in C) that turns tool z onto the push direction −f_C/|f_C| (§4.3).

    f_C is the environment's force on the tool; the tool pushes along −f_C,
    so aligning z with −f_C puts the whole contact force on the controlled
    axis. Only its x, y components are non-zero. Zero when |f_C| < min_force.
    """
    norm = math.sqrt(f_C[0] ** 2 + f_C[1] ** 2 + f_C[2] ** 2)
    if norm < min_force:
        return np.zeros(3)
    d0, d1, d2 = -f_C[0] / norm, -f_C[1] / norm, -f_C[2] / norm
    s = math.hypot(d0, d1)  # |z × d|
    angle = math.atan2(s, d2)
    if s < 1e-12:
        return np.zeros(3) if d2 > 0 else np.array([math.pi, 0.0, 0.0])
    return np.array([-d1 / s * angle, d0 / s * angle, 0.0])


@numba.njit(cache=True)
def contact_direction(p, x, f, R_TF) -> np.ndarray:
    """Where the contact point is from the ball centre (unit, in F): the normal estimate, else −f/|f|, else z."""
    n = x[X.NORMAL_ESTIMATE]
    if x[X.MODE] == CONTACT and not (n[0] == 0.0 and n[1] == 0.0 and n[2] == 0.0):
        return mul3t(R_TF, n, np.empty(3))
    norm = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    if norm < p[P.LOSS_F]:
        return Z_AXIS
    return -f / norm


@numba.njit(cache=True)
def update_normal_estimate(p, x, f, f_n, weight, tan_cone, R_TF, reset) -> None:
    """The push direction (in T) the alignment turns to: the estimate's while sliding, held at rest.

    n ← normalise((1 − w) n_cone + w d_n): d_n the direction of the normal-force estimate, n_cone the
    last estimate turned just enough that the sensed direction lies within the friction cone atan μ̂
    around it (:func:`~drake_hfp.control.friction.normal_within_cone`; static friction at
    rest holds the force anywhere in the cone), w = w_s⁴ of the sliding weight w_s: the velocity's
    direction is that of the slip only while the ball clearly slides (at a few mm/s it carries the
    penetration rate and the tool's wobble). Restarts at d_n at the switch and on re-contact; holds
    below the loss threshold.
    """
    norm = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    norm_n = math.sqrt(f_n[0] * f_n[0] + f_n[1] * f_n[1] + f_n[2] * f_n[2])
    if norm < p[P.LOSS_F] or norm_n == 0.0:
        return
    d_n = mul3(R_TF, -f_n / norm_n, np.empty(3))
    n = x[X.NORMAL_ESTIMATE]
    if reset or (n[0] == 0.0 and n[1] == 0.0 and n[2] == 0.0):
        n[:] = d_n
        return
    cone = normal_within_cone(n, mul3(R_TF, -f / norm, np.empty(3)), tan_cone)
    m = (1.0 - weight) * cone + weight * d_n
    n[:] = m / math.sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2])


@numba.njit(cache=True)
def _alignment_force(p, x, f, R_TF) -> np.ndarray:
    """The force the alignment turns tool z against: f, or |f| along the normal estimate with the wrench
    normal or once friction is believed."""
    if p[P.WN] <= 0.0 and (p[P.EST] <= 0.0 or friction_belief(x[X.FRICTION], p[P.EST_MIN]) <= 0.0):
        return f
    n = x[X.NORMAL_ESTIMATE]
    if n[0] == 0.0 and n[1] == 0.0 and n[2] == 0.0:
        return f
    norm = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    return -norm * mul3t(R_TF, n, np.empty(3))


@numba.njit(cache=True)
def alignment_nu(p, x, w, f, R_TF, dt, reset, qdot, nu) -> None:
    """ν_rx,ry = Kp e_align + Kv (ω_ff − ω) (§4.3 alignment; ω_ff = 0 without the feed-forward).

    Past the tilt rate limit ω_max (``alignment.max_rate``, or derived from the arm's n joints' speed
    limits and its present joint rates q̇: :func:`tilt_rate_limit`), the tilt is braked back to it
    (:func:`_tilt_rate_governor`).

    e_align turns tool z toward f, or toward the normal estimate once friction is believed
    (:func:`_alignment_force`); ω_ff: :func:`_alignment_feedforward`.
    """
    hdot = w[W.V]
    e_align = alignment_error(_alignment_force(p, x, f, R_TF), p[P.LOSS_F])
    r0, r1 = 0.0, 0.0
    if p[P.FF] > 0.0:
        r0, r1 = _alignment_feedforward(p, x, w, f, R_TF, dt, reset)
    kp, kv = p[P.AL_KP], p[P.AL_KV]
    nu[3] = kp * e_align[0] + kv * (r0 - hdot[3])
    nu[4] = kp * e_align[1] + kv * (r1 - hdot[4])
    _tilt_rate_governor(tilt_rate_limit(p, w, qdot), kv, hdot, nu)


#: Where the tilt-rate governor starts, as a fraction of the rate limit (docs/beyond_the_thesis.md).
GOVERNOR_ONSET = 0.95


@numba.njit(cache=True)
def tilt_rate_limit(p, w, qdot) -> float:
    """ω_max for the present tilt direction: the fixed limit, or the smaller of it and the joints' own.

    A tilt about the ball centre C moves every joint, not only the wrist: the joint rates of a unit tilt
    rate û (the tool's present tilt direction, in F) are s = 𝔍* (0, û) (the law's damped inverse, in C),
    and the rest of the motion takes q̇ − r s of the joint rates q̇ (r = |ω| the tilt rate). Joint i stays
    within its allowance aᵢ (``AL_JLIM``: ``joint_speed_factor`` × its speed limit) for tilt rates up to
    (aᵢ − |q̇ᵢ − r sᵢ|) / |sᵢ|: ω_max = min(``AL_WMAX``, minᵢ of that, 0 at least). Near a rim or a convex
    edge the shoulder and elbow carry the tilt's wrist motion about the ball and reach their limits
    first. With no joint allowance (``AL_JLIM`` 0: ``max_rate`` given) or no tilt, ``AL_WMAX``.
    """
    w_max = p[P.AL_WMAX]
    jlim = p[P.AL_JLIM]
    hdot = w[W.V]
    rate = math.sqrt(hdot[3] * hdot[3] + hdot[4] * hdot[4])
    if jlim[0] <= 0.0 or rate == 0.0:
        return w_max
    n = qdot.shape[0]
    h = w[W.TILT_H]
    h[:] = 0.0
    h[3], h[4] = hdot[3] / rate, hdot[4] / rate
    if p[P.HAS_RCF] > 0.0:
        tmp = w[W.TO_F]
        rotate_pairs_into(p[P.RCF].reshape((3, 3)), h, tmp)
        h[:] = tmp
    s = w[W.TILT_Q][:n]
    J = w[W.J][: 6 * n].reshape((6, n))
    A, LU, y = w[W.DLS_A].reshape((6, 6)), w[W.DLS_LU].reshape((6, 6)), w[W.DLS_Y]
    if n == 6:
        damped_solve_into(J, h, p[P.DLS_W0], p[P.DLS_LMAX], s, A, LU, y)
    else:
        damped_wide_solve_into(J, h, p[P.DLS_W0], p[P.DLS_LMAX], s, A, LU, y)
    for i in range(n):
        room = max(jlim[i] - abs(qdot[i] - rate * s[i]), 0.0)
        if abs(s[i]) * w_max > room:
            w_max = room / abs(s[i])
    return w_max


@numba.njit(cache=True)
def _tilt_rate_governor(w_max, kv, hdot, nu) -> None:
    """Near and past the tilt rate limit ω_max, the tilt's acceleration along ω is capped so the rate cannot pass it.

    ω = (ω_x, ω_y) the tool's tilt rate, r = |ω|, r₀ = :data:`GOVERNOR_ONSET` ω_max. For r > r₀ the part of ν
    along ω̂ is replaced by the smaller of itself and the cap Kv (ω_max − r)(ω_max − r₀)/(r − r₀), which is
    unbounded at r₀, 0 at ω_max and a brake above it: continuous in r, so the loop does not chatter at the
    limit. Below r₀ (or with ω_max = 0) ν is untouched.
    """
    w0, w1 = hdot[3], hdot[4]
    rate = math.sqrt(w0 * w0 + w1 * w1)
    onset = GOVERNOR_ONSET * w_max
    if w_max <= 0.0 or rate <= onset:
        return
    u0, u1 = w0 / rate, w1 / rate
    along = nu[3] * u0 + nu[4] * u1
    cap = kv * (w_max - rate) * (w_max - onset) / (rate - onset)
    if along > cap:
        nu[3] += (cap - along) * u0
        nu[4] += (cap - along) * u1


@numba.njit(cache=True)
def _alignment_feedforward(p, x, w, f, R_TF, dt, reset) -> tuple[float, float]:
    """ω_ff = w_v w_f ω_n (x, y in F): the alignment feed-forward (beyond §4.3, docs/surface_following.md).

    ω_n is the rate of the *sensed* force direction, or with the wrench normal of f, the force along it
    (:func:`_normal_feedforward`), weighted by the sliding
    speed w_v = |v|⁴/(|v|⁴ + v½⁴) and by the force w_f (a smooth step from the loss threshold to
    ``feedforward_full_force``, :func:`~drake_hfp.control.surface.force_weight`); with the friction
    estimate on, its roll part about the sliding direction is scaled by
    :func:`~drake_hfp.control.surface.roll_keep` for the friction of :func:`_roll_friction`.
    """
    hdot = w[W.V]
    v2 = hdot[0] * hdot[0] + hdot[1] * hdot[1]
    vh2 = p[P.FF_VHALF] * p[P.FF_VHALF]
    sensed = w[W.WRENCH][:3]
    weight = (
        v2
        * v2
        / (v2 * v2 + vh2 * vh2)
        * force_weight(math.sqrt(sensed[0] ** 2 + sensed[1] ** 2 + sensed[2] ** 2), p[P.LOSS_F], p[P.FF_FULL])
    )
    rate = _normal_feedforward(p, x, f if p[P.WN] > 0.0 else sensed, R_TF, dt, reset) * weight
    if p[P.EST] > 0.0 and p[P.WN] <= 0.0:
        rate = scaled_roll(
            rate, hdot[0], hdot[1], v2, roll_keep(math.sqrt(v2), _roll_friction(p, x), p[P.AL_KV], p[P.EST_R])
        )
    return rate[0], rate[1]


@numba.njit(cache=True)
def _roll_friction(p, x) -> float:
    """The friction the roll feed-forward is scaled for: max(b μ̂, b_now μ_now), b the belief of each.

    μ_now = |a_f|/|f_⊥| times the slip weight, this sample's reading of the friction opposing the
    contact point's slip (:func:`~drake_hfp.control.friction.friction_split`): it is there
    from the first sample of a slide, before μ̂ is learned; on a frictionless surface it reads the
    few hundredths of a not quite tangent velocity.
    """
    now = x[X.FRICTION_READ]
    return max(x[X.FRICTION] * friction_belief(x[X.FRICTION], p[P.EST_MIN]), now * friction_belief(now, p[P.EST_MIN]))


@numba.njit(cache=True)
def _normal_feedforward(p, x, f, R_TF, dt, reset) -> np.ndarray:
    """ω_n in F: the filtered push direction's angular velocity (0 below the loss threshold).

    The filter (state in T) restarts at the measured direction at the switch and when contact is
    regained (``reset``); it advances once per period.
    """
    norm = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    if norm < p[P.LOSS_F]:
        return np.zeros(3)
    push = np.empty(3)
    for i in range(3):
        push[i] = -f[i] / norm
    d = mul3(R_TF, push, np.empty(3))
    d_f, d_rate = x[X.NORMAL], x[X.NORMAL_RATE]
    if reset or (d_f[0] == 0.0 and d_f[1] == 0.0 and d_f[2] == 0.0):
        d_f[:] = d
        d_rate[:] = 0.0
    elif dt > 0:
        c = p[P.FF_COEF]
        update_normal_filter(d_f, d_rate, d, (c[0], c[1], c[2], c[3], c[4], c[5]))
    return mul3t(R_TF, normal_rate(d_f, d_rate, p[P.FF_MAX]), np.empty(3))


Z_AXIS = np.array([0.0, 0.0, 1.0])  # the force axis in the force frame F
