"""The five controller LeafSystems evaluated in isolation (fixed inputs, no contact, no plant).

Every expected value is computed here from the thesis equations with our own model
(tests/controller_helpers.py): M, C q̇, τ_g from a robot-only plant of the test, the tool
pose and Jacobian from the DH formulas, OAT rates and time derivatives by finite
differences. The plant-side convention (controller_base docstring) is
M q̈ + C q̇ = τ_g + τ + J_Cᵀ F_C with F_C the sensed wrench of the environment on the tool.
"""

import dataclasses
import inspect
import math

import numpy as np
import pytest
from controller_helpers import (
    PI,
    T_CONTROL,
    R_oat,
    RobotReference,
    actuation,
    clipped,
    d_dt,
    exp_so3,
    hybrid_state,
    oat_of,
    phi_oat,
    reevaluate,
    rot_z,
    start,
    step_once,
    tool_offset_reference,
    wrap,
)
from fixed_inputs import fixed_input_test
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from drake_hfp.control.alignment import alignment_error
from drake_hfp.control.gains import DampedLeastSquaresConfig, PDGains, damped_solve
from drake_hfp.control.hybrid import HybridState
from drake_hfp.control.hybrid_config import ForceLoopConfig, ImpactDetectionConfig
from drake_hfp.control.model import ControllerModel
from drake_hfp.control.surface_config import SurfaceFollowingConfig
from drake_hfp.math.frames import twist_angle_about_z
from drake_hfp.math.oat import R_from_oat
from drake_hfp.robots.puma560 import kinematics as pk
from drake_hfp.robots.puma560.model import add_puma560
from drake_hfp.systems.controllers.base import PoseReferenceController, TorqueController
from drake_hfp.systems.controllers.joint_ct import JointComputedTorque, JointComputedTorqueConfig
from drake_hfp.systems.controllers.task_ct import TaskComputedTorque, TaskComputedTorqueConfig
from drake_hfp.systems.controllers.task_hybrid import TaskHybrid, TaskHybridConfig
from drake_hfp.systems.controllers.tool_ct import ToolComputedTorque, ToolComputedTorqueConfig
from drake_hfp.systems.controllers.tool_hybrid import AlignmentConfig, ContactLossConfig, ToolHybrid, ToolHybridConfig

KP, KV = 400.0, 40.0  # default PDGains
ALL = ("joint_ct", "task_ct", "tool_ct", "task_hybrid", "tool_hybrid")
CLASSES = {
    "joint_ct": JointComputedTorque,
    "task_ct": TaskComputedTorque,
    "tool_ct": ToolComputedTorque,
    "task_hybrid": TaskHybrid,
    "tool_hybrid": ToolHybrid,
}

# Non-uniform gains, so a swapped or mis-indexed gain shows.
GAINS = PDGains(kp=[400.0, 300.0, 500.0, 350.0, 450.0, 250.0], kv=[40.0, 35.0, 45.0, 38.0, 42.0, 30.0])


@pytest.fixture(scope="module")
def ref():
    return RobotReference()


def configuration(ref, name):
    """Joint angles of the named test configuration."""
    if name == "nominal_offset":  # Q_NOMINAL moved on every joint: tool 13° off vertical
        return np.array(pk.Q_NOMINAL) + [0.1, -0.05, 0.08, 0.2, 0.15, -0.1]
    if name == "tilted":  # a tool pose 28° off vertical, all OAT angles non-zero
        return ref.kin.ik([0.5, -0.2, -0.2, 0.2, -0.4, 0.3])
    raise KeyError(name)


CONFIGS = ("nominal_offset", "tilted")
V_TEST = np.array([0.2, -0.1, 0.15, 0.3, -0.2, 0.25])  # rad/s


def make(name, gains=None, **hybrid):
    """A controller with its own ControllerModel; hybrid keyword args go to its config."""
    model = ControllerModel()
    if name == "joint_ct":
        return JointComputedTorque(model, JointComputedTorqueConfig(gains=gains or PDGains()))
    if name == "task_ct":
        return TaskComputedTorque(model, TaskComputedTorqueConfig(gains=gains or PDGains()))
    if name == "tool_ct":
        return ToolComputedTorque(model, ToolComputedTorqueConfig(gains=gains or PDGains()))
    if name == "task_hybrid":
        return TaskHybrid(
            model, TaskHybridConfig(position=TaskComputedTorqueConfig(gains=gains or PDGains()), **hybrid)
        )
    if name == "tool_hybrid":
        return ToolHybrid(
            model, ToolHybridConfig(position=ToolComputedTorqueConfig(gains=gains or PDGains()), **hybrid)
        )
    raise KeyError(name)


def inputs(
    controller, ref, q, v=None, *, y_des=None, yd=None, ydd=None, q_des=None, qd=None, qdd=None, wrench=None, f_des=10.0
):
    """Input values: by default the reference is the current pose at rest, no wrench, f_des = 10 N."""
    v = np.zeros(6) if v is None else v
    values = {"estimated_state": np.concatenate((q, v))}
    zero = np.zeros(6)
    if controller.HasInputPort("q_des"):
        values.update(
            q_des=q if q_des is None else q_des,
            qdot_des=zero if qd is None else qd,
            qddot_des=zero if qdd is None else qdd,
        )
    if controller.HasInputPort("y_des"):
        values.update(
            y_des=ref.y(q, np.zeros(3)) if y_des is None else y_des,
            ydot_des=zero if yd is None else yd,
            yddot_des=zero if ydd is None else ydd,
        )
    if controller.HasInputPort("f_des"):  # hybrids: the wrench port is required
        values.update(f_des=f_des, f_des_dot=0.0, wrench_C=zero if wrench is None else wrench)
    elif wrench is not None:
        values["wrench_C"] = wrench
    return values


