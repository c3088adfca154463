"""drake_hfp.surfaces: hydroelastic contact with every surface kind, metrics geometry, meshes, errors.

The contact tests build the scenarios' simulation plant (docs/scenarios.md: discrete 1 ms, SAP,
hydroelastic_with_fallback), put the PUMA's compliant ball a few millimetres
into a surface at an IK pose, and read the plant's ContactResults. The plant's
output ports are made live (``SetUseSampledOutputPorts(False)``): sampled
ports, Drake's default, report the last step's results and are empty in a
fresh context.
"""

import dataclasses
import math

import numpy as np
import pytest
from mesh_reference import winding_number
from pydrake.common.yaml import yaml_load_typed
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import (
    AddMultibodyPlantSceneGraph,
    ContactModel,
    DiscreteContactApproximation,
)
from pydrake.systems.framework import DiagramBuilder

from drake_hfp.common.errors import DrakeHfpError, ModelError
from drake_hfp.common.resources import MODELS_DIR
from drake_hfp.math.oat import R_from_oat
from drake_hfp.robots.puma560.model import RobotKinematics, add_puma560, make_robot_plant
from drake_hfp.surfaces.descriptions import (
    Box,
    HollowSphere,
    ParabolicCylinder,
    Plane,
    Surface,
    SurfaceError,
    SurfaceMaterial,
    SurfaceMeshError,
    UserMesh,
)
from drake_hfp.surfaces.kinds import make_surface_geometry, make_surface_mesh
from drake_hfp.surfaces.meshes import TriangleMesh, parabolic_slab_mesh, read_obj, spherical_shell_mesh, write_obj
from drake_hfp.surfaces.registration import add_surface

SURFACE_MODELS = MODELS_DIR / "surfaces"
BALL_RADIUS = 0.01  # m, models/puma560/README.md
DEPTH = 0.003  # m, how far the ball is pushed into the surface
MAX_ANGLE_DEG = 2.0  # facets
HALF_PI = 0.5 * math.pi
WEDGE_SLOPE = math.atan2(0.072794, 0.2)  # wedge.obj: 20° to 6 digits
WEDGE_POSE = [0.4, 0.3, -0.3, 0.0, 0.0, 0.0]


def unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def angle_deg(u, v) -> float:
    return math.degrees(math.acos(np.clip(np.dot(unit(u), unit(v)), -1.0, 1.0)))


def parabola_point(x, y=0.2, a=6.0, b=-3.0):
    """A point of z = a x² + b x and its upward unit normal."""
    return np.array([x, y, a * x * x + b * x]), unit([-(2 * a * x + b), 0.0, 1.0])


@dataclasses.dataclass
class PressCase:
    """A surface, a contact point on it (T), its outward normal (T), and tool OAT angles."""

    surface: Surface
    point: np.ndarray
    normal: np.ndarray
    oat: tuple
    X_ST: RigidTransform | None = None


