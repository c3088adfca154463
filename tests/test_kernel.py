"""The compiled kinematics/dynamics kernel agrees with the MultibodyPlant it is built from.

The independent calculation is Drake's own queries on the same plant and
context: CalcRelativeTransform, CalcJacobianSpatialVelocity,
CalcBiasSpatialAcceleration, CalcInverseDynamics (with the force elements:
gravity, joint damping), CalcMassMatrix, CalcBiasTerm, CalcGravityGeneralizedForces.
"""

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    JacobianWrtVariable,
    MultibodyForces,
    PrismaticJoint,
    RevoluteJoint,
    RotationalInertia,
    SpatialInertia,
    WeldJoint,
)

from drake_hfp.control.model import ControllerModel, ModelErrorConfig
from drake_hfp.kernel.algorithms import (
    bias_term,
    gravity_forces,
    inverse_dynamics,
    mass_matrix,
    rnea,
    update_tool_kinematics,
)
from drake_hfp.kernel.from_plant import kernel_model_from_plant
from drake_hfp.kernel.model import KernelData, data_shapes, data_views, make_data, model_shapes, model_views, pack_model
from drake_hfp.robots.puma560.model import make_robot_plant

RTOL = 1e-9
V_FIRST = [3, 4, 5, 0, 1, 2]  # Drake's [ω; v] rows → the kernel's (v; ω)
X_ST_MOVED = RigidTransform(RollPitchYaw(0.3, -0.2, 1.1), [0.25, -0.4, 0.15])
ERRORS = ModelErrorConfig(link_mass_scale=[1.1, 0.8, 1.25, 0.9, 1.3, 0.7], tool_mass_scale=1.4)


def assert_rel(actual, expected, what):
    """max |actual − expected| ≤ RTOL · max |expected|."""
    scale = max(float(np.max(np.abs(expected))), 1e-12)
    error = float(np.max(np.abs(np.asarray(actual) - expected)))
    assert error <= RTOL * scale, f"{what}: max error {error:.3g}, relative {error / scale:.3g}"


def random_states(count, n=6, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield rng.uniform(-np.pi, np.pi, n), rng.uniform(-3.0, 3.0, n), rng.uniform(-10.0, 10.0, n)


def check_against_plant(plant, context, tool, task, model, data, q, v, a):
    """Every kernel result at (q, v, a) against the plant's query at the same state."""
    views = data_views(model, data)
    plant.SetPositionsAndVelocities(context, np.concatenate([q, v]))
    update_tool_kinematics(model, data, q, v)
    X_TC = plant.CalcRelativeTransform(context, task, tool)
    assert_rel(views.p_TC, X_TC.translation(), "p_TC")
    assert_rel(views.R_TC, X_TC.rotation().matrix(), "R_TC")
    for frame, J, Jdotv in ((task, views.J_T, views.Jdotv_T), (tool, views.J_C, views.Jdotv_C)):
        J_drake = plant.CalcJacobianSpatialVelocity(context, JacobianWrtVariable.kV, tool, np.zeros(3), task, frame)
        A_drake = plant.CalcBiasSpatialAcceleration(
            context, JacobianWrtVariable.kV, tool, np.zeros(3), task, frame
        ).get_coeffs()
        assert_rel(J, J_drake[V_FIRST], f"J expressed in {frame.name()}")
        assert_rel(Jdotv, A_drake[V_FIRST], f"J̇q̇ expressed in {frame.name()}")
    forces = MultibodyForces(plant)
    plant.CalcForceElementsContribution(context, forces)
    assert_rel(
        inverse_dynamics(model, data, a, True), plant.CalcInverseDynamics(context, a, forces), "inverse dynamics"
    )
    assert_rel(mass_matrix(model, data), plant.CalcMassMatrix(context), "mass matrix")
    assert_rel(gravity_forces(model, data), plant.CalcGravityGeneralizedForces(context), "gravity forces")
    assert_rel(bias_term(model, data), plant.CalcBiasTerm(context), "bias term")
    assert_rel(rnea(model, data, q, v, a), plant.CalcInverseDynamics(context, a, forces), "rnea")


@pytest.mark.parametrize(
    "X_ST, errors",
    [(None, None), (None, ERRORS), (X_ST_MOVED, None), (X_ST_MOVED, ERRORS)],
    ids=["exact", "mass-errors", "moved-task-frame", "moved-and-mass-errors"],
)
def test_kernel_matches_the_controller_plant(X_ST, errors):
    """At 40 random states: pose, Jacobians and J̇q̇ in T and C, inverse dynamics, D, C q̇, τ_g agree to 1e-9."""
    model = ControllerModel(X_ST, errors)  # its plant and context, mass errors applied
    plant, context, robot = model.plant, model.context, model.robot
    data = make_data(model.kernel_model)
    for q, v, a in random_states(40):
        check_against_plant(plant, context, robot.tool_tip, robot.task, model.kernel_model, data, q, v, a)


def test_kernel_model_holds_the_plants_parameters():
    """Masses (with the model errors), reflected rotor inertia J_m G², gravity and X_ST come from the plant."""
    exact, wrong = ControllerModel(), ControllerModel(X_ST_MOVED, ERRORS)
    m_exact, m_wrong = model_views(exact.kernel_model), model_views(wrong.kernel_model)
    np.testing.assert_allclose(m_wrong.mass[:5] / m_exact.mass[:5], ERRORS.link_mass_scale[:5], rtol=1e-12)
    tool = [wrong.plant.GetBodyByName(name).get_mass(wrong.context) for name in ("link6", "ft_sensor_body", "tool")]
    assert m_wrong.mass[5] == pytest.approx(sum(tool), rel=1e-12)
    plant, context = exact.plant, exact.context
    rotor = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices()]
    expected = [a.rotor_inertia(context) * a.gear_ratio(context) ** 2 for a in rotor]
    np.testing.assert_allclose(m_exact.reflected_inertia, expected, rtol=1e-12)
    assert expected[0] == pytest.approx(0.0002 * 62.6111**2)
    np.testing.assert_array_equal(m_exact.gravity_W, [0.0, 0.0, -9.81])
    X_WT = wrong.plant.CalcRelativeTransform(wrong.context, wrong.plant.world_frame(), wrong.robot.task)
    np.testing.assert_allclose(m_wrong.p_WT, X_WT.translation(), atol=1e-15)


