"""Surface following and the alignment feed-forward's maths (docs/surface_following.md derives both).

The options and their config: :mod:`drake_hfp.control.surface_config`. Vectors are in the force
frame F (the tool frame C when the force axis is tool z).
"""

import math

import numba
import numpy as np

__all__ = [
    "project_along",
    "regularised_inverse",
    "project_scaled",
    "follow_surface",
    "projected_rate_damping",
    "normal_filter_coefficients",
    "update_normal_filter",
    "normal_rate",
    "without_roll",
    "scaled_roll",
    "roll_keep",
    "force_weight",
]


@numba.njit(cache=True)
def project_along(w: np.ndarray, u: np.ndarray, uz: float) -> np.ndarray:
    """w − (w_z / u_z) u: w moved along u onto the plane z = 0 (3-vectors in F)."""
    return project_scaled(w, u, 1.0 / uz)


@numba.njit(cache=True)
def regularised_inverse(uz: float, c: float) -> tuple[float, float]:
    """(u_z / max(u_z², c²), its derivative in u_z): 1/u_z for |u_z| ≥ c, u_z / c² below (continuous, 0 at 0)."""
    if uz * uz >= c * c:
        return 1.0 / uz, -1.0 / (uz * uz)
    return uz / (c * c), 1.0 / (c * c)


@numba.njit(cache=True)
def project_scaled(w: np.ndarray, u: np.ndarray, inv: float) -> np.ndarray:
    """w − w_z · inv · u (inv the :func:`regularised_inverse` of u_z; 3-vectors in F)."""
    s = w[2] * inv
    return np.array([w[0] - s * u[0], w[1] - s * u[1], w[2] - s * u[2]])


@numba.njit(cache=True)
def follow_surface(
    e: np.ndarray, hdot_des: np.ndarray, hddot_des: np.ndarray, u: np.ndarray, omega: np.ndarray, cos_min: float
) -> None:
    """Projects the translational error and desired rates along u onto the plane normal to the force axis.

    Departs from eq. 4.3.2 in its unconstrained directions (see the module docstring):
    e* = P e, ḣ* = P ḣ_d, ḧ* = d/dt(P ḣ_d) = P ḧ_d − ḣ_d,z (ι u̇ + ι' u̇_z u), with P w = w − w_z ι u,
    ι = u_z / max(u_z², c²) (:func:`regularised_inverse`, c = cos_min: 1/u_z up to the largest tilt, then
    smoothly to 0 at u_z = 0), ι' = dι/du_z and u̇ = −ω × u (u is fixed in T, F turns at ω, both in F).
    The 6-vectors' first three entries are replaced in place.

    Args:
        e, hdot_des, hddot_des: (6,) pose error and desired rates in F (ToolSpaceTerms).
        u: (3,) unit approach axis expressed in F.
        omega: (3,) angular velocity of F in T, expressed in F.
        cos_min: cos of the largest tilt of the force axis from u that is followed.
    """
    inv, dinv = regularised_inverse(u[2], cos_min)
    u_dot = np.array(
        [omega[2] * u[1] - omega[1] * u[2], omega[0] * u[2] - omega[2] * u[0], omega[1] * u[0] - omega[0] * u[1]]
    )  # −ω × u
    wz = hdot_des[2]
    ddot = project_scaled(hddot_des[:3], u, inv)
    ddot -= wz * inv * u_dot + (wz * dinv * u_dot[2]) * u
    e[:3] = project_scaled(e[:3], u, inv)
    hdot_des[:3] = project_scaled(hdot_des[:3], u, inv)
    hddot_des[:3] = ddot


@numba.njit(cache=True)
def projected_rate_damping(
    nu: np.ndarray, hdot: np.ndarray, u: np.ndarray, kv_x: float, kv_y: float, cos_min: float
) -> None:
    """ν_x,y += Kv (ḣ − P ḣ)_x,y = Kv ḣ_z ι u_x,y: the x–y damping acts on the rate of e*, P(ḣ* − ḣ).

    Eq. 4.3.2's damping Kv (ḣ_d − ḣ) with the projected ḣ* but the actual ḣ unprojected would damp the
    tool's motion along the approach axis too: moving along u at speed s (P u = 0, a re-approach along a
    tilted axis) gives −Kv s u_x,y, a steady lag (Kv/Kp) s tan θ. Projecting ḣ as the error is removes it.
    ``nu`` (6,) in place, ``hdot`` (6,) the tool twist in F, ``u`` the approach axis in F.
    """
    inv, _ = regularised_inverse(u[2], cos_min)
    s = hdot[2] * inv
    nu[0] += kv_x * s * u[0]
    nu[1] += kv_y * s * u[1]


