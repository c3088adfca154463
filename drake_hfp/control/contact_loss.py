"""The contact loss's maths (docs/contact_loss.md): the tool's inertial force, the evidence filter, the
count of weak samples, the bounded search.

The tool load beyond the sensor, read from the controller's model: :func:`drake_hfp.control.tool_load.tool_load`.
"""

import math

import numba
import numpy as np

from drake_hfp.control.alignment import alignment_error
from drake_hfp.control.hybrid import CONTACT, LOST, count_impacts
from drake_hfp.control.linalg import mul3, mul3t
from drake_hfp.control.vectors import P, U, W, X
from drake_hfp.control.wrench_normal import inertial_moment_into

__all__ = [
    "filter_coefficient",
    "inertial_force_into",
    "low_pass_into",
    "count_weak",
    "search_advance",
    "update_contact_loss",
    "contact_evidence",
    "record_inertial_force",
    "measure_inertia",
    "weak_force_nu",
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


@numba.njit(cache=True)
def update_contact_loss(p, x, evidence, p_TC, R_TF, dt) -> bool:
    """CONTACT → LOST on weak contact evidence; LOST → CONTACT when it is strong again on a facing surface (True then).

    ``evidence`` is |f̂|, the low-passed contact-force estimate (:func:`contact_evidence`). Weak samples
    (|f̂| < the loss threshold) count up, others down (:func:`~drake_hfp.control.contact_loss.count_weak`);
    at ``samples`` the loss is declared (:func:`_declare_loss`: it opens a loss episode, or goes on with
    the open one). Contact is regained after ``impact.samples`` samples with |f̂| over the impact threshold
    (hysteresis), if :func:`_regain_admitted`; otherwise the tool backs off and holds (:func:`_hold_off`),
    and nothing is regained for the rest of the run. ``close_time`` in contact closes the episode
    (:func:`_advance_episode`).
    """
    if dt <= 0:
        return False
    if x[X.MODE] == CONTACT:
        _advance_episode(p, x, dt)
        x[X.LOSSES], lost = count_weak(x[X.LOSSES], evidence < p[P.LOSS_F], p[P.LOSS_N])
        if lost:
            _declare_loss(x, p_TC, R_TF)
        return False
    if x[X.HELD] > 0.0:
        return False
    if count_impacts(x, evidence, p[P.IMPACT_F], p[P.IMPACT_N]):
        if _regain_admitted(p, x, R_TF):
            x[X.MODE], x[X.LOSSES] = CONTACT, 0.0
            x[X.REGAINS] += 1.0
            x[X.EPISODE_CONTACT] = 0.0
            return True
        _hold_off(x, p_TC)
    return False


@numba.njit(cache=True)
def _declare_loss(x, p_TC, R_TF) -> None:
    """Mode 2 and the search's origin: a new episode starts at the pose of the loss with the force axis of
    that moment and nothing searched; a loss in the open episode goes on from the distance already searched
    along the episode's axis (the origin moved so that the search's target is the present position)."""
    x[X.MODE], x[X.IMPACTS] = LOST, 0.0
    if x[X.EPISODE] == 0.0:
        x[X.EPISODE], x[X.REGAINS], x[X.SEARCH] = 1.0, 0.0, 0.0
        for i in range(3):
            x[X.LOSS_P][i], x[X.LOSS_AXIS][i] = p_TC[i], R_TF[i, 2]
        return
    for i in range(3):
        x[X.LOSS_P][i] = p_TC[i] - x[X.SEARCH] * x[X.LOSS_AXIS][i]


@numba.njit(cache=True)
def _regain_admitted(p, x, R_TF) -> bool:
    """A regain counts when the push −f̂ (in T) is within the largest angle of the episode's axis and the
    episode has had fewer than ``max_regains`` regains."""
    if x[X.REGAINS] >= p[P.LOSS_REGAINS]:
        return False
    f_T = mul3(R_TF, x[X.F_CONTACT], np.empty(3))
    norm = math.sqrt(f_T[0] * f_T[0] + f_T[1] * f_T[1] + f_T[2] * f_T[2])
    axis = x[X.LOSS_AXIS]
    push = -(f_T[0] * axis[0] + f_T[1] * axis[1] + f_T[2] * axis[2])  # −f̂ · a
    return norm > 0.0 and push >= p[P.LOSS_COS] * norm


@numba.njit(cache=True)
def _hold_off(x, p_TC) -> None:
    """A refused regain: the search restarts at the present position, toward the back-off behind it, then holds."""
    x[X.HELD], x[X.IMPACTS], x[X.SEARCH] = 1.0, 0.0, 0.0
    for i in range(3):
        x[X.LOSS_P][i] = p_TC[i]


@numba.njit(cache=True)
def _advance_episode(p, x, dt) -> None:
    """In contact: the open episode's time in contact since its last regain; at ``close_time`` it closes."""
    if x[X.EPISODE] == 0.0:
        return
    x[X.EPISODE_CONTACT] += dt
    if x[X.EPISODE_CONTACT] >= p[P.LOSS_CLOSE] - 0.5 * dt:
        x[X.EPISODE], x[X.REGAINS], x[X.EPISODE_CONTACT] = 0.0, 0.0, 0.0


@numba.njit(cache=True)
def contact_evidence(p, x, wrench, dt, restart) -> float:
    """|f̂|: the contact-force estimate f + m a_cm, low-passed (docs/contact_loss.md), updated in place.

    f is the sensed force, m a_cm the tool's own inertial force predicted two updates ago (the sensor
    reading used now was taken under the torque of that update). ``restart`` (the impact switch) sets the
    filter to the present estimate, so the first samples of a contact are not weak by the filter's lag.
    """
    f_f, inertial = x[X.F_CONTACT], x[X.INERTIAL]
    est = np.empty(3)
    for i in range(3):
        est[i] = wrench[i] + inertial[i]
    if restart:
        return low_pass_into(f_f, est, 1.0)
    if dt > 0:
        return low_pass_into(f_f, est, p[P.LOSS_ALPHA])
    return low_pass_into(f_f, est, 0.0)


@numba.njit(cache=True)
def record_inertial_force(p, x, hdot, nu, dt) -> None:
    """Shifts the inertial-force history and records m a_cm for this update's ν (in F)."""
    if dt <= 0:
        return
    inertial = x[X.INERTIAL]
    for i in range(3):
        inertial[i] = inertial[3 + i]
    inertial_force_into(p[P.LOAD_M], p[P.LOAD_R], hdot[:3], hdot[3:], nu[:3], nu[3:], inertial[3:])


@numba.njit(cache=True)
def measure_inertia(p, x, hdot, dt) -> None:
    """The tool's inertial force m a_cm and moment about C (``x[X.MEASURED_INERTIA]``, in F) from its measured
    acceleration: the change of the twist ḣ since the last update over the period (the derivative of its
    tool-frame components, as ν), :func:`inertial_force_into` and
    :func:`~drake_hfp.control.wrench_normal.inertial_moment_into`. The wrench normal's correction: a tool
    held by static friction does not do the acceleration it is commanded, so the prediction from ν would
    put a moment on the reading that is not there. 0 at the first update."""
    prev, out = x[X.HDOT_PREV], x[X.MEASURED_INERTIA]
    if dt <= 0:
        return
    if np.any(prev != 0.0):
        accel = np.empty(6)
        for i in range(6):
            accel[i] = (hdot[i] - prev[i]) / dt
        inertial_force_into(p[P.LOAD_M], p[P.LOAD_R], hdot[:3], hdot[3:], accel[:3], accel[3:], out[:3])
        inertial_moment_into(out[:3], p[P.LOAD_R], p[P.LOAD_I].reshape((3, 3)), hdot[3:], accel[3:], out[3:])
    for i in range(6):
        prev[i] = hdot[i]


@numba.njit(cache=True)
def weak_force_nu(p, u, x, w, evidence, p_TC, R_TF, nu) -> None:
    """Overwrites ν where the force is too weak to steer by (in place): the frozen alignment, the search.

    In contact with |f̂| under the loss threshold the tilt only damps its rate (ν_tilt = −Kv ω) and the
    feed-forward's filter restarts when the force is back. After a declared loss (mode 2) the tool holds
    the pose of the loss and moves along the force axis a of the episode's first loss at most ``search_distance`` D
    in the episode, at the approach speed, then holds there; while no push is asked for (f_des under the loss threshold,
    a lift-off) it backs away instead, to −D (s moves toward ±D, :func:`search_advance`); after a refused
    regain (:func:`_hold_off`) toward the back-off −``backoff_distance`` from where the regain was:
    ν_xyz = (kv²/4) e + kv (ṡ a − ḣ) toward p_loss + s a (critically damped, so the speed along a stays
    under the approach speed), and the tilt holds a (:func:`alignment_error`).
    The roll keeps following the trajectory.
    """
    hdot = w[W.V]
    kv_al = p[P.AL_KV]
    if x[X.MODE] == CONTACT:
        if evidence < p[P.LOSS_F]:
            nu[3], nu[4] = -kv_al * hdot[3], -kv_al * hdot[4]
            x[X.NORMAL] = 0.0
        return
    if x[X.MODE] != LOST:
        return
    speed = min(p[P.LOSS_SPEED], p[P.APP_SPEED]) if p[P.APP] > 0.0 else p[P.LOSS_SPEED]
    goal = p[P.LOSS_SEARCH] if u[U.F_DES] >= p[P.LOSS_F] else -p[P.LOSS_SEARCH]  # search, or lift off
    if x[X.HELD] > 0.0:
        goal = -p[P.LOSS_BACKOFF]  # a refused regain: back off, then hold
    s, rate = search_advance(x[X.SEARCH], speed, u[U.DT], goal)
    x[X.SEARCH] = s
    axis_T, target = x[X.LOSS_AXIS], np.empty(3)
    for i in range(3):
        target[i] = x[X.LOSS_P][i] + s * axis_T[i] - p_TC[i]
    e, axis = mul3t(R_TF, target, np.empty(3)), mul3t(R_TF, axis_T, np.empty(3))
    kv = p[P.LOSS_KV]
    for i in range(3):  # critically damped: Kp = Kv² / 4
        nu[i] = 0.25 * kv * kv * e[i] + kv * (rate * axis[i] - hdot[i])
    tilt = alignment_error(-axis, 0.0)
    nu[3] = p[P.AL_KP] * tilt[0] - kv_al * hdot[3]
    nu[4] = p[P.AL_KP] * tilt[1] - kv_al * hdot[4]