def test_kernel_includes_joint_damping_as_drake_does():
    """A damped joint: inverse dynamics adds d q̇ as CalcInverseDynamics with the force elements does."""
    robot = make_robot_plant()
    plant = robot.plant
    context = plant.CreateDefaultContext()
    for i, d in enumerate([0.0, 3.0, 0.5, 0.0, 0.2, 1.0]):
        plant.GetJointByName(f"joint{i + 1}").SetDamping(context, d)
    model = kernel_model_from_plant(plant, context, tool_frame=robot.tool_tip, task_frame=robot.task)
    data = make_data(model)
    for q, v, a in random_states(5, seed=1):
        check_against_plant(plant, context, robot.tool_tip, robot.task, model, data, q, v, a)


def branched_plant():
    """A small tree: world → A (revolute z); A → B (revolute x) → welded E; A → C (revolute y); tool on C."""
    plant = MultibodyPlant(0.0)
    rng = np.random.default_rng(7)

    def body(name):
        mass = rng.uniform(0.5, 3.0)
        central = RotationalInertia(0.02, 0.03, 0.04, 0.001, -0.002, 0.003) * mass
        return plant.AddRigidBody(name, SpatialInertia.MakeFromCentralInertia(mass, rng.uniform(-0.1, 0.1, 3), central))

    A, B, C, E = body("A"), body("B"), body("C"), body("E")
    X = lambda rpy, p: RigidTransform(RollPitchYaw(*rpy), p)  # noqa: E731
    base = plant.AddFrame(FixedOffsetFrame("base", plant.world_frame(), X([0.1, 0.0, 0.2], [0.0, 0.1, 0.5])))
    plant.AddJoint(RevoluteJoint("jA", base, A.body_frame(), [0.0, 0.0, 1.0]))
    on_A = plant.AddFrame(FixedOffsetFrame("on_A", A.body_frame(), X([0.3, 0.2, -0.1], [0.2, 0.0, 0.1])))
    plant.AddJoint(RevoluteJoint("jB", on_A, B.body_frame(), [1.0, 0.0, 0.0]))
    on_A2 = plant.AddFrame(FixedOffsetFrame("on_A2", A.body_frame(), X([0.0, -0.4, 0.2], [-0.1, 0.3, 0.0])))
    on_C = plant.AddFrame(FixedOffsetFrame("on_C", C.body_frame(), X([0.1, 0.1, 0.1], [0.05, 0.0, -0.2])))
    plant.AddJoint(RevoluteJoint("jC", on_A2, on_C, [0.0, 0.6, 0.8]))
    plant.AddJoint(WeldJoint("wE", B.body_frame(), E.body_frame(), X([0.5, 0.0, 0.0], [0.0, 0.0, 0.3])))
    tool = plant.AddFrame(FixedOffsetFrame("tool", C.body_frame(), X([0.0, 0.2, 0.0], [0.0, 0.0, 0.25])))
    task = plant.AddFrame(FixedOffsetFrame("task", plant.world_frame(), X([0.0, 0.0, 0.7], [0.3, 0.0, 0.0])))
    for name in ("jA", "jB", "jC"):
        plant.AddJointActuator(name, plant.GetJointByName(name))
    plant.Finalize()
    context = plant.CreateDefaultContext()
    for i, index in enumerate(plant.GetJointActuatorIndices()):
        plant.get_joint_actuator(index).SetRotorInertia(context, 1e-4 * (i + 1))
        plant.get_joint_actuator(index).SetGearRatio(context, 10.0 + i)
    return plant, context, tool, task


