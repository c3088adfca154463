"""The five controllers closing the loop on the simulated PUMA 560 in free motion.

Diagram: a discrete (1 ms, SAP) MultibodyPlant + SceneGraph with the robot, gravity on; the
controller has its own ControllerModel. With an exact model the error obeys
ë + Kv ė + Kp e = 0 (eqs. 3.2.4, 3.3.9, 3.4.9): for Kp = ωn², Kv = 2ωn a step decays as
e0 (1 + ωn t) e^(−ωn t), 2 % settling at 5.834/ωn. The one sample of delay of the held
torque is negligible at ωn = 20 rad/s.
"""

import math

import numpy as np
import pytest
from controller_helpers import R_oat, RobotReference, log_so3
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from drake_hfp.control.model import ControllerModel
from drake_hfp.robots.puma560.model import add_puma560
from drake_hfp.systems.controllers.joint_ct import JointComputedTorque
from drake_hfp.systems.controllers.task_ct import TaskComputedTorque
from drake_hfp.systems.controllers.task_hybrid import TaskHybrid
from drake_hfp.systems.controllers.tool_ct import ToolComputedTorque
from drake_hfp.systems.controllers.tool_hybrid import ToolHybrid

CLASSES = {
    "joint_ct": JointComputedTorque,
    "task_ct": TaskComputedTorque,
    "tool_ct": ToolComputedTorque,
    "task_hybrid": TaskHybrid,
    "tool_hybrid": ToolHybrid,
}
WN = 20.0  # √Kp of the default gains (Kp = 400, Kv = 40)
SETTLING_2PCT = 5.8339 / WN  # (1 + x) e^(−x) = 0.02 at x = 5.8339
Y0 = np.array([0.4, 0.5, 0.2, 0.0, 0.0, 0.0])  # thesis §5.3 start
STEP = np.array([0.02, 0.0, 0.0, 0.05, 0.0, 0.0])  # 2 cm in x, 0.05 rad in O (a turn about task z)


@pytest.fixture(scope="module")
def ref():
    return RobotReference()


class SineReference(LeafSystem):
    """base + amplitude·sin(ωt) and its two derivatives on three output ports."""

    def __init__(self, names, base, amplitude, omega):
        super().__init__()
        self._base, self._amp, self._w = np.asarray(base, float), np.asarray(amplitude, float), float(omega)
        n = len(self._base)
        s, c, w = math.sin, math.cos, self._w
        for name, f in zip(
            names,
            (
                lambda t: self._base + self._amp * s(w * t),
                lambda t: self._amp * w * c(w * t),
                lambda t: -self._amp * w * w * s(w * t),
            ),
        ):
            self.DeclareVectorOutputPort(name, n, lambda ctx, out, f=f: out.SetFromVector(f(ctx.get_time())))