def _cases() -> dict[str, PressCase]:
    tilted = unit([0.2, 0.0, 1.0])
    p_par, n_par = parabola_point(0.15)
    n_sph = unit([0.0, -0.8, 0.6])  # toward the centre, from (0, 0.4, -0.3)
    n_wedge = np.array([-math.sin(WEDGE_SLOPE), 0.0, math.cos(WEDGE_SLOPE)])
    p_wedge = np.array([WEDGE_POSE[0] + 0.1, WEDGE_POSE[1], WEDGE_POSE[2] + 0.1 * math.tan(WEDGE_SLOPE)])
    table = Box(size=[0.6, 0.6, 0.1], pose=[0.5, 0.35, -0.25, 0.0, 0.0, 0.0])
    compliant = SurfaceMaterial(compliance="compliant", hydroelastic_modulus=1e7, resolution_hint=0.02)
    return {
        # Table top (z = -0.2 in T) at the §5.3 end point, tool straight down.
        "box_table": PressCase(table, np.array([0.5, 0.35, -0.2]), np.array([0.0, 0.0, 1.0]), (0.0, 0.0, 0.0)),
        # The same table, compliant hydroelastic (Drake tessellates it).
        "box_compliant": PressCase(
            dataclasses.replace(table, material=compliant),
            np.array([0.5, 0.35, -0.2]),
            np.array([0.0, 0.0, 1.0]),
            (0.0, 0.0, 0.0),
        ),
        # A tilted plane; with O = -pi/2, T = 0 the approach is a = (-sA, 0, -cA).
        "plane_tilted": PressCase(
            Plane(point=[0.5, 0.35, -0.2], normal=list(tilted)),
            np.array([0.5, 0.35, -0.2]),
            tilted,
            (-HALF_PI, math.atan2(0.2, 1.0), 0.0),
        ),
        # The tilted plane in a task frame turned 0.4 rad about the vertical and moved: X_WT matters.
        "plane_yawed_task_frame": PressCase(
            Plane(point=[0.5, 0.35, -0.2], normal=list(tilted)),
            np.array([0.5, 0.35, -0.2]),
            tilted,
            (-HALF_PI, math.atan2(0.2, 1.0), 0.0),
            X_ST=RigidTransform(RollPitchYaw(0.0, 0.0, 0.4), [0.02, -0.03, 0.05]),
        ),
        # §5.4 parabola z = 6x² - 3x at x = 0.15 (slope -1.2), tool along the normal.
        "parabola": PressCase(ParabolicCylinder(), p_par, n_par, (-HALF_PI, math.atan2(1.2, 1.0), 0.0)),
        # §5.5 sphere's inner face at the thesis start (0, 0.4, -0.3), tool along the outward radial
        # direction a = (0, 0.8, -0.6) = (-sA cT, sT, -cA cT) at O = -pi/2, A = 0, T = atan2(0.8, 0.6).
        "hollow_sphere": PressCase(
            HollowSphere(), np.array([0.0, 0.4, -0.3]), n_sph, (-HALF_PI, 0.0, math.atan2(0.8, 0.6))
        ),
        # The shipped wedge, on the middle of its 20° slope.
        "user_mesh_wedge": PressCase(
            UserMesh(file="wedge.obj", pose=list(WEDGE_POSE)), p_wedge, n_wedge, (-HALF_PI, -WEDGE_SLOPE, 0.0)
        ),
    }


CASES = _cases()


