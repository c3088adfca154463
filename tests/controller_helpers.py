"""Independent reference calculations shared by the controller tests.

Nothing here uses the controllers' own kinematics or the drake_hfp.math.oat /
drake_hfp.math.frames conversions: the tool pose and Jacobian come from the DH
formulas of :mod:`drake_hfp.robots.puma560.kinematics` (checked against Drake in
test_controllers.py), the dynamics from a robot-only plant of our own, the OAT
angles and their rate map are derived here from the convention of docs/conventions.md
(R_TC = Rz(O) Rx(−A) Ry(T) Rx(π)), and time derivatives along a motion are
taken by finite differences.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.analysis import Simulator
from rotations import rot_x, rot_y, rot_z

from drake_hfp.robots.puma560 import kinematics as pk
from drake_hfp.robots.puma560.model import RobotKinematics, make_robot_plant

T_CONTROL = 1e-3  # controller period, s
PI = math.pi

#: Every input port name any of the five controllers may have.
REFERENCE_PORTS = ("q_des", "qdot_des", "qddot_des", "y_des", "ydot_des", "yddot_des", "f_des", "f_des_dot")


# --- rotations -----------------------------------------------------------------


def skew(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def vee(W):
    return np.array([W[2, 1], W[0, 2], W[1, 0]])


def exp_so3(r):
    """Rodrigues: exp([r]×)."""
    r = np.asarray(r, dtype=float)
    theta = float(np.linalg.norm(r))
    if theta == 0.0:
        return np.eye(3)
    K = skew(r / theta)
    return np.eye(3) + math.sin(theta) * K + (1.0 - math.cos(theta)) * K @ K


def log_so3(R):
    """Rotation vector of R (angle < π − 1e-6 assumed)."""
    c = min(1.0, max(-1.0, 0.5 * (np.trace(R) - 1.0)))
    theta = math.acos(c)
    v = 0.5 * vee(R - R.T)
    if theta < 1e-9:
        return v
    return theta / math.sin(theta) * v


def wrap(a):
    return (np.asarray(a, dtype=float) + PI) % (2 * PI) - PI


def R_oat(oat):
    """R_TC(O, A, T) = Rz(O) Rx(−A) Ry(T) Rx(π) (docs/conventions.md), from elementary rotations."""
    o, a, t = (float(x) for x in oat)
    return rot_z(o) @ rot_x(-a) @ rot_y(t) @ rot_x(PI)


def phi_oat(oat):
    """ω = phi_oat(oat)·(Ȯ, Ȧ, Ṫ), differentiating the product of R_oat factor by factor."""
    o, a, _ = (float(x) for x in oat)
    ex, ey, ez = np.eye(3)
    return np.column_stack((ez, rot_z(o) @ (-ex), rot_z(o) @ rot_x(-a) @ ey))


def oat_of(R, near):
    """The (O, A, T) of R on the branch and 2π shift nearest ``near``."""
    M = R @ rot_x(PI).T  # Rz(O) Rx(−A) Ry(T)
    cos_a = math.hypot(M[0, 1], M[1, 1])
    first = np.array([math.atan2(-M[0, 1], M[1, 1]), math.atan2(-M[2, 1], cos_a), math.atan2(-M[2, 0], M[2, 2])])
    second = np.array([first[0] + PI, PI - first[1], first[2] + PI])
    near = np.asarray(near, dtype=float)
    best = None
    for c in (first, second):
        c = c + 2 * PI * np.round((near - c) / (2 * PI))
        if best is None or np.linalg.norm(c - near) < np.linalg.norm(best - near):
            best = c
    return best


# --- finite differences ------------------------------------------------------------


def d_dt(f, h=1e-4):
    """f'(0) by the fourth-order central difference."""
    return (8.0 * (f(h) - f(-h)) - (f(2 * h) - f(-2 * h))) / (12.0 * h)


# --- the reference robot -------------------------------------------------------------


