"""ContactGroundTruth on a tiny scene with known contacts: a free ball held against a floor and a wall.

The plant is continuous (no contact solver) and the ball is at rest, so its
contact forces follow from the geometry alone. The scene's ContactResults are
fixed on the system's input port; the expected outputs come from the plant's
own generalized contact forces on the ball (a floating body: the translational
part is the total contact force on it, in W) and from the scene's symmetry (a
sphere mesh aligned with W pressed into an axis-aligned face has its contact
centroid on the face, on the face normal through the ball's centre). A second
ball resting on the floor elsewhere is a contact the system must ignore.
"""

import numpy as np
import pytest
from fixed_inputs import fixed_input_test
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    ProximityProperties,
    Sphere,
)
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, ContactModel, CoulombFriction
from pydrake.multibody.tree import SpatialInertia, UnitInertia
from pydrake.systems.framework import DiagramBuilder

from drake_hfp.systems.sensors.contact_truth import ContactGroundTruth

RADIUS = 0.05
FLOOR_TOP = 0.0  # z of the floor's top face
WALL_FACE = 0.30  # x of the wall's face (the wall fills x > WALL_FACE)
OTHER_BALL_X = -0.5  # the second ball, on the floor far from the wall


def _ball_properties(*, hydroelastic: bool) -> ProximityProperties:
    props = ProximityProperties()
    AddContactMaterial(dissipation=0.0, friction=CoulombFriction(0.0, 0.0), properties=props)
    if hydroelastic:
        AddCompliantHydroelasticProperties(resolution_hint=RADIUS / 2, hydroelastic_modulus=1e6, properties=props)
    return props


def _rigid_properties() -> ProximityProperties:
    props = ProximityProperties()
    AddContactMaterial(dissipation=0.0, point_stiffness=1e5, friction=CoulombFriction(0.0, 0.0), properties=props)
    AddRigidHydroelasticProperties(properties=props)
    return props


class Scene:
    """Floor (top face z = 0) and wall (face x = 0.3) welded to W; a free ball and a second free ball."""

    def __init__(self, *, ball_first: bool, hydroelastic: bool):
        builder = DiagramBuilder()
        plant, self.scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
        plant.set_contact_model(ContactModel.kHydroelasticWithFallback)
        self.plant = plant
        if ball_first:
            self.ball, self.ball_geometry = self._add_ball("ball", hydroelastic)
            self._add_surfaces()
        else:
            self._add_surfaces()
            self.ball, self.ball_geometry = self._add_ball("ball", hydroelastic)
        self.other, self.other_geometry = self._add_ball("other_ball", hydroelastic)
        plant.Finalize()
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()
        self.plant_context = plant.GetMyContextFromRoot(self.context)
        self.truth = ContactGroundTruth(plant, self.ball_geometry)
        self.truth_context = self.truth.CreateDefaultContext()

    def _add_ball(self, name, hydroelastic):
        instance = self.plant.AddModelInstance(name)
        body = self.plant.AddRigidBody(
            name, instance, SpatialInertia(mass=0.1, p_PScm_E=np.zeros(3), G_SP_E=UnitInertia.SolidSphere(RADIUS))
        )
        geometry = self.plant.RegisterCollisionGeometry(
            body, RigidTransform(), Sphere(RADIUS), name, _ball_properties(hydroelastic=hydroelastic)
        )
        return body, geometry

    def _add_surfaces(self):
        world = self.plant.world_body()
        self.plant.RegisterCollisionGeometry(
            world, RigidTransform([0, 0, FLOOR_TOP - 0.5]), Box(4, 4, 1), "floor", _rigid_properties()
        )
        self.plant.RegisterCollisionGeometry(
            world, RigidTransform([WALL_FACE + 0.5, 0, 1]), Box(1, 4, 2), "wall", _rigid_properties()
        )

    def place(self, p_W_ball, p_W_other=(OTHER_BALL_X, 0.0, RADIUS - 0.004)):
        """Both balls at rest at the given centres, axes parallel to W."""
        self.plant.SetFreeBodyPose(self.plant_context, self.ball, RigidTransform(p_W_ball))
        self.plant.SetFreeBodyPose(self.plant_context, self.other, RigidTransform(p_W_other))

    def truth_output(self):
        """The system's output with the scene's ContactResults fixed on its input port."""
        results = self.plant.get_contact_results_output_port().Eval(self.plant_context)
        self.truth.get_input_port().FixValue(self.truth_context, results)
        return self.truth.get_output_port().Eval(self.truth_context).copy(), results

    def force_on_ball_W(self):
        """Total contact force on the ball in W: the translational part of its generalized contact forces."""
        port = self.plant.get_generalized_contact_forces_output_port(self.ball.model_instance())
        return port.Eval(self.plant_context)[3:6].copy()

    def force_on_other_W(self):
        port = self.plant.get_generalized_contact_forces_output_port(self.other.model_instance())
        return port.Eval(self.plant_context)[3:6].copy()