def build_and_press(case: PressCase):
    """Plant + robot + surface; the ball DEPTH deep into the surface at case.point. Returns results."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=1e-3)
    plant.set_contact_model(ContactModel.kHydroelasticWithFallback)
    plant.set_discrete_contact_approximation(DiscreteContactApproximation.kSap)
    plant.SetUseSampledOutputPorts(False)
    robot = add_puma560(plant, X_ST=case.X_ST)
    # Pose of T in W, from a robot-only plant with the same task frame.
    ref = make_robot_plant(X_ST=case.X_ST)
    X_WT = ref.plant.CalcRelativeTransform(ref.plant.CreateDefaultContext(), ref.plant.world_frame(), ref.task)
    handle = add_surface(plant, case.surface, X_WT, "surface", base_dir=SURFACE_MODELS)
    plant.Finalize()
    diagram = builder.Build()

    approach = R_from_oat(case.oat)[:, 2]
    assert angle_deg(approach, -case.normal) < 1e-6, "test setup: the tool must point into the surface"
    p_TC = case.point + (BALL_RADIUS - DEPTH) * case.normal
    q = RobotKinematics(robot).ik(np.concatenate([p_TC, case.oat]))
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, robot.instance, q)
    results = plant.get_contact_results_output_port().Eval(plant_context)
    (ball_id,) = plant.GetCollisionGeometriesForBody(robot.tool_tip.body())
    X_TC = plant.CalcRelativeTransform(plant_context, robot.task, robot.tool_tip)
    return results, handle, ball_id, X_WT, X_TC


@pytest.mark.parametrize("name", list(CASES))
def test_ball_press_gives_one_hydroelastic_contact_along_the_normal(name):
    """Ball 3 mm into the surface: one ball–surface hydroelastic contact, force along the normal (< 2°), outward."""
    case = CASES[name]
    results, handle, ball_id, X_WT, X_TC = build_and_press(case)
    assert np.allclose(X_TC.translation(), case.point + (BALL_RADIUS - DEPTH) * case.normal, atol=1e-9)
    assert results.num_point_pair_contacts() == 0
    assert results.num_hydroelastic_contacts() == 1
    surface = results.hydroelastic_contact_info(0).contact_surface()
    assert {surface.id_M(), surface.id_N()} == {ball_id, handle.collision_ids[0]}
    f_W = handle.contact_force_W(results, ball_id)
    f_T = X_WT.rotation().inverse().multiply(f_W)
    err = angle_deg(f_T, case.normal)
    print(f"{name}: |f| = {np.linalg.norm(f_T):.3f} N, angle to the analytic normal {err:.4f} deg")
    assert np.linalg.norm(f_T) > 1.0
    assert np.dot(f_T, case.normal) > 0.0, "the force must push the ball out of the material"
    assert err < MAX_ANGLE_DEG
    # The metrics geometry agrees: the ball centre is (r - DEPTH) outside, the normal is the same.
    assert handle.geometry.signed_distance(X_TC.translation()) == pytest.approx(BALL_RADIUS - DEPTH, abs=5e-4)
    assert angle_deg(handle.geometry.normal(X_TC.translation()), case.normal) < 0.5
    assert handle.signed_distance_W(X_WT.multiply(X_TC.translation())) == pytest.approx(
        handle.geometry.signed_distance(X_TC.translation())
    )


def test_contact_force_sign_follows_id_M():
    """contact_force_W returns the force on the named geometry: equal and opposite for the two sides."""
    results, handle, ball_id, _, _ = build_and_press(CASES["box_table"])
    f_ball = handle.contact_force_W(results, ball_id)
    assert results.num_hydroelastic_contacts() == 1
    info = results.hydroelastic_contact_info(0)
    F = info.F_Ac_W().translational()
    expected = F if info.contact_surface().id_M() == ball_id else -F
    np.testing.assert_allclose(f_ball, expected)
    assert f_ball[2] > 0  # the table pushes the ball up


# --- metrics geometry ------------------------------------------------------


def test_box_signed_distance_and_normal_hand_values():
    """Box: distance outside, inside and at an edge; normals; the pose's yaw is applied."""
    g = make_surface_geometry(Box(size=[1.0, 1.0, 0.5], pose=[0.0, 0.0, -0.25, 0.0, 0.0, 0.0]))
    assert g.signed_distance([0.1, 0.2, 0.05]) == pytest.approx(0.05)
    np.testing.assert_allclose(g.normal([0.1, 0.2, 0.05]), [0, 0, 1], atol=1e-12)
    assert g.signed_distance([0.1, 0.2, -0.01]) == pytest.approx(-0.01)
    np.testing.assert_allclose(g.normal([0.1, 0.2, -0.01]), [0, 0, 1], atol=1e-12)
    assert g.signed_distance([0.7, 0.0, 0.1]) == pytest.approx(math.hypot(0.2, 0.1))
    np.testing.assert_allclose(g.normal([0.7, 0.0, 0.1]), unit([0.2, 0.0, 0.1]), atol=1e-12)
    yawed = make_surface_geometry(Box(size=[2.0, 1.0, 0.5], pose=[0.0, 0.0, 0.0, 0.0, 0.0, HALF_PI]))
    assert yawed.signed_distance([0.6, 0.0, 0.0]) == pytest.approx(0.1)
    np.testing.assert_allclose(yawed.normal([0.6, 0.0, 0.0]), [1, 0, 0], atol=1e-12)
    assert yawed.signed_distance([0.0, 0.9, 0.0]) == pytest.approx(-0.1)


