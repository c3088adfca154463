"""The PUMA 560 model against independent calculations written here.

Nothing in this file trusts Drake or the package's own kinematics: the DH table,
the link parameters and the end-effector parts are typed again below from
models/puma560/README.md, forward kinematics is the DH product, the mass matrix
is the Jacobian sum  D = sum_i (m_i Jv_i^T Jv_i + Jw_i^T I_i Jw_i) + diag(G^2 Jm)
and gravity is the gradient of the potential energy.
"""

import subprocess
import sys

import numpy as np
import pytest

from drake_hfp.robots.puma560.model import JOINT_NAMES, add_puma560, make_robot_plant

# Standard DH (d, a, alpha) of the PUMA 560 (Corke's toolbox / issue table).
DH = [
    (0.6718, 0.0, np.pi / 2),
    (0.0, 0.4318, 0.0),
    (0.15005, 0.0203, -np.pi / 2),
    (0.4318, 0.0, np.pi / 2),
    (0.0, 0.0, -np.pi / 2),
    (0.0, 0.0, 0.0),
]
# mass, centre of mass in DH frame i, principal inertia about it (DH frame axes)
LINKS = [
    (13.0, (0.0, 0.0, 0.0), (0.18, 0.35, 0.18)),
    (17.4, (-0.3638, 0.006, 0.2275), (0.13, 0.524, 0.539)),
    (4.8, (-0.0203, -0.0141, 0.070), (0.0685, 0.0835, 0.0150)),
    (0.82, (0.0, 0.019, 0.0), (1.8e-3, 1.3e-3, 1.8e-3)),
    (0.34, (0.0, 0.0, 0.0), (0.3e-3, 0.4e-3, 0.3e-3)),
    (0.09, (0.0, 0.0, 0.032), (0.15e-3, 0.15e-3, 0.04e-3)),
]
ROTOR = [(200e-6, 62.6111), (200e-6, 107.815), (200e-6, 53.7063), (33e-6, 76.0364), (33e-6, 71.923), (33e-6, 76.686)]
QLIM_DEG = [(-160, 160), (-45, 225), (-225, 45), (-110, 170), (-100, 100), (-266, 266)]
FLANGE = 0.05625
SENSOR = dict(radius=0.0335, length=0.025, density=2700.0)
TOOL_TIP_FROM_WRIST = 0.12
GRAVITY = np.array([0.0, 0.0, -9.81])


def dh(theta, d, a, alpha):
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1.0]])


def dh_frames(q):
    """Poses of DH frames 0..6 in frame 0."""
    T = [np.eye(4)]
    for qi, (d, a, alpha) in zip(q, DH):
        T.append(T[-1] @ dh(qi, d, a, alpha))
    return T


def end_effector_parts():
    """(mass, com in frame 6, inertia about com in frame-6 axes) of sensor and tool."""
    r, L, rho = SENSOR["radius"], SENSOR["length"], SENSOR["density"]
    m = rho * np.pi * r * r * L
    Is = np.diag([m * (3 * r * r + L * L) / 12] * 2 + [m * r * r / 2])
    parts = [(m, np.array([0, 0, FLANGE + L / 2]), Is)]
    # tool: aluminium disc r 0.03 t 0.008, aluminium rod r 0.008, steel ball r 0.01 at the tip
    face = FLANGE + L
    tool_len = TOOL_TIP_FROM_WRIST - face
    pieces = []
    md = 2700 * np.pi * 0.03**2 * 0.008
    pieces.append((md, face + 0.004, np.diag([md * (3 * 0.03**2 + 0.008**2) / 12] * 2 + [md * 0.03**2 / 2])))
    rod = tool_len - 0.008
    mr = 2700 * np.pi * 0.008**2 * rod
    pieces.append((mr, face + 0.008 + rod / 2, np.diag([mr * (3 * 0.008**2 + rod**2) / 12] * 2 + [mr * 0.008**2 / 2])))
    mb = 7850 * 4 / 3 * np.pi * 0.01**3
    pieces.append((mb, TOOL_TIP_FROM_WRIST, np.eye(3) * 0.4 * mb * 0.01**2))
    for mass, z, inertia in pieces:
        parts.append((mass, np.array([0, 0, z]), inertia))
    return parts


