"""The friction estimate's maths (docs/thesis_in_code.md, beyond the thesis): the normal force under Coulomb
friction, μ̂ learned while sliding, the friction cone at rest.

The option and its config: :class:`drake_hfp.control.tool_options.FrictionEstimatorConfig`.
"""

import math

import numba
import numpy as np

__all__ = [
    "contact_point_velocity",
    "contact_point_velocity_along",
    "sliding_weight",
    "friction_split",
    "normal_force_estimate",
    "update_friction",
    "friction_belief",
    "normal_within_cone",
]


@numba.njit(cache=True)
def contact_point_velocity(v: np.ndarray, omega: np.ndarray, radius: float) -> np.ndarray:
    """v + ω × (r·z): velocity of the ball's contact point, r along the force axis z (frame F).

    A tool that turns about the ball centre slides its contact point by ω × r
    even when the centre stands still; friction acts against that slip.
    """
    return np.array([v[0] + radius * omega[1], v[1] - radius * omega[0], v[2]])


@numba.njit(cache=True)
def contact_point_velocity_along(v: np.ndarray, omega: np.ndarray, radius: float, d: np.ndarray) -> np.ndarray:
    """v + ω × (r·d): velocity of the ball's contact point, d the unit push direction (toward the surface).

    The contact point is where the ball meets the surface, r along the inward normal, not along the tool
    axis: while the tool is still turning onto the normal (after an impact, 20° off, at 2 rad/s) r·z would
    give the slip a component into the surface of r |ω| sin 20° (7 mm/s), read as a friction part.
    """
    return np.array(
        [
            v[0] + radius * (omega[1] * d[2] - omega[2] * d[1]),
            v[1] + radius * (omega[2] * d[0] - omega[0] * d[2]),
            v[2] + radius * (omega[0] * d[1] - omega[1] * d[0]),
        ]
    )


@numba.njit(cache=True)
def sliding_weight(v: np.ndarray, axis: np.ndarray, half_speed: float, max_tilt_deg: float) -> float:
    """How much the motion looks like sliding: speed weight |v|²/(|v|² + v_half²) times the tangency ramp.

    Tangency: the angle β of v out of the plane normal to the force axis
    (the tool stands on the estimated normal); 1 for β ≤ β_max/2, 0 for
    β ≥ β_max, linear between (β_max = ``max_tilt_deg``, v_half = ``half_speed``,
    the :class:`FrictionEstimatorConfig` fields).
    """
    speed2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    if speed2 == 0.0:
        return 0.0
    along = abs(v[0] * axis[0] + v[1] * axis[1] + v[2] * axis[2]) / math.sqrt(speed2)
    beta = math.degrees(math.asin(min(1.0, along)))
    tangency = min(1.0, max(0.0, 2.0 * (max_tilt_deg - beta) / max_tilt_deg))
    return speed2 / (speed2 + half_speed * half_speed) * tangency


@numba.njit(cache=True)
def friction_split(f: np.ndarray, v: np.ndarray, max_friction: float) -> tuple[float, float]:
    """(a_f, |f_⊥|): the friction part of f along v̂ and the rest's norm (f, v in one frame).

    f = a v̂ + f_⊥; a_f = clip(a, −μ_max |f_⊥|, 0): friction opposes the motion and lies in the cone.
    (0, |f|) for v = 0.
    """
    speed2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    if speed2 == 0.0:
        return 0.0, math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    speed = math.sqrt(speed2)
    u0, u1, u2 = v[0] / speed, v[1] / speed, v[2] / speed
    a = f[0] * u0 + f[1] * u1 + f[2] * u2
    p0, p1, p2 = f[0] - a * u0, f[1] - a * u1, f[2] - a * u2
    perp = math.sqrt(p0 * p0 + p1 * p1 + p2 * p2)
    return min(0.0, max(a, -max_friction * perp)), perp


