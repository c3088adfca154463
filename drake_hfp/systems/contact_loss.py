"""A contact loss that cannot run away: the tool hybrid's loss test, its bounded search and hold.

docs/contact_loss.md derives what the wrist sensor reads once the ball has left the surface and
why the loss is tested on this estimate. The pieces, used by the compiled step
(:mod:`drake_hfp.systems.control_step`, ``_update_contact_loss`` and the functions beside it):

* :func:`tool_load` — mass m and centre of mass r of everything beyond the sensor weld, from the
  controller's own robot model (never the simulation's plant).
* :func:`inertial_force_into` — the tool's own inertial force m a_cm predicted from the commanded
  acceleration. The gravity-compensated sensor reads f = f_env − m a_cm, so f_env ≈ f + m a_cm.
* :func:`low_pass_into` — the first-order filter of that contact-force estimate (vector, so the
  noise averages out before the magnitude is taken).
* :func:`count_weak` — the up/down count of weak samples that declares the loss.
* :func:`search_advance` — the search's distance along the approach axis: it moves at the
  approach speed to ``search_distance`` (or back to −``search_distance`` while no push is asked
  for: a lift-off), then stays: the tool holds there.
"""

import math

import numba
import numpy as np

__all__ = ["tool_load", "inertial_force_into", "low_pass_into", "count_weak", "search_advance", "filter_coefficient"]


def tool_load(model) -> tuple[float, np.ndarray]:
    """(m, r_C): mass of the bodies beyond the sensor weld (sensor body + tool), kg, and their centre of
    mass from the tool frame C, expressed in C, m — from a controller's own model (mass errors included).

    Args:
        model: a :class:`~drake_hfp.systems.controller_base.ControllerModel`.
    """
    from drake_hfp.systems.ft_sensor import _bodies_beyond

    plant, robot, context = model.plant, model.robot, model.context
    mass, moment = 0.0, np.zeros(3)
    for body in _bodies_beyond(plant, robot.ft_sensor_weld):
        M = body.CalcSpatialInertiaInBodyFrame(context)
        X_CB = plant.CalcRelativeTransform(context, robot.tool_tip, body.body_frame())
        mass += M.get_mass()
        moment += M.get_mass() * (X_CB @ np.asarray(M.get_com(), dtype=float))
    return mass, (moment / mass if mass > 0 else np.zeros(3))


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