def bodies(q):
    """(mass, com in frame 0, rotational inertia about com in frame 0, index of its link)."""
    T = dh_frames(q)
    out = []
    for i, (m, c, I) in enumerate(LINKS, start=1):
        R, p = T[i][:3, :3], T[i][:3, 3]
        out.append((m, p + R @ np.array(c), R @ np.diag(I) @ R.T, i))
    R6, p6 = T[6][:3, :3], T[6][:3, 3]
    for m, c, I in end_effector_parts():
        out.append((m, p6 + R6 @ c, R6 @ I @ R6.T, 6))
    return out


def point_jacobian(q, point, link):
    """Geometric Jacobian (v; w) of a point rigidly on `link`, in frame 0."""
    T = dh_frames(q)
    J = np.zeros((6, 6))
    for j in range(link):
        z, o = T[j][:3, 2], T[j][:3, 3]
        J[:3, j] = np.cross(z, point - o)
        J[3:, j] = z
    return J


def mass_matrix(q):
    D = np.zeros((6, 6))
    for m, c, I, link in bodies(q):
        J = point_jacobian(q, c, link)
        D += m * J[:3].T @ J[:3] + J[3:].T @ I @ J[3:]
    return D + np.diag([jm * g * g for jm, g in ROTOR])


def gravity_generalized_forces(q):
    """tau_g = -dV/dq, V = -sum m g.c (what Drake's CalcGravityGeneralizedForces returns)."""
    tau = np.zeros(6)
    for m, c, _, link in bodies(q):
        tau += point_jacobian(q, c, link)[:3].T @ (m * GRAVITY)
    return tau


def potential_energy(q):
    return -sum(m * GRAVITY @ c for m, c, _, _ in bodies(q))


def random_configurations(n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = np.radians(np.array(QLIM_DEG)).T
    return rng.uniform(lo, hi, size=(n, 6))


@pytest.fixture(scope="module")
def robot():
    return make_robot_plant()


@pytest.fixture(scope="module")
def context(robot):
    return robot.plant.CreateDefaultContext()


def test_model_loads_without_warnings():
    """Loading the model (strict parsing) prints nothing on stdout or stderr."""
    code = (
        "from drake_hfp.robots.puma560.model import make_robot_plant; make_robot_plant();"
        "from pydrake.multibody.plant import MultibodyPlant;"
        "from drake_hfp.robots.puma560.model import add_puma560;"
        "p = MultibodyPlant(0.001); add_puma560(p); p.Finalize()"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout == "" and result.stderr == ""


def test_model_file_is_what_the_generator_writes():
    """The committed SDFormat file matches tools/make_puma560_sdf.py."""
    import importlib.util
    import pathlib

    root = pathlib.Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("make_sdf", root / "tools" / "make_puma560_sdf.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.OUT.read_text() == module.model_sdf()


# Effort limits (N m, Armstrong, Khatib & Burdick 1986) and load-referenced speed limits
# (rad/s, Corke 1996, Tables 2.18 and 2.21), as models/puma560/README.md gives them.
EFFORT_LIMITS = (97.6, 186.4, 89.4, 24.2, 20.1, 21.3)
SPEED_LIMITS = (1.92, 1.51, 2.40, 5.34, 5.09, 5.74)


def test_joints_limits_and_actuators(robot):
    """Joint order, position, speed and effort limits, rotor inertia and gear ratios are the published ones."""
    plant = robot.plant
    assert plant.num_positions() == 6 and plant.num_actuators() == 6
    for i, name in enumerate(JOINT_NAMES):
        joint = plant.GetJointByName(name)
        assert joint.position_start() == i
        lo, hi = np.radians(QLIM_DEG[i])
        assert joint.position_lower_limits()[0] == pytest.approx(lo, abs=1e-12)
        assert joint.position_upper_limits()[0] == pytest.approx(hi, abs=1e-12)
        actuator = plant.GetJointActuatorByName(name)
        assert actuator.default_rotor_inertia() == pytest.approx(ROTOR[i][0], rel=1e-12)
        assert actuator.default_gear_ratio() == pytest.approx(ROTOR[i][1], rel=1e-12)
        assert actuator.effort_limit() == pytest.approx(EFFORT_LIMITS[i], rel=1e-12)
        assert joint.velocity_upper_limits()[0] == pytest.approx(SPEED_LIMITS[i], rel=1e-12)
        assert joint.velocity_lower_limits()[0] == pytest.approx(-SPEED_LIMITS[i], rel=1e-12)


def _robot_in_scene(with_floor_box: bool):
    from pydrake.geometry import AddRigidHydroelasticProperties, Box, ProximityProperties
    from pydrake.math import RigidTransform
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.001)
    robot = add_puma560(plant)
    if with_floor_box:
        props = ProximityProperties()
        AddRigidHydroelasticProperties(0.01, props)
        plant.RegisterCollisionGeometry(
            plant.world_body(), RigidTransform([0.55, 0.0, 0.25]), Box(0.4, 0.4, 0.1), "box", props
        )
    plant.set_contact_model(plant.get_contact_model().__class__.kHydroelastic)
    plant.Finalize()
    return builder.Build(), plant, scene_graph, robot


def test_only_the_ball_collides():
    """The robot's only collision geometry is a sphere of radius 1 cm centred at tool_tip."""
    _, plant, scene_graph, robot = _robot_in_scene(with_floor_box=False)
    inspector = scene_graph.model_inspector()
    geometries = [
        g for b in plant.GetBodyIndices(robot.instance) for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))
    ]
    assert len(geometries) == 1
    (gid,) = geometries
    assert plant.GetBodyFromFrameId(inspector.GetFrameId(gid)).index() == robot.tool_tip.body().index()
    shape = inspector.GetShape(gid)
    assert type(shape).__name__ == "Sphere" and shape.radius() == pytest.approx(0.01)
    X_BG = inspector.GetPoseInFrame(gid)
    X_BC = robot.tool_tip.GetFixedPoseInBodyFrame()
    assert np.allclose(X_BG.translation(), X_BC.translation(), atol=1e-12)
    friction = inspector.GetProximityProperties(gid).GetProperty("material", "coulomb_friction")
    assert friction.static_friction() == 0 and friction.dynamic_friction() == 0


