#!/usr/bin/env python3
"""Writes models/surfaces/waves_200mm.stl, the example user mesh, from the HeightField below.

A closed slab 200 × 200 mm whose top is an egg-crate of waves (6 mm high,
150 mm wavelength along x, 200 mm along y: slopes ≤ 14.1°, radius of
curvature ≥ 9.5 cm), 30 mm thick under its lowest point, sampled every 2.5 mm:
a smooth "CAD part" as an STL exporter writes it — binary, in millimetres, so
a scenario loads it with ``scale: 0.001``. Run from the repository root after
changing a number:

    python tools/make_surface_example.py

The file is committed; `tests/test_heightfield.py` checks that it is what this
script writes.
"""

import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from drake_hfp.surfaces.descriptions import HeightField
from drake_hfp.surfaces.meshes import heightfield_slab_mesh
from drake_hfp.surfaces.reliefs import Waves

OUT = ROOT / "models" / "surfaces" / "waves_200mm.stl"

SURFACE = HeightField(
    relief=Waves(amplitude=0.006, wavelength=0.15, wavelength_y=0.2),
    x_range=[-0.1, 0.1],
    y_range=[-0.1, 0.1],
    thickness=0.03,
    facet=0.0025,
)


def stl_bytes() -> bytes:
    """The binary STL of SURFACE's slab mesh, in millimetres."""
    import trimesh

    mesh = heightfield_slab_mesh(SURFACE)
    return trimesh.Trimesh(vertices=1000.0 * mesh.vertices, faces=mesh.faces, process=False).export(file_type="stl")


def main() -> int:
    data = stl_bytes()
    OUT.write_bytes(data)
    print(
        f"wrote {OUT} ({len(data) / 1e6:.2f} MB, {SURFACE.num_triangles()} triangles; "
        f"max slope {SURFACE.max_slope_deg():.1f} deg, min radius of curvature "
        f"{1000 * SURFACE.min_radius_of_curvature():.0f} mm)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
