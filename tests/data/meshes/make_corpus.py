#!/usr/bin/env python3
"""Writes the malformed-mesh corpus beside this file: small meshes with one defect each, as users have them.

Each file is a 10 cm cube, a small height-field sheet or a few bytes, with the
defect its name says; `tests/test_mesh_corpus.py` checks that every file is
what this script writes, and that each one is repaired with a note or refused
with one error naming the file (the table there says which). Run from the
repository root after changing an entry:

    python tests/data/meshes/make_corpus.py
"""

import pathlib
import struct
import sys

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent

# A 10 cm cube centred at the origin, faces counter-clockwise seen from outside (outward normals).
CUBE_V = 0.05 * np.array(
    [
        [-1, -1, -1],
        [1, -1, -1],
        [1, 1, -1],
        [-1, 1, -1],
        [-1, -1, 1],
        [1, -1, 1],
        [1, 1, 1],
        [-1, 1, 1],
    ],
    dtype=float,
)
CUBE_F = np.array(
    [
        [0, 2, 1],
        [0, 3, 2],  # bottom (-z)
        [4, 5, 6],
        [4, 6, 7],  # top (+z)
        [0, 1, 5],
        [0, 5, 4],  # -y
        [2, 3, 7],
        [2, 7, 6],  # +y
        [1, 2, 6],
        [1, 6, 5],  # +x
        [3, 0, 4],
        [3, 4, 7],
    ]
)  # -x


