"""ForceTorqueSensor on a locked (static) PUMA 560 in a discrete SAP plant.

Every expected value is computed here from the plant's frames, bodies and
gravity with code independent of the sensor's (world-frame sums, explicit
shifts). Outputs are read at t = (k + 1/2) T, strictly between samples, so the
value read is the one of the update at t_k = k T without ambiguity about events
at the final time of AdvanceTo.
"""

import dataclasses
import math

import numpy as np
import pytest
from fixed_inputs import fixed_input_test
from pydrake.common.yaml import yaml_load_typed
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, ExternallyAppliedSpatialForce
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from drake_hfp.robots.puma560.model import JOINT_NAMES, add_puma560
from drake_hfp.systems.sensors.ft_sensor import ForceTorqueSensor, ForceTorqueSensorConfig, WeldReader

T = 1e-3
Q_A = np.array([0.3, 0.9, -0.6, 0.7, -0.9, 1.1])
Q_B = np.array([-1.2, 2.1, -2.4, -0.8, 1.3, -2.0])
Q_C = np.array([2.0, 0.2, 0.3, 1.5, 0.4, 0.5])
IDEAL = ForceTorqueSensorConfig()


class Rig:
    """A locked arm in a discrete SAP plant, sensors wired to it, an optional load at C."""

    def __init__(self, *, configs, gravity=True, q=Q_A, f_C=(0, 0, 0), tau_C=(0, 0, 0), log=False):
        builder = DiagramBuilder()
        self.plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=T)
        if not gravity:
            self.plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
        self.robot = add_puma560(self.plant)
        self.plant.Finalize()
        self.sensors, self.logs = [], []
        for config in configs:
            sensor = builder.AddSystem(ForceTorqueSensor(self.plant, self.robot, config))
            builder.Connect(self.plant.get_reaction_forces_output_port(), sensor.GetInputPort("reaction_forces"))
            builder.Connect(self.plant.get_body_poses_output_port(), sensor.GetInputPort("body_poses"))
            self.sensors.append(sensor)
            if log:
                self.logs.append(LogVectorOutput(sensor.GetOutputPort("wrench_S"), builder, publish_period=T))
        self.diagram = builder.Build()
        self.q = np.asarray(q, dtype=float)
        self.f_C = np.asarray(f_C, dtype=float)
        self.tau_C = np.asarray(tau_C, dtype=float)
        self.new_simulator()

    def new_simulator(self):
        """A fresh context (arm at q, all joints locked, load applied at C) and simulator."""
        self.context = self.diagram.CreateDefaultContext()
        plant, robot = self.plant, self.robot
        pc = self.plant_context = plant.GetMyContextFromRoot(self.context)
        plant.SetPositions(pc, robot.instance, self.q)
        for name in JOINT_NAMES:
            plant.GetJointByName(name, robot.instance).Lock(pc)
        R_WC = plant.CalcRelativeTransform(pc, plant.world_frame(), robot.tool_tip).rotation().matrix()
        load = ExternallyAppliedSpatialForce()
        load.body_index = robot.tool_tip.body().index()
        load.p_BoBq_B = robot.tool_tip.GetFixedPoseInBodyFrame().translation()
        load.F_Bq_W = SpatialForce(tau=R_WC @ self.tau_C, f=R_WC @ self.f_C)
        plant.get_applied_spatial_force_input_port().FixValue(pc, [load])
        self.simulator = Simulator(self.diagram, self.context)
        return self.simulator

    def read_sample(self, k, i=0):
        """(wrench_S, wrench_C) of sensor i after its update at t_k = k T."""
        self.simulator.AdvanceTo((k + 0.5) * T)
        sensor = self.sensors[i]
        sc = sensor.GetMyContextFromRoot(self.context)
        return (sensor.GetOutputPort("wrench_S").Eval(sc).copy(), sensor.GetOutputPort("wrench_C").Eval(sc).copy())

    def X(self, A, B):
        return self.plant.CalcRelativeTransform(self.plant_context, A, B)