def test_tool_ball_is_compliant_hydroelastic():
    """Pressed into a rigid hydroelastic box, the ball gives a hydroelastic contact surface.

    Two rigid geometries would give none, so this proves the ball is compliant.
    """
    from pydrake.geometry import HydroelasticContactRepresentation

    diagram, plant, scene_graph, robot = _robot_in_scene(with_floor_box=True)
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    from drake_hfp.robots.puma560.model import RobotKinematics

    # Tool straight down over the table top (W z = 0.3): ball centre 5 mm above it.
    q = RobotKinematics(robot).ik([0.55, 0.0, 0.3 + 0.005 - DH[0][0], 0.0, 0.0, 0.0])
    plant.SetPositions(plant_context, q)
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
    surfaces = query.ComputeContactSurfaces(HydroelasticContactRepresentation.kPolygon)
    assert len(surfaces) == 1
    normal = surfaces[0].face_normal(0)
    assert abs(abs(normal[2]) - 1.0) < 1e-6


@pytest.mark.parametrize("q", random_configurations(25, seed=1))
def test_forward_kinematics_matches_dh(robot, context, q):
    """Every link frame and tool_tip match the DH product (< 1e-9 m, 1e-9 rotation)."""
    plant = robot.plant
    plant.SetPositions(context, q)
    T = dh_frames(q)
    for i in range(1, 7):
        X = plant.CalcRelativeTransform(context, robot.base, plant.GetFrameByName(f"link{i}"))
        assert np.allclose(X.GetAsMatrix4(), T[i], atol=1e-9)
    X_BC = plant.CalcRelativeTransform(context, robot.base, robot.tool_tip)
    expected = T[6] @ np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, TOOL_TIP_FROM_WRIST], [0, 0, 0, 1]])
    assert np.allclose(X_BC.GetAsMatrix4(), expected, atol=1e-9)


def test_task_frame_is_at_the_shoulder(robot, context):
    """The task frame sits on the joint-1 axis at the joint-2 height, axes parallel to the base."""
    X = robot.plant.CalcRelativeTransform(context, robot.base, robot.task)
    assert np.allclose(
        X.GetAsMatrix4(),
        dh_frames(np.zeros(6))[0] @ np.diag([1, 1, 1, 1.0])
        + np.array([[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, DH[0][0]], [0, 0, 0, 0]]),
        atol=1e-12,
    )
    # the joint-2 axis passes through it
    T1 = dh_frames(np.zeros(6))[1]
    assert np.allclose(T1[:3, 3], X.translation(), atol=1e-12)