def simulate(name, q0, references, t_end):
    """Runs the closed loop from q0 at rest; returns (times, q log, mode log or None)."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, 1e-3)
    robot = add_puma560(plant)
    plant.Finalize()
    controller = builder.AddSystem(CLASSES[name](ControllerModel()))
    builder.Connect(plant.get_state_output_port(robot.instance), controller.GetInputPort("estimated_state"))
    builder.Connect(controller.GetOutputPort("actuation"), plant.get_actuation_input_port(robot.instance))
    if isinstance(references, LeafSystem):
        source = builder.AddSystem(references)
        for i in range(source.num_output_ports()):
            port = source.get_output_port(i)
            builder.Connect(port, controller.GetInputPort(port.get_name()))
    else:
        for port, value in references.items():
            builder.Connect(
                builder.AddSystem(ConstantVectorSource(np.asarray(value, float))).get_output_port(),
                controller.GetInputPort(port),
            )
    mode_log = None
    if controller.HasInputPort("f_des"):  # free motion: no wrench, force loop idle
        for port, value in (("wrench_C", np.zeros(6)), ("f_des", [10.0]), ("f_des_dot", [0.0])):
            builder.Connect(
                builder.AddSystem(ConstantVectorSource(np.asarray(value, float))).get_output_port(),
                controller.GetInputPort(port),
            )
        mode_log = LogVectorOutput(controller.GetOutputPort("mode"), builder, publish_period=1e-3)
    state_log = LogVectorOutput(plant.get_state_output_port(robot.instance), builder, publish_period=1e-3)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), robot.instance, q0)
    simulator = Simulator(diagram, context)
    simulator.AdvanceTo(t_end)
    log = state_log.FindLog(context)
    modes = mode_log.FindLog(context).data()[0] if mode_log is not None else None
    return log.sample_times(), log.data()[:6].T, modes


def pose_errors(ref, y_des, qs):
    """Per sample (p_d − p in T, rotation vector of R_d R_TCᵀ in T)."""
    R_d = R_oat(y_des[3:])
    out = []
    for q in qs:
        p, R = ref.pose(q)
        out.append(np.concatenate((y_des[:3] - p, log_so3(R_d @ R.T))))
    return np.array(out)


def settling_time(t, e, e0, band=0.02):
    outside = np.flatnonzero(np.abs(e) > band * abs(e0))
    return t[outside[-1] + 1] if len(outside) else t[0]


def critically_damped(t, e0):
    return e0 * (1.0 + WN * t) * np.exp(-WN * t)


def check_step_response(t, e, e0):
    """Settling within 20 % of 5.83/ωn, the whole curve near e0(1 + ωn t)e^(−ωn t), final error < 1e-5."""
    ts = settling_time(t, e, e0)
    assert abs(ts - SETTLING_2PCT) < 0.2 * SETTLING_2PCT, f"2% settling {ts:.4f} s, analytic {SETTLING_2PCT:.4f} s"
    assert np.abs(e - critically_damped(t, e0)).max() < 0.02 * abs(e0)  # ≈ 0.6 % seen (the delay)
    assert abs(e[-1]) < 1e-5


@pytest.mark.parametrize("name", ("task_ct", "tool_ct", "task_hybrid", "tool_hybrid"))
def test_step_response_is_critically_damped(ref, name):
    """A 2 cm step in x and 0.05 rad in O decays as e0(1 + ωn t)e^(−ωn t) on those axes; the others stay small."""
    q0 = ref.kin.ik(Y0)
    y_des = Y0 + STEP
    t, qs, modes = simulate(name, q0, {"y_des": y_des, "ydot_des": np.zeros(6), "yddot_des": np.zeros(6)}, 1.5)
    e = pose_errors(ref, y_des, qs)
    assert np.abs(e[0] - [0.02, 0, 0, 0, 0, 0.05]).max() < 1e-9  # O is a turn about task z
    check_step_response(t, e[:, 0], STEP[0])
    check_step_response(t, e[:, 5], STEP[3])
    # The other axes: task-space laws decouple exactly (≈ 1e-6 m seen); the tool-space laws express the
    # position error in the turning tool frame, which couples the 0.05 rad turn into y (≈ 7e-5 m seen).
    assert np.abs(e[:, [1, 2]]).max() < 5e-3 * STEP[0]
    assert np.abs(e[:, [3, 4]]).max() < 1e-3 * STEP[3]
    if modes is not None:
        assert np.all(modes == 0.0)  # no contact: the force loop never switched in


def test_joint_ct_step_response_is_critically_damped(ref):
    """Joint CT to the joint angles of the stepped pose: each joint error decays as e0(1 + ωn t)e^(−ωn t)."""
    q0 = ref.kin.ik(Y0)
    q_des = ref.kin.ik(Y0 + STEP)
    t, qs, _ = simulate("joint_ct", q0, {"q_des": q_des, "qdot_des": np.zeros(6), "qddot_des": np.zeros(6)}, 1.5)
    e = q_des - qs
    stepped = np.flatnonzero(np.abs(q_des - q0) > 1e-3)
    assert len(stepped) >= 3
    for i in range(6):
        if i in stepped:
            check_step_response(t, e[:, i], q_des[i] - q0[i])
        else:
            assert np.abs(e[:, i]).max() < 0.03 * np.abs(q_des - q0).max()
    final = pose_errors(ref, Y0 + STEP, qs[-1:])[0]
    assert np.abs(final).max() < 1e-5


@pytest.mark.parametrize("name", ("task_ct", "tool_ct", "task_hybrid", "tool_hybrid"))
def test_tracks_a_moving_reference(ref, name):
    """A 3 cm, 0.5 Hz sine in x with its feed-forward rates: position error < 2e-4 m (brief: 1e-3) after 1 s."""
    q0 = ref.kin.ik(Y0)
    amplitude = np.array([0.03, 0, 0, 0, 0, 0])
    omega = math.pi
    source = SineReference(("y_des", "ydot_des", "yddot_des"), Y0, amplitude, omega)
    t, qs, _ = simulate(name, q0, source, 2.0)
    errors = np.array([pose_errors(ref, Y0 + amplitude * math.sin(omega * ti), [q])[0] for ti, q in zip(t, qs)])
    after = t >= 1.0
    x = np.array([ref.pose(q)[0][0] for q in qs])
    assert x.max() - x.min() > 0.055  # the tool really went through the 6 cm swing
    # ≈ 9e-5 m seen: the 1 ms plant step with the held torque (≈ 6e-6 m with a 0.1 ms plant step, 1.6e-6 m
    # with a continuous plant, same controller)
    assert np.linalg.norm(errors[after, :3], axis=1).max() < 2e-4
    assert np.linalg.norm(errors[after, 3:], axis=1).max() < 1e-3


def test_joint_ct_tracks_a_moving_reference(ref):
    """Joint CT on a joint-space sine with its feed-forward rates: joint error < 1e-3 rad after 1 s."""
    q0 = ref.kin.ik(Y0)
    amplitude = np.array([0.1, -0.05, 0.08, 0.1, -0.1, 0.1])
    omega = math.pi
    source = SineReference(("q_des", "qdot_des", "qddot_des"), q0, amplitude, omega)
    t, qs, _ = simulate("joint_ct", q0, source, 2.0)
    e = q0 + np.outer(np.sin(omega * t), amplitude) - qs
    assert np.abs(e[t >= 1.0]).max() < 1e-3
