"""The contact loss's maths (docs/contact_loss.md): the tool's inertial force, the evidence filter, the
count of weak samples, the bounded search.

The tool load beyond the sensor, read from the controller's model: :func:`drake_hfp.control.tool_load.tool_load`.
"""

import math

import numba

__all__ = [
    "filter_coefficient",
    "inertial_force_into",
    "low_pass_into",
    "count_weak",
    "search_advance",
]


def filter_coefficient(time_constant: float, period: float) -> float:
    """α of y ← y + α (x − y), the exact sampling of a first-order lag (1 for ``time_constant`` 0: no filter)."""
    return 1.0 if time_constant <= 0 else -math.expm1(-period / time_constant)


@numba.njit(cache=True)
def inertial_force_into(m, r, v, omega, accel, alpha, out) -> None:
    """out ← m a_cm, the force the tool's own motion puts on the sensor (all 3-vectors in one tool frame).

    a_C = accel + ω × v is the acceleration of C (``accel`` the time derivative of the tool-frame
    components of its velocity v, as the step's ν), a_cm = a_C + α × r + ω × (ω × r) that of the
    load's centre of mass at r from C.
    """
    wr0 = omega[1] * r[2] - omega[2] * r[1]
    wr1 = omega[2] * r[0] - omega[0] * r[2]
    wr2 = omega[0] * r[1] - omega[1] * r[0]
    out[0] = m * (
        accel[0]
        + omega[1] * v[2]
        - omega[2] * v[1]
        + alpha[1] * r[2]
        - alpha[2] * r[1]
        + omega[1] * wr2
        - omega[2] * wr1
    )
    out[1] = m * (
        accel[1]
        + omega[2] * v[0]
        - omega[0] * v[2]
        + alpha[2] * r[0]
        - alpha[0] * r[2]
        + omega[2] * wr0
        - omega[0] * wr2
    )
    out[2] = m * (
        accel[2]
        + omega[0] * v[1]
        - omega[1] * v[0]
        + alpha[0] * r[1]
        - alpha[1] * r[0]
        + omega[0] * wr1
        - omega[1] * wr0
    )


@numba.njit(cache=True)
def low_pass_into(y, x, a) -> float:
    """y ← y + a (x − y) per component, in place; returns |y|."""
    n2 = 0.0
    for i in range(3):
        y[i] += a * (x[i] - y[i])
        n2 += y[i] * y[i]
    return math.sqrt(n2)


@numba.njit(cache=True)
def count_weak(count: float, weak: bool, samples: float) -> tuple[float, bool]:
    """(new count, loss declared): weak samples count up, strong ones down (not below 0).

    A single noisy sample above the threshold then delays the loss by two samples instead of
    restarting it; a contact that stays strong keeps the count at 0.
    """
    count = count + 1.0 if weak else max(count - 1.0, 0.0)
    return count, count >= samples


@numba.njit(cache=True)
def search_advance(s: float, speed: float, dt: float, goal: float) -> tuple[float, float]:
    """(s, ṡ) one period on: the distance along the approach moves toward ``goal`` at ``speed``, then stays."""
    if dt <= 0.0:
        return s, 0.0
    s_next = s + min(max(goal - s, -speed * dt), speed * dt)
    return s_next, (s_next - s) / dt