@pytest.mark.parametrize("name", ALL)
def test_controllers_are_leaf_systems_with_their_ports(name):
    """Each controller is one LeafSystem (a TorqueController; the Cartesian ones PoseReferenceControllers) whose
    ports are named, sized and ordered as the control step's input layout says."""
    cls = CLASSES[name]
    assert issubclass(cls, LeafSystem) and issubclass(cls, TorqueController)
    assert issubclass(cls, PoseReferenceController) == (name != "joint_ct")
    controller = make(name)
    inputs_ = [
        (controller.get_input_port(i).get_name(), controller.get_input_port(i).size())
        for i in range(controller.num_input_ports())
    ]
    reference = (
        [("q_des", 6), ("qdot_des", 6), ("qddot_des", 6)]
        if name == "joint_ct"
        else [("y_des", 6), ("ydot_des", 6), ("yddot_des", 6)]
    )
    hybrid = (
        [("wrench_C", 6), ("f_des", 1), ("f_des_dot", 1)]
        if "hybrid" in name
        else [("wrench_C", 6)]
        if name == "tool_ct"
        else []
    )
    assert inputs_ == [("estimated_state", 12)] + reference + hybrid
    outputs = [
        (controller.get_output_port(i).get_name(), controller.get_output_port(i).size())
        for i in range(controller.num_output_ports())
    ]
    assert outputs == [("actuation", 6), ("torque_clipped", 1)] + (
        [("mode", 1), ("t_switch", 1)] if "hybrid" in name else []
    )


def test_each_config_declares_its_kind():
    """The controller's kind is declared by its config class (space and hybrid), not guessed from its fields."""
    from drake_hfp.control.config import JOINT_CT, TASK_CT, TASK_HYBRID, TOOL_CT, TOOL_HYBRID
    from drake_hfp.control.hybrid_config import is_hybrid_config

    kinds = {
        JointComputedTorqueConfig: JOINT_CT,
        TaskComputedTorqueConfig: TASK_CT,
        ToolComputedTorqueConfig: TOOL_CT,
        TaskHybridConfig: TASK_HYBRID,
        ToolHybridConfig: TOOL_HYBRID,
    }
    for config_class, kind in kinds.items():
        assert config_class.KIND == kind and config_class().KIND == kind
        assert is_hybrid_config(config_class()) == (config_class in (TaskHybridConfig, ToolHybridConfig))
        assert "KIND" not in {field.name for field in dataclasses.fields(config_class)}  # not a YAML field
    assert [k.space for k in kinds.values()] == ["joint", "task", "tool", "task", "tool"]


# --- 0. our own reference model -----------------------------------------------------------


@pytest.mark.parametrize("config", CONFIGS)
def test_reference_kinematics_match_drake(ref, config):
    """The tests' DH pose, Jacobian, J̇q̇ (by differences) and OAT rate map agree with Drake and the convention."""
    q = configuration(ref, config)
    plant, ctx, robot = ref.plant, ref.context, ref.robot
    plant.SetPositionsAndVelocities(ctx, np.concatenate((q, V_TEST)))
    X = plant.CalcRelativeTransform(ctx, robot.task, robot.tool_tip)
    p, R = ref.pose(q)
    assert np.abs(X.translation() - p).max() < 1e-12 and np.abs(X.rotation().matrix() - R).max() < 1e-12
    J = plant.CalcJacobianSpatialVelocity(
        ctx, JacobianWrtVariable.kV, robot.tool_tip, np.zeros(3), robot.task, robot.task
    )
    assert np.abs(np.vstack((J[3:], J[:3])) - ref.J_T(q)).max() < 1e-12
    A = plant.CalcBiasSpatialAcceleration(
        ctx, JacobianWrtVariable.kV, robot.tool_tip, np.zeros(3), robot.task, robot.task
    )
    fd = d_dt(lambda t: ref.J_T(q + V_TEST * t) @ V_TEST)
    assert np.abs(fd - np.concatenate((A.translational(), A.rotational()))).max() < 1e-10
    oat = np.array([0.3, -0.4, 1.1])
    assert np.abs(R_oat(oat) - R_from_oat(oat)).max() < 1e-15
    assert np.abs(oat_of(R_oat(oat), np.zeros(3)) - oat).max() < 1e-12
    oat_dot = np.array([0.7, -0.2, 0.5])
    W = d_dt(lambda t: R_oat(oat + oat_dot * t)) @ R_oat(oat).T
    assert np.abs(np.array([W[2, 1], W[0, 2], W[1, 0]]) - phi_oat(oat) @ oat_dot).max() < 1e-10
    assert np.abs(ref.y(q, np.zeros(3))[3:] - ref.kin.y(q, near=np.zeros(3))[3:]).max() < 1e-12


# --- 1. holding the current pose ----------------------------------------------------------------


@pytest.mark.parametrize("config", CONFIGS)
@pytest.mark.parametrize("name", ALL)
def test_hold_pose_gives_gravity_compensation(ref, name, config):
    """Reference = current pose, zero rates, zero velocity, no wrench: τ = −τ_g."""
    q = configuration(ref, config)
    controller = make(name)
    _, ctx = start(controller, inputs(controller, ref, q))
    tau = actuation(controller, ctx)
    assert np.abs(tau - ref.gravity_torque(q)).max() < 1e-9
    assert clipped(controller, ctx) == 0.0


@fixed_input_test(*CLASSES.values())
def test_every_controller_on_fixed_inputs_compensates_gravity(ref):
    """Each controller on its own, every input fixed (a zero sensed wrench where it reads one), at rest on its
    reference: τ = −τ_g."""
    q = configuration(ref, "tilted")
    for name in ALL:
        controller = make(name)
        values = inputs(controller, ref, q)
        if controller.HasInputPort("wrench_C"):
            values.setdefault("wrench_C", np.zeros(6))
        _, ctx = start(controller, values)
        assert np.abs(actuation(controller, ctx) - ref.gravity_torque(q)).max() < 1e-9


WRENCH = np.array([1.5, -2.0, -10.0, 0.3, -0.2, 0.1])  # F_C: the surface pushes back on a tool pressing along z