def shift_S_to_C(X_SC: RigidTransform, w_S):
    """A wrench at S in S moved to C's origin and expressed in C (independent of the sensor)."""
    R_CS = X_SC.rotation().inverse().matrix()
    f_S, tau_S = w_S[:3], w_S[3:]
    return np.concatenate([R_CS @ f_S, R_CS @ (tau_S - np.cross(X_SC.translation(), f_S))])


def weight_wrench_S(rig: Rig, body_names=("ft_sensor_body", "tool")):
    """Weight of the named bodies at S's origin, expressed in S, summed in the world frame."""
    plant, pc = rig.plant, rig.plant_context
    g_W = plant.gravity_field().gravity_vector()
    X_WS = rig.X(plant.world_frame(), rig.robot.ft_sensor)
    f_W, tau_W = np.zeros(3), np.zeros(3)
    for name in body_names:
        body = plant.GetBodyByName(name, rig.robot.instance)
        p_WBcm = plant.EvalBodyPoseInWorld(pc, body) @ body.default_com()
        f_W += body.default_mass() * g_W
        tau_W += np.cross(p_WBcm - X_WS.translation(), body.default_mass() * g_W)
    R_SW = X_WS.rotation().inverse().matrix()
    return np.concatenate([R_SW @ f_W, R_SW @ tau_W])


def test_tool_frame_geometry_matches_the_model():
    """X_SC and the load beyond the weld match the model README (tool tip 51.25 mm from S)."""
    rig = Rig(configs=[IDEAL])
    sensor = rig.sensors[0]
    assert np.allclose(sensor.X_SC.translation(), [0, 0, 0.12 - 0.06875], atol=1e-12)
    assert np.allclose(sensor.X_SC.rotation().matrix(), np.eye(3), atol=1e-12)
    assert set(sensor.bodies_beyond_sensor) == {"ft_sensor_body", "tool"}
    assert sensor.mass_beyond_sensor == pytest.approx(0.2380 + 0.1106, abs=1e-3)
    # Centre of mass: sensor body at S (its mid-plane), tool's 17.25 mm beyond the face, 12.5 mm from S.
    m_s, m_t = 0.23798153399565236, 0.1106477310174735
    assert np.allclose(sensor.p_SCm_S, [0, 0, m_t * (0.0125 + 0.01725) / (m_s + m_t)], atol=1e-6)


@pytest.mark.parametrize("q", [Q_A, Q_B], ids=["qA", "qB"])
def test_force_and_moment_at_C_without_gravity(q):
    """Without gravity a load (F, τ) at C is reported as (F_C, τ_C) in C and shifted exactly to S."""
    for f_C, tau_C in [((3.0, -4.5, 7.25), (0, 0, 0)), ((0, 0, 0), (0.3, -0.2, 0.45))]:
        rig = Rig(configs=[IDEAL], gravity=False, q=q, f_C=f_C, tau_C=tau_C)
        X_SC = rig.X(rig.robot.ft_sensor, rig.robot.tool_tip)
        R_SC, p_SC = X_SC.rotation().matrix(), X_SC.translation()
        f_S = R_SC @ np.array(f_C)
        expected_S = np.concatenate([f_S, R_SC @ np.array(tau_C) + np.cross(p_SC, f_S)])
        for k in (2, 5):
            w_S, w_C = rig.read_sample(k)
            assert np.max(np.abs(w_C - np.concatenate([f_C, tau_C]))) < 1e-9, (k, w_C)
            assert np.max(np.abs(w_S - expected_S)) < 1e-9, (k, w_S, expected_S)


