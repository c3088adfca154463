"""A surface's Drake pieces: its proximity properties (hydroelastic, friction) and meshes held in memory.

See :mod:`~drake_hfp.surfaces.registration` for which representation each
kind gets and why the generated and mended meshes are handed to Drake in
memory as OBJ text.
"""

import hashlib

from pydrake.common import MemoryFile
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    InMemoryMesh,
    ProximityProperties,
)
from pydrake.geometry import Mesh as _DrakeMesh
from pydrake.multibody.plant import CoulombFriction

from drake_hfp.surfaces.descriptions import SurfaceMaterial
from drake_hfp.surfaces.meshes import TriangleMesh, obj_text

__all__ = ["proximity_properties", "in_memory_mesh"]


def proximity_properties(material: SurfaceMaterial, *, tessellated: bool) -> ProximityProperties:
    props = ProximityProperties()
    if material.compliance == "rigid":
        if tessellated:
            AddRigidHydroelasticProperties(material.resolution_hint, props)
        else:
            AddRigidHydroelasticProperties(props)
    else:
        AddCompliantHydroelasticProperties(material.resolution_hint, material.hydroelastic_modulus, props)
    AddContactMaterial(
        dissipation=material.hunt_crossley_dissipation,
        point_stiffness=None,
        friction=CoulombFriction(material.friction, material.friction),
        properties=props,
    )
    if material.relaxation_time is not None:
        props.AddProperty("material", "relaxation_time", float(material.relaxation_time))
    return props


def in_memory_mesh(mesh: TriangleMesh, label: str) -> _DrakeMesh:
    """A Drake Mesh holding the OBJ text in memory (no file; Drake 1.51 InMemoryMesh)."""
    text = obj_text(mesh)
    digest = hashlib.sha1(text.encode()).hexdigest()[:12]
    return _DrakeMesh(InMemoryMesh(mesh_file=MemoryFile(text, ".obj", f"{label}-{digest}.obj")))