def test_plane_signed_distance_and_normal_hand_values():
    """Plane: n·(p − point) with a non-unit normal; constant unit normal; vectorised."""
    g = make_surface_geometry(Plane(point=[0.0, 0.0, 1.0], normal=[0.0, 0.0, 2.0]))
    np.testing.assert_allclose(g.signed_distance(np.array([[3.0, 4.0, 1.5], [0.0, 0.0, 0.0]])), [0.5, -1.0])
    np.testing.assert_allclose(g.normal([3.0, 4.0, 1.5]), [0, 0, 1])


def test_parabola_signed_distance_and_normal_hand_values():
    """Parabola z = 6x² − 3x: on, above and below the curve along its normal, and at the nadir."""
    g = make_surface_geometry(ParabolicCylinder())
    p, n = parabola_point(0.15)
    assert g.signed_distance(p) == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(g.normal(p), n, atol=1e-12)
    np.testing.assert_allclose(n, unit([1.2, 0.0, 1.0]))
    assert g.signed_distance(p + 0.02 * n) == pytest.approx(0.02, abs=1e-12)
    np.testing.assert_allclose(g.normal(p + 0.02 * n), n, atol=1e-10)
    assert g.signed_distance(p - 0.01 * n) == pytest.approx(-0.01, abs=1e-12)
    # Nadir (0.25, -0.375); radius of curvature there 1/(2a) = 0.0833 m > 0.075.
    assert g.signed_distance([0.25, 0.0, -0.3]) == pytest.approx(0.075, abs=1e-12)
    np.testing.assert_allclose(g.normal([0.25, 0.0, -0.3]), [0, 0, 1], atol=1e-12)


def test_parabola_distance_matches_dense_sampling_with_a_pose():
    """Parabola with a pose, points beyond the centre of curvature too: equals brute-force sampling."""
    surface = ParabolicCylinder(a=4.0, b=-1.0, pose=[0.1, -0.2, 0.3, 0.2, -0.3, 0.5])
    g = make_surface_geometry(surface)
    rng = np.random.default_rng(7)
    pts_S = np.column_stack([rng.uniform(-0.3, 0.6, 40), rng.uniform(-1, 1, 40), rng.uniform(-0.4, 0.5, 40)])
    X_TS = RigidTransform(RollPitchYaw(surface.pose[3:]), surface.pose[:3])
    pts_T = pts_S @ X_TS.rotation().matrix().T + X_TS.translation()
    xs = np.linspace(-3.0, 3.0, 600001)
    zs = 4.0 * xs**2 - 1.0 * xs
    d_brute = np.array([np.min(np.hypot(xs - px, zs - pz)) for px, _, pz in pts_S])
    sign = np.where(pts_S[:, 2] > 4.0 * pts_S[:, 0] ** 2 - pts_S[:, 0], 1.0, -1.0)
    np.testing.assert_allclose(g.signed_distance(pts_T), sign * d_brute, atol=2e-5)
    n = g.normal(pts_T)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0)


def test_hollow_sphere_signed_distance_and_normal_hand_values():
    """Hollow sphere, inner face: r − |p − c| and (c − p)/|c − p|."""
    g = make_surface_geometry(HollowSphere(center=[0.0, 0.0, 0.0], radius=0.5))
    assert g.signed_distance([0.0, 0.3, 0.0]) == pytest.approx(0.2)
    np.testing.assert_allclose(g.normal([0.0, 0.3, 0.0]), [0, -1, 0])
    assert g.signed_distance([0.0, 0.0, 0.6]) == pytest.approx(-0.1)
    np.testing.assert_allclose(g.normal([0.0, 0.0, 0.6]), [0, 0, -1])
    g2 = make_surface_geometry(HollowSphere(center=[1.0, 0.0, 0.0], radius=0.5))
    assert g2.signed_distance([1.0, 0.0, -0.4]) == pytest.approx(0.1)