def _ball_side(results, ball_geometry):
    """Which side of its contacts the ball is on, as Drake reports them ('M'/'N' or 'A'/'B')."""
    sides = set()
    for i in range(results.num_hydroelastic_contacts()):
        surface = results.hydroelastic_contact_info(i).contact_surface()
        sides |= {"M"} if surface.id_M() == ball_geometry else {"N"} if surface.id_N() == ball_geometry else set()
    for i in range(results.num_point_pair_contacts()):
        pair = results.point_pair_contact_info(i).point_pair()
        sides |= {"A"} if pair.id_A == ball_geometry else {"B"} if pair.id_B == ball_geometry else set()
    return sides


SCENES = {
    "hydroelastic-ball-registered-first": (True, True),
    "hydroelastic-ball-registered-last": (False, True),
    "point-contact-ball-registered-first": (True, False),
    "point-contact-ball-registered-last": (False, False),
}


@pytest.fixture(scope="module", params=list(SCENES.values()), ids=list(SCENES))
def scene(request):
    ball_first, hydroelastic = request.param
    return Scene(ball_first=ball_first, hydroelastic=hydroelastic)


def test_both_sides_of_the_contact_are_exercised():
    """The registration order puts the ball on either side of Drake's contact pairs (the side rule is tested)."""
    seen = set()
    for ball_first, hydroelastic in SCENES.values():
        s = Scene(ball_first=ball_first, hydroelastic=hydroelastic)
        s.place([0.0, 0.0, RADIUS - 0.003])
        seen |= _ball_side(s.truth_output()[1], s.ball_geometry)
    assert seen == {"M", "N", "A", "B"}


def test_no_contact(scene):
    """A ball in the air: zero force, NaN centroid, not in contact, although the other ball touches the floor."""
    scene.place([0.0, 0.0, 0.3])
    out, results = scene.truth_output()
    assert results.num_hydroelastic_contacts() + results.num_point_pair_contacts() == 1  # the other ball's
    assert np.linalg.norm(scene.force_on_other_W()) > 1.0
    assert np.array_equal(out[:3], np.zeros(3))
    assert np.all(np.isnan(out[3:6]))
    assert out[6] == 0.0


@fixed_input_test(ContactGroundTruth)
def test_one_contact_force_and_centroid(scene):
    """Pressed 3 mm into the floor: the force on the ball is the plant's, up; the centroid under its centre."""
    centre = np.array([0.02, -0.01, FLOOR_TOP + RADIUS - 0.003])
    scene.place(centre)
    out, results = scene.truth_output()
    expected_F = scene.force_on_ball_W()
    assert expected_F[2] > 1.0 and np.linalg.norm(expected_F[:2]) < 1e-9 * expected_F[2]  # up, out of the floor
    assert np.allclose(out[:3], expected_F, rtol=1e-9, atol=1e-12)
    # Hydroelastic: the centroid of the contact surface, which lies on the rigid face. Point contact: Drake's
    # contact point, midway between the two deepest points (the face, and the ball's lowest point 3 mm below it).
    depth = RADIUS - (centre[2] - FLOOR_TOP)
    z_expected = FLOOR_TOP if results.num_hydroelastic_contacts() else FLOOR_TOP - depth / 2
    assert np.allclose(out[3:6], [centre[0], centre[1], z_expected], atol=1e-9)
    assert out[6] == 1.0


def test_two_contacts_sum_and_force_weighted_centroid(scene):
    """Floor (3 mm) and wall (1.5 mm) at once: the sum of both forces, and their force-weighted centroid."""
    centre = np.array([WALL_FACE - RADIUS + 0.0015, 0.01, FLOOR_TOP + RADIUS - 0.003])
    scene.place(centre)
    out, results = scene.truth_output()
    expected_F = scene.force_on_ball_W()
    # The floor pushes along +z, the wall along −x: the components are the two contacts' magnitudes.
    f_floor, f_wall = expected_F[2], -expected_F[0]
    assert f_floor > 1.0 and f_wall > 0.1 and abs(f_floor - f_wall) > 0.1 * f_floor  # unequal weights
    assert abs(expected_F[1]) < 1e-9 * f_floor
    assert np.allclose(out[:3], expected_F, rtol=1e-9, atol=1e-12)
    if results.num_hydroelastic_contacts():
        p_floor = np.array([centre[0], centre[1], FLOOR_TOP])
        p_wall = np.array([WALL_FACE, centre[1], centre[2]])
    else:
        p_floor = np.array([centre[0], centre[1], FLOOR_TOP - 0.003 / 2])
        p_wall = np.array([WALL_FACE + 0.0015 / 2, centre[1], centre[2]])
    expected_p = (f_floor * p_floor + f_wall * p_wall) / (f_floor + f_wall)
    assert np.allclose(out[3:6], expected_p, atol=1e-9)
    assert out[6] == 1.0
