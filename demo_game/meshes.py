"""Unit meshes for instanced drawing (numpy only, no GL).

Each builder returns a :class:`Mesh`: ``vertices`` ``(V, 6)`` float32 rows of
position and normal, ``indices`` ``(I,)`` uint32 triangles, counter-clockwise
seen from outside. Instances scale and place these by their model matrix.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Mesh:
    name: str
    vertices: np.ndarray
    indices: np.ndarray

    @property
    def triangles(self) -> int:
        return len(self.indices) // 3


def _mesh(name, pos, nrm, idx) -> Mesh:
    v = np.concatenate([pos, nrm], axis=1).astype(np.float32)
    return Mesh(name, np.ascontiguousarray(v), np.ascontiguousarray(np.asarray(idx, np.uint32).ravel()))


def _grid_indices(rows: int, cols: int) -> np.ndarray:
    """Two triangles per cell of a (rows+1) x (cols+1) vertex grid, row-major."""
    r, c = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    a = (r * (cols + 1) + c).ravel()
    b, d = a + 1, a + cols + 1
    e = d + 1
    return np.stack([a, d, b, b, d, e], axis=1)


def sphere(slices: int = 14, stacks: int = 9) -> Mesh:
    """Unit sphere (radius 1) from latitude/longitude rings."""
    th = np.linspace(0.0, np.pi, stacks + 1)[:, None]  # from +Y down
    ph = np.linspace(0.0, 2 * np.pi, slices + 1)[None, :]
    p = np.stack(np.broadcast_arrays(np.sin(th) * np.sin(ph), np.cos(th), np.sin(th) * np.cos(ph)), -1).reshape(-1, 3)
    return _mesh(f"sphere{slices}", p, p, _grid_indices(stacks, slices))


def tapered_cylinder(slices: int = 10) -> Mesh:
    """Open cylinder of radius 1 from y=0 to y=1 along +Y.

    The vertex shader narrows the top ring by the instance's taper ratio; the
    joint spheres drawn at both ends close it, so it needs no caps.
    """
    ph = np.linspace(0.0, 2 * np.pi, slices + 1)[None, :]
    y = np.array([[0.0], [1.0]])
    x, yy, z = np.broadcast_arrays(np.sin(ph), y, np.cos(ph))
    p = np.stack([x, yy, z], -1).reshape(-1, 3)
    n = np.stack([x, np.zeros_like(x), z], -1).reshape(-1, 3)
    return _mesh(f"cylinder{slices}", p, n, _grid_indices(1, slices)[:, [0, 2, 1, 3, 5, 4]])


def box() -> Mesh:
    """Unit cube from -0.5 to 0.5 on each axis, flat-shaded (24 vertices)."""
    pos, nrm, idx = [], [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            n = np.zeros(3)
            n[axis] = sign
            u = np.zeros(3)
            u[(axis + 1) % 3] = 1.0
            v = np.cross(n, u)
            base = len(pos)
            for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                pos.append(0.5 * (n + a * u + b * v))
                nrm.append(n)
            idx += [base, base + 1, base + 2, base, base + 2, base + 3]
    return _mesh("box", np.array(pos), np.array(nrm), idx)


def disc(slices: int = 16) -> Mesh:
    """Unit disc in the XZ plane facing +Y; the normal's x holds the radial distance (0 centre, 1 rim)."""
    ph = np.linspace(0.0, 2 * np.pi, slices + 1)[:-1]
    p = np.concatenate([[[0.0, 0.0, 0.0]], np.stack([np.sin(ph), 0 * ph, np.cos(ph)], 1)])
    n = np.zeros_like(p)
    n[1:, 0] = 1.0  # radial coordinate, used for the soft falloff of blob shadows
    k = np.arange(slices)
    idx = np.stack([np.zeros(slices, int), 1 + k, 1 + (k + 1) % slices], 1)
    return _mesh("disc", p, n, idx)