@pytest.mark.parametrize("config", CONFIGS)
@pytest.mark.parametrize("name", ("tool_ct", "tool_hybrid", "task_hybrid"))
def test_sensed_wrench_is_held_not_doubled(ref, name, config):
    """A sensed wrench F_C at rest on the reference: τ = −τ_g − J_Cᵀ F_C, so the plant's q̈ is zero (sign trap)."""
    q = configuration(ref, config)
    controller = make(name)
    _, ctx = start(controller, inputs(controller, ref, q, wrench=WRENCH))
    tau = actuation(controller, ctx)
    if controller.HasOutputPort("mode"):
        assert controller.GetOutputPort("mode").Eval(ctx)[0] == 0.0  # still free motion at initialisation
    J_C = ref.J_C(q)
    press = J_C.T @ WRENCH
    assert np.abs(press).max() > 1.0  # the wrench term is not negligible here
    assert np.abs(tau - (ref.gravity_torque(q) - press)).max() < 1e-9
    assert np.abs(ref.implied_qddot(q, np.zeros(6), tau, WRENCH)).max() < 1e-9
    assert np.abs(tau - (ref.gravity_torque(q) + press)).max() > 1.0  # the doubled press is excluded explicitly


# --- 2. the commanded acceleration reproduces ν ----------------------------------------------------


@pytest.mark.parametrize("config", CONFIGS)
def test_joint_ct_commanded_acceleration(ref, config):
    """Joint CT: the plant's q̈ under τ equals q̈_d + Kv(q̇_d − q̇) + Kp(q_d − q) (eqs. 3.2.1–3.2.2)."""
    q = configuration(ref, config)
    q_des = q + [0.02, -0.03, 0.01, 0.04, -0.02, 0.03]
    qd = np.array([0.1, 0.2, -0.1, 0.05, 0.3, -0.2])
    qdd = np.array([1.0, -2.0, 0.5, 3.0, -1.0, 2.0])
    controller = make("joint_ct", GAINS)
    _, ctx = start(controller, inputs(controller, ref, q, V_TEST, q_des=q_des, qd=qd, qdd=qdd))
    assert clipped(controller, ctx) == 0.0
    expected = qdd + GAINS.kv_array * (qd - V_TEST) + GAINS.kp_array * (q_des - q)
    assert np.abs(ref.implied_qddot(q, V_TEST, actuation(controller, ctx)) - expected).max() < 1e-9


Y_OFFSET = np.array([0.01, -0.02, 0.015, 0.03, -0.02, 0.04])
YD = np.array([0.05, -0.03, 0.02, 0.1, -0.05, 0.08])
YDD = np.array([0.3, 0.2, -0.4, 0.5, -0.3, 0.2])


@pytest.mark.parametrize("config", CONFIGS)
@pytest.mark.parametrize("name", ("task_ct", "task_hybrid"))
def test_task_ct_commanded_acceleration(ref, name, config):
    """Task CT (and task hybrid in free motion): J0q̈ + J̇0q̇ = ÿ_d + Kv(ẏ_d − ẏ) + Kp(y_d − y) in OAT (3.3.4–3.3.6)."""
    q = configuration(ref, config)
    y = ref.y(q, np.zeros(3))
    y_des = y + Y_OFFSET
    controller = make(name, GAINS)
    wrench = 0.3 * WRENCH if name == "task_hybrid" else None  # fed forward in free motion
    _, ctx = start(controller, inputs(controller, ref, q, V_TEST, y_des=y_des, yd=YD, ydd=YDD, wrench=wrench))
    assert clipped(controller, ctx) == 0.0
    qddot = ref.implied_qddot(q, V_TEST, actuation(controller, ctx), wrench)
    ydot = ref.task_rates(q, V_TEST, y_des[3:])
    e = y_des - ref.y(q, y_des[3:])
    e[3:] = wrap(e[3:])
    nu = YDD + GAINS.kv_array * (YD - ydot) + GAINS.kp_array * e
    achieved = ref.task_accel(q, V_TEST, qddot, y_des[3:])
    assert np.abs(achieved - nu).max() < 1e-9


@pytest.mark.parametrize("config", CONFIGS)
@pytest.mark.parametrize("name", ("tool_ct", "tool_hybrid"))
def test_tool_ct_commanded_acceleration(ref, name, config):
    """Tool CT (and tool hybrid in free motion): 𝔍q̈ + 𝔍̇q̇ = ḧ_d + Kv(ḣ_d − ḣ) + Kp e in C (eqs. 3.4.5–3.4.6, 3.5)."""
    q = configuration(ref, config)
    y_des = ref.y(q, np.zeros(3)) + Y_OFFSET
    controller = make(name, GAINS)
    wrench = 0.05 * WRENCH  # below the impact threshold; fed forward
    _, ctx = start(controller, inputs(controller, ref, q, V_TEST, y_des=y_des, yd=YD, ydd=YDD, wrench=wrench))
    assert clipped(controller, ctx) == 0.0
    assert abs(np.linalg.det(ref.J_C(q))) > controller.config.dls.manipulability_threshold
    qddot = ref.implied_qddot(q, V_TEST, actuation(controller, ctx), wrench)
    e, hd_des, hdd_des = ref.tool_reference(q, V_TEST, y_des, YD, YDD)
    nu = hdd_des + GAINS.kv_array * (hd_des - ref.tool_twist(q, V_TEST)) + GAINS.kp_array * e
    achieved = ref.tool_accel(q, V_TEST, qddot)
    assert np.abs(achieved - nu).max() < 1e-9


# --- 3. damped least squares near the wrist singularity -----------------------------------------------


DELTA = np.array([0.01, -0.01, 0.01, 0.05, -0.05, 0.03])  # pose error: tool frame (m, rad) or task (m, OAT rad)
CARTESIAN = ("task_ct", "tool_ct", "task_hybrid", "tool_hybrid")


def q_wrist(q5):
    q = np.array(pk.Q_NOMINAL)
    q[4] = q5
    return q


def is_task_space(name):
    return name.startswith("task")


def pose_error_reference(ref, name, q):
    """y_des whose pose error at q is DELTA: in OAT angles (task controllers) or in the tool frame C."""
    if is_task_space(name):
        return ref.y(q, np.zeros(3)) + DELTA
    return tool_offset_reference(ref, q, DELTA)


def controller_jacobian(ref, name, q):
    """The Jacobian the controller inverts: J0 = [Jv; Φ⁻¹Jω] (eq. 3.3.1) or 𝔍 = J_C (eq. B.5)."""
    if not is_task_space(name):
        return ref.J_C(q)
    J = ref.J_T(q)
    return np.vstack((J[:3], np.linalg.solve(phi_oat(ref.y(q, np.zeros(3))[3:]), J[3:])))