def normal_filter_coefficients(bandwidth: float, dt: float) -> tuple[float, float, float, float, float, float]:
    """(a11, a12, a21, a22, b1, b2): the exact zero-order-hold step of d̈_f = ω_f² (d − d_f) − 2 ω_f ḋ_f.

    With E = e^(−ω_f dt): [d_f; ḋ_f] ← A [d_f; ḋ_f] + b d, A = E [[1 + ω_f dt, dt], [−ω_f² dt, 1 − ω_f dt]],
    b = (1 − E (1 + ω_f dt), ω_f² dt E) (the matrix exponential of the critically damped pair).
    """
    w, E = bandwidth, math.exp(-bandwidth * dt)
    return (E * (1.0 + w * dt), E * dt, -E * w * w * dt, E * (1.0 - w * dt), 1.0 - E * (1.0 + w * dt), E * w * w * dt)


@numba.njit(cache=True)
def update_normal_filter(d_f: np.ndarray, d_rate: np.ndarray, d: np.ndarray, coefficients) -> None:
    """One period of the direction filter (:func:`normal_filter_coefficients`), in place, per component."""
    a11, a12, a21, a22, b1, b2 = coefficients
    for i in range(3):
        x, xd = d_f[i], d_rate[i]
        d_f[i] = a11 * x + a12 * xd + b1 * d[i]
        d_rate[i] = a21 * x + a22 * xd + b2 * d[i]


@numba.njit(cache=True)
def normal_rate(d_f: np.ndarray, d_rate: np.ndarray, max_rate: float) -> np.ndarray:
    """ω_n = d_f × ḋ_f / |d_f|²: the angular velocity of the filtered direction, its norm clipped to max_rate."""
    n2 = d_f[0] * d_f[0] + d_f[1] * d_f[1] + d_f[2] * d_f[2]
    if n2 == 0.0:
        return np.zeros(3)
    w = (
        np.array(
            [
                d_f[1] * d_rate[2] - d_f[2] * d_rate[1],
                d_f[2] * d_rate[0] - d_f[0] * d_rate[2],
                d_f[0] * d_rate[1] - d_f[1] * d_rate[0],
            ]
        )
        / n2
    )
    norm = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    return w * (max_rate / norm) if norm > max_rate else w


@numba.njit(cache=True)
def without_roll(w: np.ndarray, vx: float, vy: float, v2: float) -> np.ndarray:
    """w without its component along the sliding direction (vx, vy, 0) (all in F; v2 = vx² + vy²).

    With friction, a tool rolling about the sliding direction at ω makes the ball's contact point slip
    sideways at ω r, which turns the sensed friction, and so the sensed force direction, by μ ω r / v the
    same way: fed forward, that roll rate adds Kv μ r / v times the roll acceleration to the tilt loop,
    positive feedback that destabilises it below a sliding speed of Kv μ r (6 cm/s for μ = 0.3, r = 1 cm,
    Kv = 20 1/s; measured). :func:`roll_keep` says how much of the roll rate can be fed forward.
    """
    return scaled_roll(w, vx, vy, v2, 0.0)


@numba.njit(cache=True)
def scaled_roll(w: np.ndarray, vx: float, vy: float, v2: float, keep: float) -> np.ndarray:
    """w with its component along the sliding direction (vx, vy, 0) scaled by ``keep`` (all in F)."""
    if v2 <= 0.0 or keep == 1.0:
        return w
    k = (1.0 - keep) * (w[0] * vx + w[1] * vy) / v2
    return np.array([w[0] - k * vx, w[1] - k * vy, w[2]])


@numba.njit(cache=True)
def roll_keep(speed: float, mu: float, kv: float, radius: float) -> float:
    """min(1, v / (2 Kv μ r)): the share of the roll rate fed forward at friction μ (1 without friction).

    Fed forward with weight k, the friction's roll coupling (:func:`without_roll`) adds k Kv μ r / v times
    the roll acceleration to the tilt loop; k ≤ v / (2 Kv μ r) keeps that at most half the loop's own.
    """
    limit = 2.0 * kv * mu * radius
    if limit <= speed:
        return 1.0
    return speed / limit


@numba.njit(cache=True)
def force_weight(norm: float, gate: float, full: float) -> float:
    """Smooth step of |f| from the gate (0) to ``full`` (1): s = x² (3 − 2x), x = (|f| − gate)/(full − gate).

    The direction −f/|f| carries the sensor noise divided by |f|; near the gate the filter's rate noise is
    1.6 rad/s at the noise study's largest level, so the feed-forward is faded in with the force.
    """
    if norm >= full:
        return 1.0
    if norm <= gate:
        return 0.0
    x = (norm - gate) / (full - gate)
    return x * x * (3.0 - 2.0 * x)