@numba.njit(cache=True)
def normal_force_estimate(f: np.ndarray, v: np.ndarray, weight: float, max_friction: float) -> np.ndarray:
    """f without its friction part along the sliding direction (f, v in one frame).

    A sliding contact moves along the surface, so the tool velocity v is
    tangent and Coulomb friction is f_t = −μN v̂: split f = a v̂ + f_⊥, take
    the friction part a_f = clip(a, −μ_max |f_⊥|, 0) (friction opposes the
    motion and lies in the cone, :func:`friction_split`) and return
    f_n = f − w a_f v̂ with w the :func:`sliding_weight` (times the
    :func:`friction_belief`). For f = N n − μN v̂ with v ⟂ n this is N n
    (w → 1). At rest nothing is removed (the direction of static friction is
    unknown), nor during an approach or an impact (v along the force axis).
    v is the velocity of the contact point (:func:`contact_point_velocity`).
    """
    speed2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    if speed2 == 0.0 or weight == 0.0:
        return f.copy()
    speed = math.sqrt(speed2)
    a_friction, _ = friction_split(f, v, max_friction)
    k = weight * a_friction / speed
    return np.array([f[0] - k * v[0], f[1] - k * v[1], f[2] - k * v[2]])


@numba.njit(cache=True)
def update_friction(mu: float, f: np.ndarray, v: np.ndarray, weight: float, max_friction: float, gain: float) -> float:
    """μ̂ ← μ̂ + w g (r − μ̂), r = −a / |f_⊥| clipped to ±μ_max: the friction coefficient read while sliding.

    f = a v̂ + f_⊥ (:func:`friction_split` before its clip); w the weight of the sample (μ̂ holds at
    rest), g = 1 − e^(−T/τ) per period. r is signed: Coulomb friction always opposes the motion (r = μ),
    while a velocity that is not quite tangent (the compliant ball sinks deeper where the surface curves
    one way and less where it curves the other, at 10–20 % of the sliding speed on the waves' crests)
    reads as ± v_n/v_t and averages out on a frictionless surface instead of adding up.
    """
    speed2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    if weight <= 0.0 or speed2 == 0.0:
        return mu
    speed = math.sqrt(speed2)
    a = (f[0] * v[0] + f[1] * v[1] + f[2] * v[2]) / speed
    perp2 = max(0.0, f[0] * f[0] + f[1] * f[1] + f[2] * f[2] - a * a)
    if perp2 == 0.0:
        return mu
    ratio = min(max_friction, max(-max_friction, -a / math.sqrt(perp2)))
    return mu + weight * gain * (ratio - mu)


@numba.njit(cache=True)
def friction_belief(mu: float, min_friction: float) -> float:
    """How much the learned μ̂ is believed: 0 up to ``min_friction``, 1 from twice it, linear between."""
    if min_friction <= 0.0:
        return 1.0 if mu > 0.0 else 0.0
    return min(1.0, max(0.0, (mu - min_friction) / min_friction))


@numba.njit(cache=True)
def normal_within_cone(n: np.ndarray, d: np.ndarray, tan_half: float) -> np.ndarray:
    """n turned toward d just enough that d is within the cone of half-angle atan(tan_half) around it.

    Static friction holds the force anywhere within the friction cone about the normal, so at rest the
    sensed direction d says only that the normal is within atan μ of d: a normal estimate n that is keeps
    (no turn), one that is not is turned toward d (great circle) until it is on the cone. Unit vectors in
    one frame; ``tan_half`` = 0 returns d itself.
    """
    if tan_half <= 0.0:
        return d.copy()
    c = min(1.0, max(-1.0, n[0] * d[0] + n[1] * d[1] + n[2] * d[2]))
    angle = math.acos(c)
    half = math.atan(tan_half)
    if angle <= half:
        return n.copy()
    s = math.sin(angle)
    if s < 1e-12:
        return d.copy()
    a, b = math.sin(half) / s, math.sin(angle - half) / s  # slerp n → d by angle − half
    return np.array([a * n[0] + b * d[0], a * n[1] + b * d[1], a * n[2] + b * d[2]])