@pytest.mark.parametrize("q", random_configurations(10, seed=2))
def test_mass_matrix_matches_jacobian_sum(robot, context, q):
    """D(q) equals the Jacobian-sum mass matrix with rotor terms G^2 Jm; it is SPD."""
    plant = robot.plant
    plant.SetPositions(context, q)
    D = plant.CalcMassMatrix(context)
    assert np.allclose(D, D.T, atol=1e-12)
    assert np.linalg.eigvalsh(D).min() > 0
    assert np.allclose(D, mass_matrix(q), atol=1e-9, rtol=1e-9)


def test_mass_matrix_diagonal_holds_rotor_terms(robot, context):
    """Zeroing the rotor inertias lowers D's diagonal by exactly G^2 Jm per joint."""
    plant = robot.plant
    q = random_configurations(1, seed=3)[0]
    plant.SetPositions(context, q)
    D = plant.CalcMassMatrix(context).copy()
    local = plant.CreateDefaultContext()
    plant.SetPositions(local, q)
    for name in JOINT_NAMES:
        plant.GetJointActuatorByName(name).SetRotorInertia(local, 0.0)
    D0 = plant.CalcMassMatrix(local)
    assert np.allclose(D - D0, np.diag([jm * g * g for jm, g in ROTOR]), atol=1e-12)


@pytest.mark.parametrize(
    "q", list(random_configurations(8, seed=4)) + [np.zeros(6), np.array([0, np.pi / 2, -np.pi / 2, 0, 0, 0])]
)
def test_gravity_matches_energy_gradient(robot, context, q):
    """Drake's gravity generalised forces equal -dV/dq, both analytically and by finite differences."""
    plant = robot.plant
    plant.SetPositions(context, q)
    tau_g = plant.CalcGravityGeneralizedForces(context)
    assert np.allclose(tau_g, gravity_generalized_forces(q), atol=1e-9)
    h = 1e-6
    fd = np.array([-(potential_energy(q + h * e) - potential_energy(q - h * e)) / (2 * h) for e in np.eye(6)])
    assert np.allclose(tau_g, fd, atol=1e-6)


def test_total_mass(robot):
    """The robot's moving mass is links + sensor + tool as tabulated."""
    plant = robot.plant
    moving = sum(
        plant.get_body(b).default_mass()
        for b in plant.GetBodyIndices(robot.instance)
        if plant.get_body(b).name() != "base_link"
    )
    expected = sum(m for m, _, _ in LINKS) + sum(p[0] for p in end_effector_parts())
    assert moving == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("name", ["table_tool_hybrid", "arms/ur5_table"])
def test_relaxation_time_reaches_the_ball_and_the_surface_only_when_set(name):
    """ball.relaxation_time and a surface material's become SAP's "material/relaxation_time" property of the
    ball and the surface geometry; unset, neither geometry has one (Drake's default then applies)."""
    from drake_hfp.scenario.loading import load_scenario
    from drake_hfp.station import build_diagram

    def taus(overrides):
        built = build_diagram(load_scenario(name, overrides))
        inspector = built.scene_graph.model_inspector()
        found = {}
        for gid in inspector.GetAllGeometryIds():
            props = inspector.GetProximityProperties(gid)
            if props is not None:
                found[inspector.GetName(gid)] = props.GetPropertyOrDefault("material", "relaxation_time", None)
        return found

    unset = taus([])
    assert set(unset.values()) == {None}, unset
    given = taus(["ball.relaxation_time=0.003", "surfaces[0].material.relaxation_time=0.002"])
    ball = [name for name in given if name.endswith("::ball")]
    assert len(ball) == 1 and given[ball[0]] == 0.003, given
    assert given["surface_0_collision"] == 0.002


def test_a_negative_relaxation_time_names_its_field():
    from drake_hfp.common.errors import ScenarioError
    from drake_hfp.scenario.loading import load_scenario

    with pytest.raises(ScenarioError, match=r"ball.*relaxation_time must be >= 0"):
        load_scenario("table_tool_hybrid", ["ball.relaxation_time=-0.001"])
    with pytest.raises(ScenarioError, match=r"surfaces\[0\]: Box\.material\.relaxation_time must be >= 0"):
        load_scenario("table_tool_hybrid", ["surfaces[0].material.relaxation_time=-0.001"])