def sheet(n: int = 6, hole: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """An open height-field sheet over [-5, 5] cm²: z = 1 cm · cos(πx/10 cm) cos(πy/10 cm), faces up.

    ``hole``: without the two triangles of the centre cell (a scan with a gap).
    """
    xs = np.linspace(-0.05, 0.05, n + 1)
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    Z = 0.01 * np.cos(np.pi * X / 0.1) * np.cos(np.pi * Y / 0.1)
    vertices = np.stack([X, Y, Z], axis=-1).reshape(-1, 3)
    t = lambda i, j: i * (n + 1) + j  # noqa: E731
    faces = []
    for i in range(n):
        for j in range(n):
            if hole and i == n // 2 and j == n // 2:
                continue
            faces += [
                [t(i, j), t(i + 1, j), t(i + 1, j + 1)],
                [t(i, j), t(i + 1, j + 1), t(i, j + 1)],
            ]
    return vertices, np.asarray(faces)


def obj(vertices, faces, comment: str) -> bytes:
    lines = [f"# {comment}"] + [f"v {float(x)!r} {float(y)!r} {float(z)!r}" for x, y, z in vertices]
    lines += ["f " + " ".join(str(k + 1) for k in face) for face in faces]
    return ("\n".join(lines) + "\n").encode()


def stl(vertices, faces) -> bytes:
    """Binary STL (80-byte header, count, 50 bytes per triangle), float32, normals left zero."""
    tri = np.asarray(vertices, dtype=np.float32)[np.asarray(faces)]
    out = [
        b"drake_hfp malformed-mesh corpus".ljust(80, b" "),
        struct.pack("<I", len(faces)),
    ]
    for t in tri:
        out.append(struct.pack("<12fH", 0.0, 0.0, 0.0, *t.ravel(), 0))
    return b"".join(out)


def ply(vertices, faces) -> bytes:
    """ASCII PLY."""
    head = [
        "ply",
        "format ascii 1.0",
        f"element vertex {len(vertices)}",
        "property float x",
        "property float y",
        "property float z",
        f"element face {len(faces)}",
        "property list uchar int vertex_indices",
        "end_header",
    ]
    body = [" ".join(repr(float(x)) for x in v) for v in vertices] + [f"3 {a} {b} {c}" for a, b, c in faces]
    return ("\n".join(head + body) + "\n").encode()


def corpus() -> dict[str, bytes]:
    """File name → content."""
    nan_v = CUBE_V.copy()
    nan_v[2, 0] = np.nan
    soup_v = CUBE_V[CUBE_F.reshape(-1)]
    soup_f = np.arange(36).reshape(12, 3)
    mid = np.concatenate([CUBE_V, [0.5 * (CUBE_V[4] + CUBE_V[5])]])  # a vertex on the edge 4-5
    degenerate_f = np.concatenate([CUBE_F, [[4, 4, 5], [4, 5, 8]]])
    flipped_f = CUBE_F.copy()
    flipped_f[[0, 5, 9]] = flipped_f[[0, 5, 9], ::-1]
    # Two cubes sharing the edge x = 0.05, y = 0.05 (the second one shifted by (0.1, 0.1, 0)).
    two_v = np.concatenate([CUBE_V, CUBE_V + [0.1, 0.1, 0.0]])
    two_f = np.concatenate([CUBE_F, CUBE_F + 8])
    # The cube with an inner wall along its diagonal plane x = y.
    inner_f = np.concatenate([CUBE_F, [[0, 2, 6], [0, 6, 4]]])
    sheet_v, sheet_f = sheet()
    mixed_f = sheet_f.copy()
    mixed_f[[3, 17, 40]] = mixed_f[[3, 17, 40], ::-1]
    holed_v, holed_f = sheet(hole=True)
    # Two cells of the sheet's grid that meet at one corner only (a scan's ragged edge).
    pinched_f = sheet_f[[0, 1, 2 * 7, 2 * 7 + 1]]
    open_box_f = CUBE_F[[0, 1, 4, 5, 6, 7, 8, 9, 10, 11]]  # no top
    inf_stl = bytearray(stl(CUBE_V, CUBE_F))
    struct.pack_into("<f", inf_stl, 84 + 12, float("inf"))  # the first triangle's first x
    ok_stl = stl(CUBE_V, CUBE_F)
    return {
        "nan_vertex.obj": obj(nan_v, CUBE_F, "a cube whose vertex 3 has x = nan"),
        "inf_vertex.stl": bytes(inf_stl),
        "nan_vertex.ply": ply(nan_v, CUBE_F),
        "degenerate_triangles.obj": obj(mid, degenerate_f, "a cube plus two zero-area triangles"),
        "duplicate_vertices.obj": obj(soup_v, soup_f, "a cube whose every triangle has its own three vertices"),
        "duplicate_triangles.ply": ply(CUBE_V, np.concatenate([CUBE_F, CUBE_F[[3]]])),
        "flipped_triangles.obj": obj(CUBE_V, flipped_f, "a cube with 3 of its 12 triangles wound the wrong way"),
        "non_manifold_edge.obj": obj(two_v, two_f, "two cubes touching along an edge"),
        "inner_wall.stl": stl(CUBE_V, inner_f),
        "inside_out.stl": stl(CUBE_V, CUBE_F[:, ::-1]),
        "millimetres.stl": stl(2000.0 * CUBE_V, CUBE_F),  # a 200 mm cube written in millimetres
        "open_sheet.obj": obj(sheet_v, sheet_f, "an open height-field sheet (a scan of a part's top)"),
        "open_sheet_mixed_winding.ply": ply(sheet_v, mixed_f),
        "open_sheet_with_hole.obj": obj(holed_v, holed_f, "an open sheet with a gap in the middle"),
        "open_sheet_pinched.obj": obj(sheet_v, pinched_f, "two cells of a sheet meeting at a corner only"),
        "open_box.obj": obj(CUBE_V, open_box_f, "a cube without its top: open, and not a height field"),
        "vertices_only.obj": obj(CUBE_V, np.zeros((0, 3), dtype=int), "a point cloud: vertices, no faces"),
        "bad_index.obj": obj(CUBE_V, np.concatenate([CUBE_F, [[0, 1, 8]]]), "a face naming vertex 9 of 8"),
        "garbage.stl": bytes(range(7, 250)) * 3,
        "truncated.stl": ok_stl[: len(ok_stl) - 70],
        "empty.ply": b"",
    }


def main() -> int:
    for name, data in corpus().items():
        (HERE / name).write_bytes(data)
    print(f"wrote {len(corpus())} files to {HERE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