def test_user_mesh_signed_distance_and_normal_hand_values():
    """Wedge mesh: above the slope, inside, below the bottom; normals from the nearest face."""
    g = make_surface_geometry(UserMesh(file="wedge.obj", pose=list(WEDGE_POSE)), base_dir=SURFACE_MODELS)
    n_slope = np.array([-math.sin(WEDGE_SLOPE), 0.0, math.cos(WEDGE_SLOPE)])
    on_slope = np.array([WEDGE_POSE[0] + 0.1, WEDGE_POSE[1], WEDGE_POSE[2] + 0.1 * math.tan(WEDGE_SLOPE)])
    assert g.signed_distance(on_slope + 0.01 * n_slope) == pytest.approx(0.01, abs=1e-12)
    np.testing.assert_allclose(g.normal(on_slope + 0.01 * n_slope), n_slope, atol=1e-12)
    assert g.signed_distance(on_slope - 0.005 * n_slope) == pytest.approx(-0.005, abs=1e-12)
    np.testing.assert_allclose(g.normal(on_slope - 0.005 * n_slope), n_slope, atol=1e-12)
    below = np.array([WEDGE_POSE[0] + 0.1, WEDGE_POSE[1], WEDGE_POSE[2] - 0.02])
    assert g.signed_distance(below) == pytest.approx(0.02, abs=1e-12)
    np.testing.assert_allclose(g.normal(below), [0, 0, -1], atol=1e-12)


# --- generated meshes ------------------------------------------------------


def assert_watertight_outward(mesh: TriangleMesh, rng_seed=0, samples=200):
    """Closed, consistently oriented, positive volume, and each sampled face points out."""
    assert mesh.closedness_problem() is None
    assert mesh.signed_volume() > 0
    rng = np.random.default_rng(rng_seed)
    k = rng.choice(mesh.num_triangles, size=min(samples, mesh.num_triangles), replace=False)
    centroids = mesh.vertices[mesh.faces[k]].mean(axis=1)
    n = mesh.face_normals()[k]
    eps = 1e-5
    np.testing.assert_allclose(winding_number(mesh.vertices, mesh.faces, centroids + eps * n), 0.0, atol=1e-6)
    np.testing.assert_allclose(winding_number(mesh.vertices, mesh.faces, centroids - eps * n), 1.0, atol=1e-6)


def test_parabolic_slab_is_watertight_with_outward_faces():
    """§5.4 slab: every edge shared by two faces in opposite order, volume = exact, faces point out, top up."""
    s = ParabolicCylinder()
    mesh = parabolic_slab_mesh(s)
    n = math.ceil((s.x_range[1] - s.x_range[0]) / s.facet - 1e-9)
    assert mesh.num_triangles == 8 * n + 4 == 1924
    assert_watertight_outward(mesh)
    xs = np.linspace(*s.x_range, n + 1)
    zt = 6 * xs**2 - 3 * xs
    zb = zt.min() - s.thickness
    h = zt - zb
    area = np.sum(0.5 * (h[1:] + h[:-1]) * np.diff(xs))  # trapezoids (np.trapezoid needs numpy 2)
    assert mesh.signed_volume() == pytest.approx(area * (s.y_range[1] - s.y_range[0]), rel=1e-12)
    top = np.all(mesh.vertices[mesh.faces][:, :, 2] > zb + 1e-9, axis=1)
    top &= np.ptp(mesh.vertices[mesh.faces][:, :, 1], axis=1) > 0  # not a y-side face
    assert np.all(mesh.face_normals()[top][:, 2] > 0)
    assert np.max(np.diff(xs)) <= s.facet + 1e-12