def cartesian_feedback(ref, name, q5):
    """(controller, context, τ, τ + τ_g) at q5 with the pose error DELTA, at rest (free motion)."""
    q = q_wrist(q5)
    controller = make(name)
    _, ctx = start(controller, inputs(controller, ref, q, y_des=pose_error_reference(ref, name, q)))
    tau = actuation(controller, ctx)
    return controller, ctx, tau, tau - ref.gravity_torque(q)


@pytest.mark.parametrize("name", CARTESIAN)
@pytest.mark.parametrize("q5", (1e-4, 0.0))
def test_cartesian_controllers_bounded_near_wrist_singularity(ref, name, q5):
    """At q5 → 0: finite torque, its feedback part ≤ 10× the one at q5 = 0.2 for the same error."""
    _, _, _, far = cartesian_feedback(ref, name, 0.2)
    _, ctx, tau, near = cartesian_feedback(ref, name, q5)
    assert np.all(np.isfinite(tau))
    assert np.abs(near).max() <= 10.0 * np.abs(far).max()
    # the undamped inverse would not be bounded there
    J = controller_jacobian(ref, name, q_wrist(q5))
    if abs(np.linalg.det(J)) > 0:
        M = ref.dynamics(q_wrist(q5), np.zeros(6))[0]
        plain = M @ np.linalg.solve(J, KP * DELTA)
        assert np.abs(plain).max() > 100.0 * np.abs(far).max()


@pytest.mark.parametrize("name", CARTESIAN)
@pytest.mark.parametrize("q5", (1e-4, 0.0, 0.02))
def test_cartesian_controllers_use_damped_inverse_near_singularity(ref, name, q5):
    """Below the manipulability threshold the plant's q̈ is Jᵀ(JJᵀ + λ²I)⁻¹ν, λ² = λ_max²(1 − w/w0)².

    J is the controller's own Jacobian (J0 for the task controllers, 𝔍 for the tool ones),
    rebuilt here from the DH formulas and the OAT rate map.
    """
    controller, ctx, tau, _ = cartesian_feedback(ref, name, q5)
    assert clipped(controller, ctx) == 0.0
    q = q_wrist(q5)
    J = controller_jacobian(ref, name, q)
    dls = controller.config.dls
    w = abs(np.linalg.det(J))
    assert w < dls.manipulability_threshold
    lam2 = dls.max_damping**2 * (1.0 - w / dls.manipulability_threshold) ** 2
    U, s, Vt = np.linalg.svd(J)
    if not is_task_space(name):
        e, _, _ = ref.tool_reference(q, np.zeros(6), pose_error_reference(ref, name, q), np.zeros(6), np.zeros(6))
        assert np.abs(e - DELTA).max() < 1e-12
    expected = Vt.T @ (s / (s**2 + lam2) * (U.T @ (KP * DELTA)))
    assert np.abs(ref.implied_qddot(q, np.zeros(6), tau) - expected).max() < 1e-8 * np.abs(expected).max()


def test_damped_solve_threshold_and_formula():
    """damped_solve: exact solve (λ² = 0) above the threshold, λ² > 0 and the damped formula below it."""
    rng = np.random.default_rng(7)
    config = DampedLeastSquaresConfig(manipulability_threshold=0.01, max_damping=0.04)
    b = rng.normal(size=6)
    J = rng.normal(size=(6, 6))
    J *= (0.5 / abs(np.linalg.det(J))) ** (1 / 6)  # |det J| = 0.5
    x, lam2 = damped_solve(J, b, config)
    assert lam2 == 0.0 and np.abs(J @ x - b).max() < 1e-12
    J_sing = J.copy()
    J_sing[:, 5] = J_sing[:, 4] * 0.3 + J_sing[:, 2] + 1e-3 * rng.normal(size=6)  # nearly dependent column
    w = abs(np.linalg.det(J_sing))
    assert w < 0.01
    x, lam2 = damped_solve(J_sing, b, config)
    assert lam2 > 0.0 and abs(lam2 - 0.04**2 * (1 - w / 0.01) ** 2) < 1e-15
    U, s, Vt = np.linalg.svd(J_sing)
    assert np.abs(x - Vt.T @ (s / (s**2 + lam2) * (U.T @ b))).max() < 1e-10
    x0, lam2_0 = damped_solve(np.zeros((6, 6)), b, config)  # fully singular: λ = λ_max, x = 0
    assert lam2_0 == pytest.approx(0.04**2) and np.all(x0 == 0.0)


# --- 4. clipping --------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ALL)
def test_huge_error_is_clipped_to_effort_limits(ref, name):
    """A huge error: |τ| = effort limit on the saturated joints (same sign), torque_clipped = 1."""
    q = configuration(ref, "nominal_offset")
    controller = make(name)
    big_q = q + [0.5, 0.0, 0.0, 0.0, 0.0, 0.5]
    big_y = ref.y(q, np.zeros(3)) + [0.5, 0.0, 0.0, 0.0, 0.0, 0.0]  # half a metre in x
    _, ctx = start(controller, inputs(controller, ref, q, q_des=big_q, y_des=big_y))
    tau = actuation(controller, ctx)
    limit = ref.effort_limits
    assert clipped(controller, ctx) == 1.0
    assert np.all(np.abs(tau) <= limit + 1e-12)
    assert np.any(np.isclose(np.abs(tau), limit, rtol=0, atol=1e-12))
    if name in ("joint_ct", "tool_ct"):  # the unclipped law at rest, written here
        M = ref.dynamics(q, np.zeros(6))[0]
        if name == "joint_ct":
            qdd = KP * (big_q - q)
        else:
            e, _, _ = ref.tool_reference(q, np.zeros(6), big_y, np.zeros(6), np.zeros(6))
            qdd = np.linalg.solve(ref.J_C(q), KP * e)
        raw = M @ qdd + ref.gravity_torque(q)
        assert np.any(np.abs(raw) > limit) and np.any(np.abs(raw) < limit)
        assert np.abs(tau - np.clip(raw, -limit, limit)).max() < 1e-9