def test_kernel_handles_a_branched_tree_with_welds_and_offset_frames():
    """A branched tree (sibling joints, a welded body, offset joint frames): every result agrees with the plant."""
    plant, context, tool, task = branched_plant()
    model = kernel_model_from_plant(plant, context, tool_frame=tool, task_frame=task)
    np.testing.assert_array_equal(model_views(model).parent, [-1, 0, 0])
    data = make_data(model)
    for q, v, a in random_states(20, n=3, seed=3):
        check_against_plant(plant, context, tool, task, model, data, q, v, a)
    assert np.all(data_views(model, data).J_C[:, 1] == 0.0)  # joint B does not move the tool


def test_kernel_rejects_what_it_cannot_represent():
    """A prismatic joint, or a task frame on a moving body: one ValueError naming it."""
    plant = MultibodyPlant(0.0)
    body = plant.AddRigidBody("slider", SpatialInertia.SolidSphereWithMass(1.0, 0.1))
    plant.AddJoint(PrismaticJoint("slide", plant.world_frame(), body.body_frame(), [1.0, 0.0, 0.0]))
    plant.Finalize()
    with pytest.raises(ValueError, match="slide is a prismatic joint"):
        kernel_model_from_plant(
            plant, plant.CreateDefaultContext(), tool_frame=body.body_frame(), task_frame=plant.world_frame()
        )
    robot = make_robot_plant()
    with pytest.raises(ValueError, match="task frame link3 moves"):
        kernel_model_from_plant(
            robot.plant,
            robot.plant.CreateDefaultContext(),
            tool_frame=robot.tool_tip,
            task_frame=robot.plant.GetFrameByName("link3"),
        )


def test_flat_model_and_workspace_round_trip():
    """pack_model → model_views gives each field back; data_views tiles the workspace exactly once."""
    rng = np.random.default_rng(2)
    n = 4
    shapes = model_shapes(n)
    fields = {name: rng.normal(size=shape) for name, shape in shapes.items()}
    fields["parent"] = np.array([-1, 0, 1, 1])
    model = pack_model(3, **fields)
    views = model_views(model)
    assert views.tool_body == 3
    for name in shapes:
        np.testing.assert_array_equal(getattr(views, name), fields[name], err_msg=name)
    data = make_data(model)
    d = data_views(model, data)
    for i, name in enumerate(KernelData._fields):
        getattr(d, name)[...] = i + 1
    counts = np.bincount(data.astype(int), minlength=len(KernelData._fields) + 1)
    sizes = [getattr(d, name).size for name in KernelData._fields]
    assert counts[0] == 0 and list(counts[1:]) == sizes  # every entry belongs to exactly one field
    for name, shape in data_shapes(n).items():
        assert getattr(d, name).shape == shape, name


def test_kernel_allocates_nothing_per_call():
    """numba's allocation counter is the same after 1 and after 201 calls of every entry point (compiled loop)."""
    script = textwrap.dedent("""
        import numba
        import numpy as np
        from numba.core.runtime import rtsys
        from drake_hfp.kernel.algorithms import (bias_term, frame_kinematics, gravity_forces, inverse_dynamics,
            mass_matrix, rnea, update_kinematics, update_tool_kinematics)
        from drake_hfp.kernel.from_plant import kernel_model_from_plant
        from drake_hfp.control.model import ControllerModel

        @numba.njit
        def steps(m, d, q, v, a, count):
            for _ in range(count):
                update_tool_kinematics(m, d, q, v)
                update_kinematics(m, d, q, v)
                frame_kinematics(m, d)
                inverse_dynamics(m, d, a, True)
                rnea(m, d, q, v, a)
                mass_matrix(m, d)
                gravity_forces(m, d)
                bias_term(m, d)

        cm = ControllerModel()
        args = (cm.kernel_model, cm.kernel_data, np.full(6, 0.3), np.full(6, -0.2), np.full(6, 0.5))
        steps(*args, 1)
        counts = []
        for count in (1, 201):
            before = rtsys.get_allocation_stats()
            steps(*args, count)
            after = rtsys.get_allocation_stats()
            counts.append(after.alloc - before.alloc)
        print(*counts)
    """)
    env = dict(os.environ, NUMBA_NRT_STATS="1")
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]
    once, many = (int(x) for x in result.stdout.split())
    assert many == once  # only the arguments' unboxing, nothing per call