def test_hollow_sphere_shell_is_watertight_inner_faces_point_to_centre():
    """§5.5 shell: closed, outward; inner faces point to the centre, outer faces away; 28 320 triangles."""
    s = HollowSphere(center=[0.1, -0.2, 0.3])
    mesh = spherical_shell_mesh(s)
    assert mesh.num_triangles == 2 * 2 * 120 * 59 == 28320
    assert mesh.closedness_problem() is None
    r_in, r_out = s.radius, s.radius + s.thickness
    assert mesh.signed_volume() == pytest.approx(4 / 3 * math.pi * (r_out**3 - r_in**3), rel=5e-3)
    centroid = mesh.vertices[mesh.faces].mean(axis=1)
    radial = centroid - np.asarray(s.center)
    inner = np.linalg.norm(radial, axis=1) < 0.5 * (r_in + r_out)
    outward = np.einsum("ij,ij->i", mesh.face_normals(), unit_rows(radial))
    assert np.all(outward[inner] < -0.99) and np.all(outward[~inner] > 0.99)
    assert_watertight_outward(spherical_shell_mesh(HollowSphere(n_longitude=24, n_latitude=12)))


def unit_rows(v):
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def test_closedness_check_catches_holes_and_flipped_faces(tmp_path):
    """The watertightness check fails on a wedge with a face removed or a face flipped."""
    wedge = read_obj(SURFACE_MODELS / "wedge.obj")
    assert wedge.num_triangles == 8
    assert_watertight_outward(wedge)
    holed = TriangleMesh(wedge.vertices, wedge.faces[1:])
    assert "not closed" in holed.closedness_problem()
    flipped = TriangleMesh(wedge.vertices, np.concatenate([wedge.faces[:1, ::-1], wedge.faces[1:]]))
    assert "same direction" in flipped.closedness_problem()
    inverted = TriangleMesh(wedge.vertices, wedge.faces[:, ::-1])
    assert inverted.closedness_problem() is None and inverted.signed_volume() < 0
    # And through the user-mesh path, naming the file.
    write_obj(holed, tmp_path / "holed.obj")
    with pytest.raises(SurfaceMeshError, match=r"holed\.obj.*not a closed surface"):
        make_surface_mesh(UserMesh(file="holed.obj"), base_dir=tmp_path)
    write_obj(inverted, tmp_path / "inverted.obj")
    with pytest.raises(SurfaceMeshError, match=r"inverted\.obj.*point inward"):
        make_surface_mesh(UserMesh(file="inverted.obj"), base_dir=tmp_path)


def test_write_obj_round_trip(tmp_path):
    """write_obj → read_obj reproduces a generated mesh (to 9 digits)."""
    mesh = parabolic_slab_mesh(ParabolicCylinder(facet=0.01))
    back = read_obj(write_obj(mesh, tmp_path / "sub" / "slab.obj"))
    np.testing.assert_array_equal(back.faces, mesh.faces)
    np.testing.assert_allclose(back.vertices, mesh.vertices, atol=1e-9)


# --- errors and loading ----------------------------------------------------