def terrain_grid(heights: np.ndarray, cell: float, origin: tuple[float, float], step: int = 1,
                 tile: int = 20, skirt: float = 0.0) -> tuple[Mesh, np.ndarray, np.ndarray, np.ndarray]:
    """The heightfield as a triangle grid with smooth normals (every ``step``-th sample), in tiles.

    Returns ``(mesh, ranges, boxes, skirts)``: the indices are grouped by square
    tiles of ``tile`` cells, ``ranges`` ``(T, 2)`` holds each tile's first index
    and index count, ``boxes`` ``(T, 2, 3)`` its world bounding box (min, max),
    so a renderer can skip tiles outside the view. ``skirt`` > 0 hangs a
    vertical strip that deep from each of a tile's four sides (drawn from both
    faces), to hide the cracks where tiles of different resolution meet:
    ``skirts`` ``(T, 4, 3)`` holds, per side (-z, +x, +z, -x), the strip's first
    index, its index count and the tile across that side (-1 at the grid's
    edge), so a renderer draws only the strips it needs. Without a skirt the
    counts are 0.
    """
    h = np.asarray(heights, float)[::step, ::step]
    c = cell * step
    nz, nx = h.shape
    x = origin[0] + c * np.arange(nx)
    z = origin[1] + c * np.arange(nz)
    X, Z = np.meshgrid(x, z)
    gz, gx = np.gradient(h, c)
    n = np.stack([-gx, np.ones_like(h), -gz], -1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    p = np.stack([X, h, Z], -1).reshape(-1, 3)
    nrm = n.reshape(-1, 3)
    cells = _grid_indices(nz - 1, nx - 1).reshape(nz - 1, nx - 1, 6)
    vid = np.arange(nz * nx).reshape(nz, nx)
    starts_r, starts_c = range(0, nz - 1, tile), range(0, nx - 1, tile)
    cols = len(starts_c)
    parts, ranges, boxes, sides = [], [], [], []
    for tr, r0 in enumerate(starts_r):
        for tc, c0 in enumerate(starts_c):
            idx = cells[r0:r0 + tile, c0:c0 + tile].reshape(-1)
            parts.append(idx)
            pts = p[np.unique(idx)]
            boxes.append((pts.min(axis=0), pts.max(axis=0)))
            r1, c1 = min(r0 + tile, nz - 1), min(c0 + tile, nx - 1)
            cs, rs = np.arange(c0, c1 + 1), np.arange(r0, r1 + 1)
            t = tr * cols + tc
            sides.append([(vid[r0, cs], t - cols if tr > 0 else -1),
                          (vid[rs, c1], t + 1 if c1 < nx - 1 else -1),
                          (vid[r1, cs[::-1]], t + cols if r1 < nz - 1 else -1),
                          (vid[rs[::-1], c0], t - 1 if tc > 0 else -1)])
    start = 0
    for idx in parts:
        ranges.append((start, len(idx)))
        start += len(idx)
    skirts = np.zeros((len(parts), 4, 3), np.int64)
    extra_p, extra_n = [], []
    base = len(p)
    for t, tile_sides in enumerate(sides):
        for k, (edge, across) in enumerate(tile_sides):
            skirts[t, k, 2] = across
            if skirt <= 0:
                continue
            low = base + np.arange(len(edge))
            base += len(edge)
            extra_p.append(p[edge] - [0.0, skirt, 0.0])
            extra_n.append(nrm[edge])
            a, b, al, bl = edge[:-1], edge[1:], low[:-1], low[1:]
            quads = np.stack([a, al, b, b, al, bl, a, b, al, b, bl, al], axis=1).reshape(-1)  # both windings
            parts.append(quads)
            skirts[t, k, :2] = (start, len(quads))
            start += len(quads)
    if extra_p:
        p = np.concatenate([p] + extra_p)
        nrm = np.concatenate([nrm] + extra_n)
    mesh = _mesh("terrain", p, nrm, np.concatenate(parts))
    return mesh, np.array(ranges, np.int64), np.array(boxes, float), skirts


def visible_boxes(view_proj: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """``(T,)`` bool: which world boxes ``(T, 2, 3)`` may intersect the view frustum (conservative)."""
    corners = np.stack(np.meshgrid([0, 1], [0, 1], [0, 1], indexing="ij"), -1).reshape(8, 3)
    pts = np.where(corners[None, :, :] == 0, boxes[:, None, 0, :], boxes[:, None, 1, :])  # (T, 8, 3)
    clip = np.concatenate([pts, np.ones(pts.shape[:2] + (1,))], axis=-1) @ view_proj.T
    x, y, z, w = clip[..., 0], clip[..., 1], clip[..., 2], clip[..., 3]
    outside = [(x < -w), (x > w), (y < -w), (y > w), (z < -w), (z > w)]
    return ~np.any([o.all(axis=1) for o in outside], axis=0)


def frustum_planes(view_proj: np.ndarray) -> np.ndarray:
    """``(6, 4)`` planes ``(n, d)`` of the view frustum of ``view_proj`` (4, 4), unit ``n`` pointing inside."""
    m = np.asarray(view_proj, float)
    planes = np.stack([m[3] + m[0], m[3] - m[0], m[3] + m[1], m[3] - m[1], m[3] + m[2], m[3] - m[2]])
    return planes / np.linalg.norm(planes[:, :3], axis=1, keepdims=True)


def visible_spheres(view_proj: np.ndarray, centres: np.ndarray, radii) -> np.ndarray:
    """``(N,)`` bool: which world spheres (centres ``(N, 3)``, radii scalar or ``(N,)``) may be in view.

    Conservative: a sphere outside the frustum but across a corner may be kept.
    """
    p = frustum_planes(view_proj)
    d = np.asarray(centres, float) @ p[:, :3].T + p[:, 3]  # (N, 6) signed distances
    return np.all(d > -np.asarray(radii, float).reshape(-1, 1), axis=1)


def bounding_sphere(mesh: Mesh) -> tuple[np.ndarray, float]:
    """Centre ``(3,)`` and radius of a sphere holding every vertex of ``mesh`` (its box's centre, unit frame)."""
    v = mesh.vertices[:, :3].astype(float)
    centre = 0.5 * (v.min(axis=0) + v.max(axis=0))
    return centre, float(np.linalg.norm(v - centre, axis=1).max())


def instance_bounds(rows: np.ndarray, mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """World bounding spheres (centres ``(N, 3)``, radii ``(N,)``) of ``mesh`` drawn by instance rows ``(N, 24)``.

    Conservative for any model matrix with orthogonal columns: the mesh's own
    bounding sphere scaled by the longest column.
    """
    m = np.asarray(rows, float)[:, :16].reshape(-1, 4, 4)  # m[:, c] is column c
    centre, radius = bounding_sphere(mesh)
    world = np.einsum("nci,c->ni", m[:, :3, :3], centre) + m[:, 3, :3]
    scale = np.linalg.norm(m[:, :3, :3], axis=2).max(axis=1)
    return world, radius * scale


def level_of_detail(view_proj: np.ndarray, eye: np.ndarray, centres: np.ndarray, radii: np.ndarray,
                    coarse_below: float) -> tuple[np.ndarray, np.ndarray]:
    """Which instances to draw fine and which coarse: ``(N,)`` bool each, both False where out of view.

    An instance whose bounding sphere subtends less than ``coarse_below``
    radians (radius over distance from ``eye``) is drawn coarse.
    """
    vis = visible_spheres(view_proj, centres, radii)
    dist = np.linalg.norm(np.asarray(centres, float) - np.asarray(eye, float), axis=1)
    coarse = radii < coarse_below * dist
    return vis & ~coarse, vis & coarse


def level_mesh(parts: list[dict]) -> tuple[Mesh, np.ndarray, np.ndarray]:
    """Level meshes (items of :func:`ecs_loco.levels.level_meshes`) as one flat-shaded mesh, one range per part.

    Returns ``(mesh, ranges, boxes)`` laid out like :func:`terrain_grid`'s
    tiles (a part is a tile): each triangle gets its own three vertices and its
    face normal, so hard edges (a crate, a cliff) stay hard. Degenerate faces
    get +Y.
    """
    pos, nrm, ranges, boxes = [], [], [], []
    start = 0
    for m in parts:
        tri = np.asarray(m["vertices"], float)[np.asarray(m["faces"], np.int64)]  # (F, 3, 3)
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        length = np.linalg.norm(n, axis=1, keepdims=True)
        n = np.where(length > 1e-12, n / np.maximum(length, 1e-12), [0.0, 1.0, 0.0])
        pos.append(tri.reshape(-1, 3))
        nrm.append(np.repeat(n, 3, axis=0))
        ranges.append((start, 3 * len(tri)))
        flat = tri.reshape(-1, 3)
        boxes.append((flat.min(axis=0), flat.max(axis=0)) if len(flat) else (np.zeros(3), np.zeros(3)))
        start += 3 * len(tri)
    p = np.concatenate(pos) if pos else np.zeros((0, 3))
    return (_mesh("level", p, np.concatenate(nrm) if nrm else np.zeros((0, 3)), np.arange(len(p))),
            np.array(ranges, np.int64).reshape(-1, 2), np.array(boxes, float).reshape(-1, 2, 3))