@pytest.mark.parametrize("name", ALL)
def test_small_error_is_not_clipped(ref, name):
    """A small error: the torque is below the limits and torque_clipped = 0."""
    q = configuration(ref, "nominal_offset")
    controller = make(name)
    _, ctx = start(controller, inputs(controller, ref, q, q_des=q + 0.01, y_des=ref.y(q, np.zeros(3)) + 0.005))
    assert clipped(controller, ctx) == 0.0
    assert np.all(np.abs(actuation(controller, ctx)) < ref.effort_limits)


# --- 5. hybrid selection ------------------------------------------------------------------------------


V_SMALL = np.array([0.05, -0.04, 0.03, 0.06, -0.05, 0.04])
PRESS = np.array([0.4, -0.3, -8.0, 0.02, -0.01, 0.03])  # F_C of a press along tool z


def drive_to_contact(controller, ref, q, v, wrench, **kw):
    """Feeds ``wrench`` until the impact switch; returns (simulator, context) in mode 1."""
    simulator, ctx = start(controller, inputs(controller, ref, q, v, wrench=wrench, **kw))
    for _ in range(controller.hybrid_config.impact.samples):
        step_once(simulator)
    assert controller.GetOutputPort("mode").Eval(ctx)[0] == 1.0
    return simulator, ctx


def test_tool_hybrid_force_error_moves_only_tool_z(ref):
    """ToolHybrid in contact at a tilted pose: changing f_des changes 𝔍q̈ + 𝔍̇q̇ only along tool z, by Kpf·Δf_des."""
    q = configuration(ref, "tilted")
    assert abs(ref.pose(q)[1][2, 2]) < 0.95  # tool z is not vertical
    force = ForceLoopConfig(kpf=0.7, kvf=0.003, kif=4.0, kdv=60.0)
    controller = make("tool_hybrid", force=force)
    _, ctx = drive_to_contact(controller, ref, q, V_SMALL, PRESS)
    for period, gain in ((False, force.kpf), (True, force.kpf + force.kif * T_CONTROL)):
        taus = []
        for f_des in (10.0, 13.0):
            if period:  # the next periodic update also advances the integral by (f_des − f)·T
                copy = ctx.Clone()
                controller.GetInputPort("f_des").FixValue(copy, [f_des])
                sim = Simulator(controller, copy)
                sim.Initialize()  # τ at dt = 0 from the copied state; the update at t is still pending
                step_once(sim)
                taus.append(actuation(controller, copy))
            else:  # the initialisation event: dt = 0, nothing advances
                taus.append(reevaluate(controller, ctx, f_des=f_des)[0])
        dqdd = np.linalg.solve(ref.dynamics(q, V_SMALL)[0], taus[1] - taus[0])
        dh = ref.J_C(q) @ dqdd  # 𝔍̇q̇ and every other term are the same in both
        assert np.abs(dh[[0, 1, 3, 4, 5]]).max() < 1e-9
        assert dh[2] == pytest.approx(gain * 3.0, abs=1e-9)


D_TILTED = np.array([math.sin(0.26) * math.cos(0.5), math.sin(0.26) * math.sin(0.5), math.cos(0.26)])


def test_tool_hybrid_force_axis_moves_along_d(ref):
    """force_axis d ≠ z: a change of f_des changes 𝔍q̈ + 𝔍̇q̇ only along d (in C), by Kpf·Δf_des·d."""
    from drake_hfp.control.tool_options import ForceAxisConfig

    q = configuration(ref, "tilted")
    force = ForceLoopConfig(kpf=0.7, kif=4.0, kdv=60.0)
    controller = make("tool_hybrid", force=force, force_axis=ForceAxisConfig(direction=list(D_TILTED)))
    _, ctx = drive_to_contact(controller, ref, q, V_SMALL, PRESS)
    taus = [reevaluate(controller, ctx, f_des=f)[0] for f in (10.0, 13.0)]
    dh = ref.J_C(q) @ np.linalg.solve(ref.dynamics(q, V_SMALL)[0], taus[1] - taus[0])
    np.testing.assert_allclose(dh[:3], force.kpf * 3.0 * D_TILTED, atol=1e-9)
    assert np.abs(dh[3:]).max() < 1e-9


def test_tool_hybrid_force_axis_leaves_free_motion_unchanged(ref):
    """Before the impact the law in F = C·R_CF is the tool-frame law (equal gains per axis): same torque."""
    from drake_hfp.control.tool_options import ForceAxisConfig

    q = configuration(ref, "nominal_offset")
    y_des = ref.y(q, np.zeros(3)) + np.array([0.004, -0.003, 0.002, 0.01, -0.02, 0.015])
    yd = np.array([0.02, -0.01, 0.03, 0.05, -0.04, 0.02])
    taus = []
    for axis in (ForceAxisConfig(), ForceAxisConfig(direction=list(D_TILTED))):
        controller = make("tool_hybrid", force_axis=axis)
        _, ctx = start(controller, inputs(controller, ref, q, V_SMALL, y_des=y_des, yd=yd))
        taus.append(actuation(controller, ctx))
    np.testing.assert_allclose(taus[1], taus[0], rtol=0, atol=1e-9)


def test_tool_hybrid_impedance_phase_ramps_the_reference(ref):
    """Soft transition: right after the switch f_des does not act yet (reference at the impact force); after
    the impedance phase it acts by Kpf·Δf_des as in the hard switch."""
    from drake_hfp.control.tool_options import ApproachConfig

    q = configuration(ref, "tilted")
    force = ForceLoopConfig(kpf=0.7, kif=4.0, kdv=60.0)
    approach = ApproachConfig(enabled=True, impedance_time=0.3)
    controller = make("tool_hybrid", force=force, approach=approach)
    _, ctx = drive_to_contact(controller, ref, q, V_SMALL, PRESS)
    t_switch = hybrid_state(controller, ctx)[HybridState.T_SWITCH]
    assert hybrid_state(controller, ctx)[HybridState.F_SWITCH] == pytest.approx(-PRESS[2])
    M = ref.dynamics(q, V_SMALL)[0]
    for t, expected in ((t_switch, 0.0), (t_switch + 0.15, 0.5), (t_switch + 0.31, 1.0)):
        ctx.SetTime(t)
        taus = [reevaluate(controller, ctx, f_des=f)[0] for f in (10.0, 13.0)]
        dh = ref.J_C(q) @ np.linalg.solve(M, taus[1] - taus[0])
        assert dh[2] == pytest.approx(force.kpf * 3.0 * expected, abs=1e-9), t - t_switch
        assert np.abs(dh[[0, 1, 3, 4, 5]]).max() < 1e-9