def test_missing_user_mesh_file_is_a_clear_error(tmp_path):
    """A missing user mesh: SurfaceMeshError (a ModelError) naming the file and the folder."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=1e-3)
    with pytest.raises(SurfaceMeshError, match=r"no_such_bump\.obj.*not found") as info:
        add_surface(plant, UserMesh(file="no_such_bump.obj"), RigidTransform(), "bump", base_dir=tmp_path)
    assert str(tmp_path) in str(info.value)
    assert isinstance(info.value, ModelError) and isinstance(info.value, DrakeHfpError)


def test_unreadable_user_mesh_names_file_and_line(tmp_path):
    """A file that is not a valid OBJ: the error names the file and the offending line."""
    (tmp_path / "bad.obj").write_text("v 0 0 0\nv 1 0 0\nf 1 2 7\n")
    with pytest.raises(SurfaceMeshError, match=r"bad\.obj, line 3"):
        make_surface_geometry(UserMesh(file="bad.obj"), base_dir=tmp_path)
    (tmp_path / "empty.obj").write_text("# nothing\n")
    with pytest.raises(SurfaceMeshError, match=r"empty\.obj has no faces"):
        make_surface_geometry(UserMesh(file=str(tmp_path / "empty.obj")))


@pytest.mark.parametrize(
    "make,expected",
    [
        (lambda path: path.mkdir(), r"folder\.obj' \(.*folder\.obj, relative to .*\) is a folder, not a mesh file"),
        (lambda path: path.write_bytes(b"\x00\xff\xfe binary"), r"folder\.obj is not a text OBJ file \(byte 1 "),
        (lambda path: path.write_text(""), r"folder\.obj has no faces \(the file is empty\)"),
    ],
    ids=["folder", "binary", "empty"],
)
def test_user_mesh_that_is_not_a_readable_obj_file(tmp_path, make, expected):
    """A folder named x.obj is not reported as missing; a binary or empty file is named as such."""
    make(tmp_path / "folder.obj")
    with pytest.raises(SurfaceMeshError, match=expected):
        make_surface_geometry(UserMesh(file="folder.obj"), base_dir=tmp_path)


def test_package_url_user_mesh():
    """package://drake_hfp/models/surfaces/wedge.obj resolves to the shipped file."""
    mesh = make_surface_mesh(UserMesh(file="package://drake_hfp/models/surfaces/wedge.obj", scale=2.0))
    assert mesh.signed_volume() == pytest.approx(8 * 0.2 * 0.2 * 0.072794 / 2)


@pytest.mark.parametrize(
    "surface, field",
    [
        (Box(size=[1.0, -1.0, 0.1]), "Box.size"),
        (Box(pose=[0.0, 0.0, 0.0]), "Box.pose"),
        (Plane(normal=[0.0, 0.0, 0.0]), "Plane.normal"),
        (Plane(material=SurfaceMaterial(compliance="compliant")), "Plane.material.compliance"),
        (ParabolicCylinder(x_range=[0.5, 0.1]), "ParabolicCylinder.x_range"),
        (ParabolicCylinder(material=SurfaceMaterial(compliance="compliant")), "ParabolicCylinder.material.compliance"),
        (HollowSphere(n_latitude=1), "HollowSphere.n_latitude"),
        (UserMesh(file="wedge.obj", material=SurfaceMaterial(compliance="compliant")), "UserMesh.material.compliance"),
        (Box(material=SurfaceMaterial(compliance="soft")), "Box.material.compliance"),
        (Box(material=SurfaceMaterial(rgba=[1.0, 0.0, 0.0])), "Box.material.rgba"),
    ],
)
def test_invalid_description_names_the_field(surface, field):
    """A bad value is a SurfaceError whose message names the field."""
    with pytest.raises(SurfaceError, match=field.replace(".", r"\.")):
        surface.validate()


def test_yaml_tags_pick_the_kind():
    """yaml_load_typed loads every kind from a tagged YAML list; unknown keys are errors."""

    @dataclasses.dataclass
    class Scene:
        surfaces: list[Surface] = dataclasses.field(default_factory=list)

    scene = yaml_load_typed(
        schema=Scene,
        data="""
surfaces:
  - !Box {size: [0.6, 0.6, 0.1], pose: [0.5, 0.35, -0.25, 0, 0, 0], material: {friction: 0.2}}
  - !Plane {point: [0, 0, -0.2], normal: [0, 0, 1]}
  - !ParabolicCylinder {a: 6, b: -3, facet: 0.005}
  - !HollowSphere {radius: 0.5, material: {rgba: [1, 1, 1, 0.2]}}
  - !UserMesh {file: wedge.obj, scale: 1.0}
""",
    )
    kinds = [type(s) for s in scene.surfaces]
    assert kinds == [Box, Plane, ParabolicCylinder, HollowSphere, UserMesh]
    assert scene.surfaces[0].material.friction == 0.2 and scene.surfaces[2].facet == 0.005
    for s in scene.surfaces:
        s.validate()
    with pytest.raises(RuntimeError, match="sise"):
        yaml_load_typed(schema=Scene, data="surfaces: [!Box {sise: [1, 1, 1]}]")