def test_weight_without_compensation_and_zero_with_it():
    """Gravity on, no load: the raw reading is the weight of sensor body + tool; compensated it is 0."""
    for q in (Q_A, Q_B, Q_C, np.zeros(6)):
        rig = Rig(configs=[IDEAL, ForceTorqueSensorConfig(gravity_compensation=True)], q=q)
        expected_S = weight_wrench_S(rig)
        X_SC = rig.X(rig.robot.ft_sensor, rig.robot.tool_tip)
        assert np.linalg.norm(expected_S[:3]) > 3.0  # the weight really is there
        raw_S, raw_C = rig.read_sample(3, i=0)
        assert np.max(np.abs(raw_S - expected_S)) < 1e-9, (q, raw_S, expected_S)
        assert np.max(np.abs(raw_C - shift_S_to_C(X_SC, expected_S))) < 1e-9
        comp_S, comp_C = rig.read_sample(3, i=1)
        assert np.max(np.abs(comp_S)) < 1e-9 and np.max(np.abs(comp_C)) < 1e-9, (q, comp_S, comp_C)
        R_WS = rig.X(rig.plant.world_frame(), rig.robot.ft_sensor).rotation()
        assert np.max(np.abs(rig.sensors[0].tool_gravity_wrench_S(R_WS) - expected_S)) < 1e-12


def test_static_press_with_compensation_gives_the_environment_force():
    """Compensated, a 10 N push of the tool along its +z reads f_z = -10 N in C (the sign of docs/conventions.md)."""
    rig = Rig(configs=[ForceTorqueSensorConfig(gravity_compensation=True)], q=Q_B, f_C=(0, 0, -10.0))
    _, w_C = rig.read_sample(4)
    assert np.max(np.abs(w_C - [0, 0, -10.0, 0, 0, 0])) < 1e-9, w_C


def test_low_pass_step_response_is_exact():
    """A load applied from t = 0 through a 20 Hz filter gives (1 - exp(-2π 20 (t_k + T))) of the final value.

    The plant steps (unrestricted update) before the sensor samples at the
    same instant, so the sample at t_0 = 0 already reads the step [0, T) that
    carries the load: sample k holds the data of time t_k + T, and with the
    filter starting at 0 its output is the continuous response at that time.
    """
    rig = Rig(
        configs=[IDEAL, ForceTorqueSensorConfig(cutoff_hz=20.0)],
        gravity=False,
        f_C=(3.0, -4.5, 7.25),
        tau_C=(0.1, 0.2, -0.3),
    )
    final_S, final_C = rig.read_sample(0, i=0)  # the unfiltered sensor sees the load at the first sample
    assert np.max(np.abs(final_C - [3.0, -4.5, 7.25, 0.1, 0.2, -0.3])) < 1e-9, final_C
    for k in range(0, 40):
        ideal_S, _ = rig.read_sample(k, i=0)
        w_S, w_C = rig.read_sample(k, i=1)
        gain = 1.0 - math.exp(-2 * math.pi * 20.0 * (k + 1) * T)
        assert np.array_equal(ideal_S, final_S)
        assert np.max(np.abs(w_S - gain * final_S)) < 1e-9, (k, w_S, gain * final_S)
        assert np.max(np.abs(w_C - gain * final_C)) < 1e-9, (k, w_C)
    assert gain > 0.99  # the filter has converged by the end