def test_task_hybrid_force_error_moves_only_task_z(ref):
    """TaskHybrid in contact: f_des changes J0q̈ + J̇0q̇ only along task z, by −Kpf·Δf_des; ν as eqs. 4.2.6–4.2.7."""
    q = configuration(ref, "tilted")
    force = ForceLoopConfig(kpf=0.7, kvf=0.003, kif=4.0, kdv=60.0)
    controller = make("task_hybrid", force=force)
    _, ctx = drive_to_contact(controller, ref, q, V_SMALL, PRESS)
    taus = [reevaluate(controller, ctx, f_des=f)[0] for f in (10.0, 13.0)]
    dqdd = np.linalg.solve(ref.dynamics(q, V_SMALL)[0], taus[1] - taus[0])
    oat = ref.y(q, np.zeros(3))[3:]
    J = ref.J_T(q)
    J0 = np.vstack((J[:3], np.linalg.solve(phi_oat(oat), J[3:])))
    dy = J0 @ dqdd
    assert np.abs(dy[[0, 1, 3, 4, 5]]).max() < 1e-9
    assert dy[2] == pytest.approx(-force.kpf * 3.0, abs=1e-9)
    # the whole ν at f_des = 10 N (dt = 0: ḟ = 0, the integral as held): position PD on the other axes
    y_dd = ref.task_accel(q, V_SMALL, ref.implied_qddot(q, V_SMALL, taus[0], PRESS), oat)
    y_dot = ref.task_rates(q, V_SMALL, oat)
    push_T = -(ref.pose(q)[1] @ PRESS[:3])  # the tool's push on the surface, in T
    integral = hybrid_state(controller, ctx)[HybridState.INTEGRAL][2]
    nu = -KV * y_dot
    nu[2] = force.kpf * (-10.0 - push_T[2]) + force.kif * integral - force.kdv * y_dot[2]
    assert np.abs(y_dd - nu).max() < 1e-8 * np.abs(nu).max()


# --- 6. impact detection ----------------------------------------------------------------------------


def impact_run(ref, name, t_s=5e-3, n=6):
    """|f| = 0.5 N before t_s, 2 N from t_s (tool down); per sample from t_s: (mode, t_switch, state)."""
    q = np.array(pk.Q_NOMINAL)
    controller = make(name, impact=ImpactDetectionConfig(force_threshold=1.0, samples=3))
    simulator, ctx = start(controller, inputs(controller, ref, q, wrench=[0, 0, -0.5, 0, 0, 0], f_des=10.0))
    simulator.AdvanceTo(t_s)  # updates at 0 … t_s − T
    assert controller.GetOutputPort("mode").Eval(ctx)[0] == 0.0
    controller.GetInputPort("wrench_C").FixValue(ctx, [0, 0, -2.0, 0, 0, 0])
    rows = []
    for _ in range(n):
        step_once(simulator)  # the update at t_s + kT
        rows.append(
            (
                controller.GetOutputPort("mode").Eval(ctx)[0],
                controller.GetOutputPort("t_switch").Eval(ctx)[0],
                hybrid_state(controller, ctx),
            )
        )
    return controller, rows


@pytest.mark.parametrize("name", ("tool_hybrid", "task_hybrid"))
def test_impact_switch_at_third_sample(ref, name):
    """ImpactDetection(1 N, 3 samples), |f| 0.5 → 2 N at t_s: mode 0 until the third sample from t_s, t_sw = it."""
    t_s = 5e-3
    _, rows = impact_run(ref, name, t_s)
    for k, (mode, t_switch, _) in enumerate(rows):
        if k < 2:
            assert mode == 0.0 and math.isnan(t_switch)
        else:
            assert mode == 1.0 and t_switch == pytest.approx(t_s + 2 * T_CONTROL, abs=1e-12)


@pytest.mark.parametrize("name", ("tool_hybrid", "task_hybrid"))
def test_force_integral_starts_at_switch(ref, name):
    """The force integral is 0 at t_sw and then grows by (f_des − f)·T per sample (∫ from t_sw, eq. 4.3.5)."""
    _, rows = impact_run(ref, name)
    R = ref.pose(np.array(pk.Q_NOMINAL))[1]
    if name == "tool_hybrid":
        axis, error = 0, 10.0 - 2.0  # push along tool z
    else:
        axis, error = 2, -10.0 - (-(R @ [0, 0, -2.0]))[2]  # push along task −z, default push_direction
    for j, (_, _, x) in enumerate(rows[2:]):
        expected = j * error * T_CONTROL
        assert x[HybridState.INTEGRAL][axis] == pytest.approx(expected, abs=1e-12), f"{j} samples after t_sw"


def test_impact_count_restarts_after_a_weak_sample(ref):
    """Two strong samples, one weak, then three strong: the switch is at the third strong sample in a row."""
    q = np.array(pk.Q_NOMINAL)
    controller = make("tool_hybrid", impact=ImpactDetectionConfig(force_threshold=1.0, samples=3))
    simulator, ctx = start(controller, inputs(controller, ref, q))
    modes = []
    for f in (2.0, 2.0, 0.5, 2.0, 2.0, 2.0):
        controller.GetInputPort("wrench_C").FixValue(ctx, [0, 0, -f, 0, 0, 0])
        step_once(simulator)
        modes.append(controller.GetOutputPort("mode").Eval(ctx)[0])
    assert modes == [0, 0, 0, 0, 0, 1]
    assert controller.GetOutputPort("t_switch").Eval(ctx)[0] == pytest.approx(5 * T_CONTROL, abs=1e-12)


# --- 7. alignment ----------------------------------------------------------------------------------