class RobotReference:
    """Our own robot-only plant (dynamics) and DH kinematics of the tool tip C in T."""

    def __init__(self):
        self.robot = make_robot_plant()
        self.plant = self.robot.plant
        self.context = self.plant.CreateDefaultContext()
        self.kin = RobotKinematics(self.robot)
        self.X_6C = self.kin.X_6C.GetAsMatrix4()
        X_BT = self.kin.X_BT
        assert np.allclose(X_BT.rotation().matrix(), np.eye(3))  # T parallel to the base frame
        self.p_BT = X_BT.translation().copy()
        self.effort_limits = np.array(
            [self.plant.get_joint_actuator(i).effort_limit() for i in self.plant.GetJointActuatorIndices()]
        )

    # dynamics
    def dynamics(self, q, v):
        """(M, C q̇, τ_g) at (q, q̇)."""
        self.plant.SetPositionsAndVelocities(self.context, np.concatenate((q, v)))
        return (
            self.plant.CalcMassMatrix(self.context),
            self.plant.CalcBiasTerm(self.context),
            self.plant.CalcGravityGeneralizedForces(self.context),
        )

    def gravity_torque(self, q):
        """−τ_g(q): the torque that holds the arm still."""
        return -self.dynamics(q, np.zeros(6))[2]

    def implied_qddot(self, q, v, tau, wrench_C=None):
        """q̈ of the plant M q̈ + C q̇ = τ_g + τ + J_Cᵀ F_C under torque τ."""
        M, Cv, tau_g = self.dynamics(q, v)
        rhs = tau + tau_g - Cv
        if wrench_C is not None:
            rhs = rhs + self.J_C(q).T @ np.asarray(wrench_C, dtype=float)
        return np.linalg.solve(M, rhs)

    # kinematics
    def pose(self, q):
        """(p_TC, R_TC) from the DH forward kinematics."""
        X = pk.forward_kinematics(q, self.X_6C)
        return X[:3, 3] - self.p_BT, X[:3, :3]

    def J_T(self, q):
        """Jacobian of (v_C; ω) in T (geometric, DH)."""
        return pk.geometric_jacobian(q, self.X_6C)

    def J_C(self, q):
        """Tool Jacobian: the twist of C expressed in C."""
        R = self.pose(q)[1]
        L = np.zeros((6, 6))
        L[:3, :3] = L[3:, 3:] = R.T
        return L @ self.J_T(q)

    def y(self, q, near):
        p, R = self.pose(q)
        return np.concatenate((p, oat_of(R, near)))

    def task_rates(self, q, v, near):
        """ẏ = (ṗ, Ȯ, Ȧ, Ṫ) at (q, q̇)."""
        y = self.y(q, near)
        V = self.J_T(q) @ v
        return np.concatenate((V[:3], np.linalg.solve(phi_oat(y[3:]), V[3:])))

    def task_accel(self, q, v, qdd, near):
        """ÿ = J0 q̈ + J̇0 q̇, by differentiating ẏ along q(t) = q + q̇t + ½q̈t²."""
        return d_dt(lambda t: self.task_rates(q + v * t + 0.5 * qdd * t * t, v + qdd * t, near))

    def tool_twist(self, q, v):
        """ḣ = 𝔍 q̇."""
        return self.J_C(q) @ v

    def tool_accel(self, q, v, qdd):
        """𝔍 q̈ + 𝔍̇ q̇, by differentiating 𝔍(q(t)) q̇(t) along q(t) = q + q̇t + ½q̈t²."""
        return d_dt(lambda t: self.J_C(q + v * t + 0.5 * qdd * t * t) @ (v + qdd * t))

    def tool_reference(self, q, v, y_d, yd_d, ydd_d):
        """(e, ḣ_d, ḧ_d) of the desired task trajectory, converted to the actual tool frame C.

        e = (R_TCᵀ(p_d − p), log(R_TCᵀ R_d)); ḣ_d = desired twist (ṗ_d, ω_d) expressed in C;
        ḧ_d = d/dt of it while C moves with the actual q̇ and the reference moves along
        its own second-order expansion.
        """
        y_d, yd_d, ydd_d = (np.asarray(a, dtype=float) for a in (y_d, yd_d, ydd_d))
        p, R = self.pose(q)
        e = np.concatenate((R.T @ (y_d[:3] - p), log_so3(R.T @ R_oat(y_d[3:]))))

        def hdot_des(t):
            Rt = self.pose(q + v * t)[1].T
            oat, oat_dot = y_d[3:] + yd_d[3:] * t + 0.5 * ydd_d[3:] * t * t, yd_d[3:] + ydd_d[3:] * t
            return np.concatenate((Rt @ (yd_d[:3] + ydd_d[:3] * t), Rt @ phi_oat(oat) @ oat_dot))

        return e, hdot_des(0.0), d_dt(hdot_des)


# --- running a controller in isolation ------------------------------------------------------


def start(controller, inputs):
    """Fixes the inputs (dict port name → value), runs Initialize; returns (simulator, context)."""
    context = controller.CreateDefaultContext()
    for name, value in inputs.items():
        controller.GetInputPort(name).FixValue(context, np.atleast_1d(np.asarray(value, dtype=float)))
    simulator = Simulator(controller, context)
    simulator.Initialize()
    return simulator, context


def reevaluate(controller, context, **changes):
    """τ (and the context) of the initialisation event (dt = 0) on a copy of ``context``.

    The copy keeps the discrete state (mode, integral, …); ``changes`` re-fix inputs.
    """
    copy = context.Clone()
    for name, value in changes.items():
        controller.GetInputPort(name).FixValue(copy, np.atleast_1d(np.asarray(value, dtype=float)))
    simulator = Simulator(controller, copy)
    simulator.Initialize()
    return actuation(controller, copy), copy


def actuation(controller, context):
    return controller.GetOutputPort("actuation").Eval(context).copy()


def clipped(controller, context):
    return float(controller.GetOutputPort("torque_clipped").Eval(context)[0])


def hybrid_state(controller, context):
    """The hybrid controllers' extra discrete state vector (HybridState layout), a copy."""
    return controller._extra(controller.GetMyContextFromRoot(context)).copy()


def step_once(simulator):
    """Runs exactly one more periodic update (the one at the current time).

    AdvanceTo(k·T) runs the updates at 0, T, …, (k − 1)T; the end time is k·T exactly, as Drake computes the
    event times, not an accumulated sum (which could end just past the next event and run two).
    """
    k = round(simulator.get_context().get_time() / T_CONTROL)
    simulator.AdvanceTo((k + 1) * T_CONTROL)


def tool_offset_reference(ref, q, delta):
    """y_des whose tool-frame pose error at q is exactly ``delta`` = (δp, δθ) in C."""
    p, R = ref.pose(q)
    R_d = R @ exp_so3(delta[3:])
    return np.concatenate((p + R @ delta[:3], oat_of(R_d, oat_of(R, np.zeros(3)))))
