"""Unknown surfaces: hydroelastic geometry welded to the world, plus metrics geometry.

The surfaces are what the robot touches and the controller never sees
(docs/surfaces.md). The package is split as Drake's geometry is:

* :mod:`~drake_hfp.surfaces.descriptions` — what the user writes: the YAML
  dataclasses (``!Box``, ``!Plane``, ``!ParabolicCylinder``,
  ``!HollowSphere``, ``!UserMesh``, ``!HeightField``), their checks, poses;
  :mod:`~drake_hfp.surfaces.reliefs` — a height field's reliefs (``!Waves``,
  ``!Ridge``, ``!Saddle``, ``!Dome``, ``!TiltedPlane``, ``!Crease``: h, ∇h, ∇²h).
* :mod:`~drake_hfp.surfaces.meshes` — the making of meshes: the generated
  slabs and shell, mesh file reading (OBJ, STL, PLY) and writing;
  :mod:`~drake_hfp.surfaces.repairs` — a user's mesh file as it comes: each
  defect mended with a note or refused naming the file, an open height-field
  sheet closed into a slab.
* :mod:`~drake_hfp.surfaces.queries` — the metrics geometry: signed distance
  and outward normal in T (metrics and tests only, never a controller);
  :mod:`~drake_hfp.surfaces.proximity` — exact, vectorised closest points on
  a triangle mesh.
* :mod:`~drake_hfp.surfaces.kinds` — the one registry of the kinds: each
  kind's mesh, metrics geometry and Drake shapes (:data:`SURFACE_KINDS`);
  :mod:`~drake_hfp.surfaces.drake_shapes` — proximity properties, in-memory meshes.
* :mod:`~drake_hfp.surfaces.registration` — :func:`add_surface`: the
  registration with the plant and the contact force a surface exerts.

A name is imported from the module that defines it.
"""