def test_alignment_turns_tool_z_toward_sensed_force(ref):
    """F_C = (3, −2, −9) N in contact: ḧ_rx,ry = Kp_al·angle·unit(z × −F_C), not the path tilt; x, y, roll follow it."""
    q = configuration(ref, "tilted")
    p, R = ref.pose(q)
    # reference: 1 cm off in tool x, y, z, tilted 0.2 rad about tool x and rolled 0.1 rad about tool z
    dp = np.array([0.01, -0.01, 0.01])
    R_d = R @ exp_so3([0.2, 0.0, 0.0]) @ rot_z(0.1)
    y_des = np.concatenate((p + R @ dp, oat_of(R_d, np.zeros(3))))
    F = np.array([3.0, -2.0, -9.0])
    wrench = np.concatenate((F, np.zeros(3)))
    align = AlignmentConfig(kp=150.0, kv=25.0, feedforward=False)
    force = ForceLoopConfig()
    # the thesis's law (eq. 4.3.2 on x, y): surface following off
    controller = make(
        "tool_hybrid", GAINS, alignment=align, force=force, surface_following=SurfaceFollowingConfig(enabled=False)
    )
    _, ctx = drive_to_contact(controller, ref, q, np.zeros(6), wrench, f_des=10.0, y_des=y_des)
    tau, copy = reevaluate(controller, ctx)
    h_dd = ref.tool_accel(q, np.zeros(6), ref.implied_qddot(q, np.zeros(6), tau, wrench))
    d = -F / np.linalg.norm(F)
    axis = np.cross([0, 0, 1], d)
    angle = math.atan2(np.linalg.norm(axis), d[2])
    axis /= np.linalg.norm(axis)
    assert np.abs(exp_so3(angle * axis) @ [0, 0, 1] - d).max() < 1e-12  # it does turn z onto −F_C
    assert np.abs(h_dd[3:5] - align.kp * angle * axis[:2]).max() < 1e-8
    assert np.abs(h_dd[[0, 1]] - GAINS.kp_array[:2] * dp[:2]).max() < 1e-8
    assert h_dd[5] == pytest.approx(GAINS.kp_array[5] * 0.1, abs=1e-8)  # the roll of the trajectory only
    integral = hybrid_state(controller, copy)[HybridState.INTEGRAL][0]
    nu_z = force.kpf * (10.0 - 9.0) + force.kif * integral  # at rest, ḟ = 0 at dt = 0
    assert h_dd[2] == pytest.approx(nu_z, abs=1e-8)


def test_alignment_error_unit_cases():
    """alignment_error: zero when aligned or below the threshold, π for an opposite force, general case."""
    assert np.all(alignment_error(np.array([0.0, 0.0, -5.0]), 0.3) == 0.0)  # push along +z already
    assert np.all(alignment_error(np.array([0.1, 0.1, 0.05]), 0.3) == 0.0)  # |f| below min_force
    e = alignment_error(np.array([0.0, 0.0, 5.0]), 0.3)
    assert np.linalg.norm(e) == pytest.approx(PI) and e[2] == 0.0
    assert np.abs(exp_so3(e) @ [0, 0, 1] - [0, 0, -1]).max() < 1e-12
    rng = np.random.default_rng(3)
    for _ in range(20):
        f = rng.normal(size=3) * 5
        e = alignment_error(f, 0.3)
        assert e[2] == 0.0
        assert np.abs(exp_so3(e) @ [0, 0, 1] - (-f / np.linalg.norm(f))).max() < 1e-12


def test_twist_angle_about_z_random():
    """twist_angle_about_z(swing · Rz(θ)) = θ for random swings about axes in the xy plane."""
    rng = np.random.default_rng(11)
    for _ in range(50):
        phi = rng.uniform(-PI, PI)
        swing = exp_so3(rng.uniform(0, 3.0) * np.array([math.cos(phi), math.sin(phi), 0.0]))
        theta = rng.uniform(-3.1, 3.1)
        assert twist_angle_about_z(swing @ rot_z(theta)) == pytest.approx(theta, abs=1e-12)


# --- 8. contact loss -------------------------------------------------------------------------------


def test_contact_loss_approaches_then_reacquires(ref):
    """Weak force for `samples` → mode 2: hold x, y and the tilt, search along z at v_approach (ν = (kv²/4) e +
    kv (ṡ a − ḣ)); force back for the impact count → mode 1 (filter and inertia term off: the logic alone)."""
    q = configuration(ref, "tilted")
    v = V_SMALL
    loss = ContactLossConfig(
        force_threshold=0.3, samples=5, approach_speed=0.03, kv=30.0, filter_time=0.0, inertia_compensation=False
    )
    align = AlignmentConfig(kp=100.0, kv=20.0)
    controller = make(
        "tool_hybrid", contact_loss=loss, alignment=align, impact=ImpactDetectionConfig(force_threshold=1.0, samples=2)
    )
    simulator, ctx = drive_to_contact(controller, ref, q, v, PRESS)
    for _ in range(3):
        step_once(simulator)
    weak = np.array([0.05, 0.0, -0.1, 0.0, 0.0, 0.0])
    controller.GetInputPort("wrench_C").FixValue(ctx, weak)
    modes = []
    for _ in range(loss.samples):
        step_once(simulator)
        modes.append(controller.GetOutputPort("mode").Eval(ctx)[0])
    assert modes == [1, 1, 1, 1, 2]
    h = ref.tool_twist(q, v)
    h_dd = ref.tool_accel(q, v, ref.implied_qddot(q, v, actuation(controller, ctx), weak))
    s = loss.approach_speed * T_CONTROL  # searched in the declaring update
    expected = np.concatenate(
        (
            -loss.kv * h[:2],
            [loss.kv**2 / 4 * s + loss.kv * (loss.approach_speed - h[2])],
            -align.kv * h[3:5],
            [-KV * h[5]],
        )
    )  # reference = pose, at rest: roll damped
    assert np.abs(h_dd - expected).max() < 1e-9
    held = hybrid_state(controller, ctx)[HybridState.INTEGRAL][0]
    for _ in range(3):  # still lost: the integral is held
        step_once(simulator)
        assert controller.GetOutputPort("mode").Eval(ctx)[0] == 2.0
        assert hybrid_state(controller, ctx)[HybridState.INTEGRAL][0] == held
    controller.GetInputPort("wrench_C").FixValue(ctx, PRESS)
    step_once(simulator)
    assert controller.GetOutputPort("mode").Eval(ctx)[0] == 2.0
    step_once(simulator)
    assert controller.GetOutputPort("mode").Eval(ctx)[0] == 1.0
    integral = hybrid_state(controller, ctx)[HybridState.INTEGRAL][0]
    one_sample = abs(10.0 + PRESS[2]) * T_CONTROL
    assert abs(held) > 5 * one_sample  # a reset to zero would show
    assert abs(integral - held) <= one_sample + 1e-15  # kept, not restarted (at most the current sample added)