def test_noise_statistics_and_determinism():
    """Seeded Gaussian noise: requested std (5 %) and zero mean (4σ/√N); same seed same, other seed other."""
    std = np.array([0.5, 0.5, 1.0, 0.01, 0.01, 0.02])
    noisy = ForceTorqueSensorConfig(noise_std=list(std), seed=7)
    rig = Rig(configs=[IDEAL, noisy, dataclasses.replace(noisy), dataclasses.replace(noisy, seed=8)], log=True)
    rig.simulator.AdvanceTo(5.1)
    # Row 0 is published at initialisation, before the first update (the default state, zeros).
    data = [log.FindLog(rig.context).data().T[1:] for log in rig.logs]
    noise = data[1] - data[0]
    n = noise.shape[0]
    assert n >= 5000
    assert np.all(np.abs(noise.std(axis=0) / std - 1) < 0.05), noise.std(axis=0) / std
    assert np.all(np.abs(noise.mean(axis=0)) < 4 * std / math.sqrt(n)), noise.mean(axis=0)
    assert np.array_equal(data[1], data[2])  # another sensor instance with the same seed
    assert not np.any(np.all(noise[4096:] == noise[: n - 4096], axis=1))  # no repeat after a block
    different = data[3] - data[0]
    assert not np.any(np.isclose(different, noise, rtol=0, atol=1e-12).all(axis=1))
    # A fresh context starts the stream again: identical samples.
    rig.new_simulator()
    rig.simulator.AdvanceTo(0.3)
    again = [log.FindLog(rig.context).data().T[1:] for log in rig.logs]
    m = again[1].shape[0]
    assert m > 250 and np.array_equal(again[1], data[1][:m])


def test_bias_and_saturation():
    """The bias is added to the reading, and the biased reading is clipped per axis to the range."""
    bias = [0.5, -1.0, 2.0, 0.01, -0.02, 0.03]
    limits = [5.0, 0.0, 5.0, 0.05, math.inf, 0.01]  # 0 and inf: no limit on that axis
    rig = Rig(
        configs=[
            IDEAL,
            ForceTorqueSensorConfig(bias=bias),
            ForceTorqueSensorConfig(saturation=limits),
            ForceTorqueSensorConfig(bias=bias, saturation=limits),
        ],
        gravity=False,
        f_C=(8.0, -2.0, -12.0),
        tau_C=(0, 0, 0.02),
    )
    X_SC = rig.X(rig.robot.ft_sensor, rig.robot.tool_tip)
    true_S, _ = rig.read_sample(3, i=0)
    bound = np.array([5.0, np.inf, 5.0, 0.05, np.inf, 0.01])
    clipped = np.clip(true_S, -bound, bound)
    assert np.sum(clipped != true_S) >= 3  # the load really exceeds the range on some axes
    expected = [true_S, true_S + bias, clipped, np.clip(true_S + bias, -bound, bound)]
    for i, expected_S in enumerate(expected):
        w_S, w_C = rig.read_sample(3, i=i)
        assert np.max(np.abs(w_S - expected_S)) < 1e-12, (i, w_S, expected_S)
        assert np.max(np.abs(w_C - shift_S_to_C(X_SC, expected_S))) < 1e-12, (i, w_C)


@pytest.mark.parametrize(
    "field, value",
    [
        ("noise_std", [0.1, 0.1, -0.1, 0, 0, 0]),
        ("noise_std", [0.1, 0.1, 0.1]),
        ("bias", [0.0] * 5),
        ("saturation", [1, 1, 1, 1, 1, -1]),
        ("period", 0.0),
        ("cutoff_hz", -1.0),
        ("seed", -3),
    ],
)
def test_config_validation_names_the_field(field, value):
    """A negative std, a wrong length or an out-of-range value raises ValueError naming the field."""
    with pytest.raises(ValueError, match=field):
        ForceTorqueSensorConfig(**{field: value})


def test_yaml_config_is_validated_by_the_sensor():
    """A YAML-loaded config round-trips, and a bad one (the loader skips __post_init__) is refused."""
    good = yaml_load_typed(
        schema=ForceTorqueSensorConfig,
        data="""
        period: 0.002
        gravity_compensation: true
        bias: [1, 2, 3, 0.1, 0.2, 0.3]
        noise_std: [0.5, 0.5, 1, 0.01, 0.01, 0.02]
        seed: 4
        cutoff_hz: 20
        saturation: [.inf, .inf, 100, 0, 0, 0]
    """,
    )
    assert good.saturation[2] == 100 and good.gravity_compensation and good.period == 0.002
    bad = yaml_load_typed(schema=ForceTorqueSensorConfig, data="noise_std: [0.5, 0.5, -1, 0, 0, 0]")
    rig = Rig(configs=[good])
    with pytest.raises(ValueError, match="noise_std"):
        ForceTorqueSensor(rig.plant, rig.robot, bad)


