"""Triangle meshes of a heightfield grid, an oriented box and a sphere (counter-clockwise seen from outside/above).

Each function returns ``(vertices (N, 3) float64, faces (M, 3) int64)`` in
world coordinates (+Y up, metres).
"""

from __future__ import annotations

import numpy as np

__all__ = ["SPHERE_SEGMENTS", "SPHERE_RINGS", "grid_mesh", "box_mesh", "sphere_mesh"]

#: Segments around and rings from pole to pole of a sphere's triangles.
SPHERE_SEGMENTS = 24
SPHERE_RINGS = 12


def grid_mesh(heights: np.ndarray, cell: float, x0: float, z0: float) -> tuple[np.ndarray, np.ndarray]:
    """Two triangles per cell of the grid ``heights[i, j]`` at ``(x0 + j cell, z0 + i cell)``.

    Each cell is split along the diagonal from its (i, j) corner to its
    (i + 1, j + 1) corner; the triangles agree with the bilinear surface at
    the four corners and along the cell's edges.
    """
    nz, nx = heights.shape
    xs = x0 + cell * np.arange(nx)
    zs = z0 + cell * np.arange(nz)
    gx, gz = np.meshgrid(xs, zs)
    vertices = np.stack([gx.ravel(), heights.ravel(), gz.ravel()], axis=1)
    k = (np.arange(nz - 1)[:, None] * nx + np.arange(nx - 1)[None, :]).ravel()
    a, b, c, d = k, k + 1, k + nx, k + nx + 1  # (i,j), (i,j+1), (i+1,j), (i+1,j+1)
    # Seen from +Y with x right and z down the page, (a, c, d) and (a, d, b) turn counter-clockwise.
    faces = np.concatenate([np.stack([a, c, d], 1), np.stack([a, d, b], 1)])
    return vertices, faces.astype(np.int64)


def box_mesh(center: np.ndarray, size: np.ndarray, yaw_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """The 12 triangles of a box of full extents ``size`` about ``center``, turned ``yaw_deg`` about +Y."""
    h = 0.5 * np.asarray(size, np.float64)
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], np.float64) * h
    yaw = np.radians(yaw_deg)
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])  # local +Z turns to (sin, 0, cos)
    vertices = corners @ rot.T + np.asarray(center, np.float64)
    # Corner index = 4*ix + 2*iy + iz; each quad listed counter-clockwise from outside.
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    faces = np.array([t for q in quads for t in ((q[0], q[1], q[2]), (q[0], q[2], q[3]))], np.int64)
    return vertices, faces


def sphere_mesh(center: np.ndarray, radius: float, segments: int = SPHERE_SEGMENTS,
                rings: int = SPHERE_RINGS) -> tuple[np.ndarray, np.ndarray]:
    """A latitude-longitude sphere; its vertices lie on the sphere (the facets cut a little inside it)."""
    theta = np.pi * np.arange(1, rings) / rings  # from the top pole down, poles excluded
    phi = 2.0 * np.pi * np.arange(segments) / segments
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    ring = np.stack([st * np.sin(phi), np.broadcast_to(ct, st.shape * np.array([1, segments])),
                     st * np.cos(phi)], axis=-1).reshape(-1, 3)
    unit = np.concatenate([[[0.0, 1.0, 0.0]], ring, [[0.0, -1.0, 0.0]]])
    vertices = unit * radius + np.asarray(center, np.float64)
    top, bottom = 0, len(unit) - 1

    def at(r: int, s: np.ndarray) -> np.ndarray:
        return 1 + r * segments + (s % segments)

    s = np.arange(segments)
    faces = [np.stack([np.full(segments, top), at(0, s), at(0, s + 1)], 1)]
    for r in range(rings - 2):
        faces.append(np.stack([at(r, s), at(r + 1, s), at(r + 1, s + 1)], 1))
        faces.append(np.stack([at(r, s), at(r + 1, s + 1), at(r, s + 1)], 1))
    faces.append(np.stack([at(rings - 2, s), np.full(segments, bottom), at(rings - 2, s + 1)], 1))
    return vertices, np.concatenate(faces).astype(np.int64)