def test_contact_loss_reapproaches_at_the_soft_approach_speed(ref):
    """With the soft transition on, mode 2 searches at min(contact_loss.approach_speed, approach speed)."""
    from drake_hfp.control.tool_options import ApproachConfig

    q, v = configuration(ref, "tilted"), V_SMALL
    loss = ContactLossConfig(
        force_threshold=0.3, samples=5, approach_speed=0.03, kv=30.0, filter_time=0.0, inertia_compensation=False
    )
    align = AlignmentConfig(kp=100.0, kv=20.0)
    controller = make(
        "tool_hybrid", contact_loss=loss, alignment=align, approach=ApproachConfig(enabled=True, speed=0.007)
    )
    simulator, ctx = drive_to_contact(controller, ref, q, v, PRESS)
    weak = np.array([0.05, 0.0, -0.1, 0.0, 0.0, 0.0])
    controller.GetInputPort("wrench_C").FixValue(ctx, weak)
    for _ in range(loss.samples):
        step_once(simulator)
    assert controller.GetOutputPort("mode").Eval(ctx)[0] == 2.0
    h = ref.tool_twist(q, v)
    h_dd = ref.tool_accel(q, v, ref.implied_qddot(q, v, actuation(controller, ctx), weak))
    assert h_dd[2] == pytest.approx(loss.kv**2 / 4 * 0.007 * T_CONTROL + loss.kv * (0.007 - h[2]), abs=1e-9)


# --- 9. no surface information ----------------------------------------------------------------------


def test_controller_model_is_the_robot_alone():
    """ControllerModel: a robot-only plant (the robot's bodies, no geometry), built from the arm and its task frame only."""
    model = ControllerModel()
    plant = model.plant
    builder = DiagramBuilder()
    sim_plant, _ = AddMultibodyPlantSceneGraph(builder, 1e-3)
    robot = add_puma560(sim_plant)
    sim_plant.Finalize()
    names = sorted(plant.get_body(b).name() for b in plant.GetBodyIndices(model.robot.instance))
    assert names == sorted(sim_plant.get_body(b).name() for b in sim_plant.GetBodyIndices(robot.instance))
    assert plant.num_bodies() == 1 + len(names)  # the world and the robot, nothing else
    assert plant.num_model_instances() == 3  # world, default, the robot
    assert not plant.geometry_source_is_registered() and plant.num_collision_geometries() == 0
    assert plant.num_positions() == plant.num_velocities() == 6
    # Nothing a surface could come through: the task frame, the model's mass errors, the arm, its folder, a posture.
    assert list(inspect.signature(ControllerModel).parameters) == [
        "X_ST",
        "model_error",
        "robot",
        "source_dir",
        "q_nominal",
    ]


@pytest.mark.parametrize("body, scale", [("link2", 1.2), ("link3", 0.8), ("tool", 1.15)])
def test_model_error_scales_one_body_mass(body, scale):
    """ModelErrorConfig: gravity torques change by (s − 1) m J_comᵀ g of the scaled body alone."""
    from pydrake.multibody.tree import JacobianWrtVariable

    from drake_hfp.control.model import ModelErrorConfig

    links = [1.0] * 6
    tool = 1.0
    if body == "tool":
        tool = scale
    else:
        links[int(body[-1]) - 1] = scale
    exact, wrong = (
        ControllerModel(),
        ControllerModel(model_error=ModelErrorConfig(link_mass_scale=links, tool_mass_scale=tool)),
    )
    x = np.r_[0.3, 0.7, -0.4, 0.5, 0.9, -0.2, np.zeros(6)]
    exact.set_state(x)
    wrong.set_state(x)
    plant, ctx = exact.plant, exact.context
    b = plant.GetBodyByName(body, exact.robot.instance)
    com = b.CalcCenterOfMassInBodyFrame(ctx)
    J = plant.CalcJacobianTranslationalVelocity(
        ctx, JacobianWrtVariable.kV, b.body_frame(), com, plant.world_frame(), plant.world_frame()
    )
    expected = (scale - 1.0) * b.get_mass(ctx) * J.T @ np.array([0.0, 0.0, -9.81])
    np.testing.assert_allclose(wrong.gravity_forces() - exact.gravity_forces(), expected, atol=1e-9)
    assert wrong.plant.GetBodyByName(body, wrong.robot.instance).get_mass(wrong.context) == pytest.approx(
        scale * b.get_mass(ctx)
    )


def test_model_error_rejects_bad_factors():
    from drake_hfp.control.model import ModelErrorConfig

    with pytest.raises(ValueError, match="link_mass_scale"):
        ModelErrorConfig(link_mass_scale=[1.0, 0.0, 1.0, 1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="tool_mass_scale"):
        ModelErrorConfig(tool_mass_scale=-0.1)


@pytest.mark.parametrize("name", ALL)
def test_controller_inputs_carry_no_surface_information(name):
    """The controllers are built from the model and gains; their inputs are robot state, references and the wrench."""
    controller = make(name)
    ports = {controller.get_input_port(i).get_name() for i in range(controller.num_input_ports())}
    expected = {
        "joint_ct": {"estimated_state", "q_des", "qdot_des", "qddot_des"},
        "task_ct": {"estimated_state", "y_des", "ydot_des", "yddot_des"},
        "tool_ct": {"estimated_state", "y_des", "ydot_des", "yddot_des", "wrench_C"},
        "task_hybrid": {"estimated_state", "y_des", "ydot_des", "yddot_des", "wrench_C", "f_des", "f_des_dot"},
        "tool_hybrid": {"estimated_state", "y_des", "ydot_des", "yddot_des", "wrench_C", "f_des", "f_des_dot"},
    }
    assert ports == expected[name]
    assert set(inspect.signature(CLASSES[name]).parameters) <= {
        "model",
        "config",
        "period",
        "extra_state_size",
        "extra_state_initial",
    }
    for word in ("surface", "normal", "geometry", "contact", "plane", "mesh"):
        assert not any(word in p for p in ports)