def test_filter_starts_at_the_initial_load():
    """With a filter the sensor starts settled: the weight without compensation, zero with it."""
    rig = Rig(
        configs=[
            ForceTorqueSensorConfig(cutoff_hz=2.0),
            ForceTorqueSensorConfig(cutoff_hz=2.0, gravity_compensation=True),
        ],
        q=Q_B,
    )
    rig.simulator.Initialize()
    weight = weight_wrench_S(rig)
    for k in (0, 20):
        raw, _ = rig.read_sample(k, 0)
        compensated, _ = rig.read_sample(k, 1)
        assert np.allclose(raw, weight, atol=1e-9)
        assert np.allclose(compensated, 0.0, atol=1e-9)


@fixed_input_test(WeldReader)
def test_weld_reader_outputs_reaction_pose_and_noise():
    """WeldReader, the sensor's Python part: [τ; f] of the weld's reaction on its child at Jc (the load at C moved
    there, negated), the child body's pose X_WB (3×4, row-major) and the noise and outlier of sample k; on its
    own, with the plant's outputs fixed on its inputs, the same reading."""
    f_C, tau_C, k, std, seed = (
        np.array([3.0, -4.5, 7.25]),
        np.array([0.3, -0.2, 0.45]),
        5,
        [0.5, 1, 2, 0.1, 0.2, 0.3],
        7,
    )
    outlier = [1.0, -2.0, 3.0, 0.0, 0.1, 0.0]
    config = ForceTorqueSensorConfig(gravity_compensation=True, noise_std=std, seed=seed, outliers=[[k * T] + outlier])
    rig = Rig(configs=[config], gravity=False, f_C=f_C, tau_C=tau_C)
    reader = rig.sensors[0].GetSubsystemByName("reader")
    assert isinstance(reader, WeldReader)
    rig.simulator.AdvanceTo((k + 0.25) * T)
    reading = reader.GetOutputPort("reading").Eval(reader.GetMyContextFromRoot(rig.context))
    plant, pc = rig.plant, rig.plant_context
    child = plant.GetBodyByName("ft_sensor_body", rig.robot.instance)
    weld = next(
        plant.get_joint(i)
        for i in plant.GetJointIndices(rig.robot.instance)
        if plant.get_joint(i).child_body().index() == child.index()
    )
    X_JcC = plant.CalcRelativeTransform(pc, weld.frame_on_child(), rig.robot.tool_tip)
    f_Jc = X_JcC.rotation().matrix() @ f_C
    tau_Jc = X_JcC.rotation().matrix() @ tau_C + np.cross(X_JcC.translation(), f_Jc)
    np.testing.assert_allclose(reading[:6], -np.concatenate([tau_Jc, f_Jc]), rtol=0, atol=1e-9)
    np.testing.assert_allclose(
        reading[6:18], plant.EvalBodyPoseInWorld(pc, child).GetAsMatrix34().ravel(), rtol=0, atol=1e-15
    )
    z_k = np.random.default_rng([seed, k // 4096]).standard_normal((4096, 6))[k % 4096]
    np.testing.assert_allclose(reading[18:], np.asarray(std) * z_k + outlier, rtol=0, atol=1e-15)
    alone = reader.CreateDefaultContext()
    alone.SetTime(rig.context.get_time())
    for name, port in (
        ("reaction_forces", plant.get_reaction_forces_output_port()),
        ("body_poses", plant.get_body_poses_output_port()),
    ):
        value = port.Allocate()
        value.set_value(port.Eval(pc))
        reader.GetInputPort(name).FixValue(alone, value)
    np.testing.assert_array_equal(reader.GetOutputPort("reading").Eval(alone), reading)
