"""A plan-view grid over a mesh's upward faces: the fast path of the ground's straight-down casts.

Most ground queries cast straight down (every foot, every ring sample of a
foothold score). Down a heightfield-like mesh the tree still visits a dozen
nodes per ray; a uniform grid in the mesh's own (x, z) finds the few faces over
a point in one lookup. The grid holds only faces whose normal points up (the
only faces a downward cast with back faces culled can hit) and is built in the
mesh's frame, so it serves while the mesh is turned about +Y only; a mesh
tilted any other way is cast through its tree. The answer is the same face as
the tree's (the highest upward face at or under the start), its height equal
up to rounding in the last bits.

Layout (CSR, per mesh): cell ``(i, j)`` (row ``i`` along z) covers
``x0 + j·cell .. x0 + (j+1)·cell`` and likewise in z, its upper sides open
(a face whose bounds end exactly on a cell's lower side is not listed there:
on a heightfield each face then sits in one cell), except the last row and
column, which also take the grid's far sides. ``starts`` ``(nz·nx + 1,)`` and
``items`` list, per cell, the tree-order indices of the faces whose
plan-view bounds meet it, and ``data`` ``(len(items), 10)`` each listed
face's plan-view corner and edges, heights and inverse plan determinant
(``v0x, v0z, e1x, e1z, e2x, e2z, v0y, e1y, e2y, 1/det``), stored in cell
order so a lookup reads one short run of memory.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ecs_loco.core.mesh._compile import kernel as _kernel
from ecs_loco.core.mesh.broad import cell_lists, point_candidates

__all__ = ["CELL_FACES", "COVER_TOLERANCE", "MAX_CELLS", "PlanGrid", "build_plan_grid", "down_batch", "grid_range"]

#: The cell side is chosen so that a cell holds about this many upward faces on an even mesh.
CELL_FACES = 2.0

#: Most cells of one mesh's grid (a coarser cell beyond it).
MAX_CELLS = 1 << 22


@dataclass(frozen=True, eq=False)
class PlanGrid:
    """One mesh's grid (see the module docstring): origin, cell side, counts and the CSR lists."""

    x0: float
    z0: float
    cell: float
    nx: int
    nz: int
    starts: np.ndarray
    items: np.ndarray
    data: np.ndarray
    covering: bool = False
    cell_low: np.ndarray | None = None
    cell_high: np.ndarray | None = None


#: How closely (relative) the upward faces' plan areas must add up to their plan
#: bounding box for a mesh to count as covering it once (a heightfield's mesh).
COVER_TOLERANCE = 1e-9


def build_plan_grid(v0: np.ndarray, e1: np.ndarray, e2: np.ndarray, normal: np.ndarray) -> PlanGrid:
    """The grid of the upward faces among tree-order triangles ``v0``, ``e1``, ``e2``, ``normal`` ``(M, 3)``."""
    up = np.flatnonzero(normal[:, 1] > 0.0)
    xs = np.stack([v0[up, 0], v0[up, 0] + e1[up, 0], v0[up, 0] + e2[up, 0]], axis=1)
    zs = np.stack([v0[up, 2], v0[up, 2] + e1[up, 2], v0[up, 2] + e2[up, 2]], axis=1)
    if not up.size:
        return PlanGrid(0.0, 0.0, 1.0, 1, 1, np.zeros(2, np.int64), np.zeros(0, np.int64), np.zeros((0, 10)))
    lx, hx, lz, hz = xs.min(axis=1), xs.max(axis=1), zs.min(axis=1), zs.max(axis=1)
    x0, z0 = float(lx.min()), float(lz.min())
    wide, deep = max(float(hx.max()) - x0, 1e-9), max(float(hz.max()) - z0, 1e-9)
    area = float(np.sum((hx - lx) * (hz - lz))) / 2.0 + 1e-18
    cell = max(np.sqrt(CELL_FACES * area / up.size), np.sqrt(wide * deep / MAX_CELLS), 1e-9)
    nx, nz = max(1, int(np.ceil(wide / cell))), max(1, int(np.ceil(deep / cell)))
    cx0 = np.clip(((lx - x0) // cell).astype(np.int64), 0, nx - 1)
    cx1 = np.clip(np.ceil((hx - x0) / cell - 1e-9).astype(np.int64) - 1, cx0, nx - 1)
    cz0 = np.clip(((lz - z0) // cell).astype(np.int64), 0, nz - 1)
    cz1 = np.clip(np.ceil((hz - z0) / cell - 1e-9).astype(np.int64) - 1, cz0, nz - 1)
    starts, items = cell_lists(up, cx0, cx1, cz0, cz1, nx, nz)
    counts = np.diff(starts)
    a, b = e1[items], e2[items]
    det = a[:, 0] * b[:, 2] - a[:, 2] * b[:, 0]
    data = np.stack([v0[items, 0], v0[items, 2], a[:, 0], a[:, 2], b[:, 0], b[:, 2], v0[items, 1], a[:, 1], b[:, 1],
                     1.0 / det], axis=1)
    # One layer over its whole plan bounds (every point under exactly one face, as a heightfield's
    # triangles are): no face points down and the faces' plan areas add up to the bounds' area.
    ua, ub = e1[up], e2[up]
    plan_area = 0.5 * float(np.abs(ua[:, 0] * ub[:, 2] - ua[:, 2] * ub[:, 0]).sum())
    covering = bool(np.all(normal[:, 1] >= 0.0)) and abs(plan_area - wide * deep) <= COVER_TOLERANCE * wide * deep
    # Per cell, the lowest and highest corner of the faces listed in it (+-inf for an empty cell).
    face_lo = np.minimum(np.minimum(data[:, 6], data[:, 6] + data[:, 7]), data[:, 6] + data[:, 8])
    face_hi = np.maximum(np.maximum(data[:, 6], data[:, 6] + data[:, 7]), data[:, 6] + data[:, 8])
    filled = counts > 0
    cell_low = np.full(nx * nz, np.inf)
    cell_high = np.full(nx * nz, -np.inf)
    cell_low[filled] = np.minimum.reduceat(face_lo, starts[:-1][filled])
    cell_high[filled] = np.maximum.reduceat(face_hi, starts[:-1][filled])
    return PlanGrid(x0, z0, float(cell), nx, nz, starts, items, np.ascontiguousarray(data), covering,
                    cell_low, cell_high)


#: Within this far (relative) of a whole number, a cell index is taken by exact floor division (see :func:`_cell`).
_FLOOR_MARGIN = 1e-7

#: Quotients at least this large are always taken by exact floor division (their rounding exceeds the margin).
_FLOOR_LIMIT = 1e8


@_kernel
def _cell(a: float, b: float) -> float:
    """``a // b`` (floor division, as Python defines it), through one division where that gives the same number.

    ``a / b`` rounds by at most half a unit in its last place; where its
    fractional part lies farther than :data:`_FLOOR_MARGIN` from a whole
    number (and the quotient is below :data:`_FLOOR_LIMIT`), the exact
    quotient has the same floor. Elsewhere the exact, slower ``a // b``.
    """
    q = a / b
    f = math.floor(q)
    r = q - f
    if _FLOOR_MARGIN < r < 1.0 - _FLOOR_MARGIN and abs(q) < _FLOOR_LIMIT:
        return f
    return a // b


@_kernel
def down_batch(x: np.ndarray, z: np.ndarray, start: np.ndarray, include: int, flags: np.ndarray, rot: np.ndarray,
               trans: np.ndarray, wlo: np.ndarray, whi: np.ndarray, tri0: np.ndarray,
               bx0: float, bz0: float, bcell: float, bnx: int, bnz: int, bstarts: np.ndarray, bitems: np.ndarray,
               bloose: np.ndarray, gx0: np.ndarray,
               gz0: np.ndarray, gcell: np.ndarray, gnx: np.ndarray, gnz: np.ndarray, gstart0: np.ndarray,
               gstarts: np.ndarray, gitems: np.ndarray, gdata: np.ndarray,
               out_y: np.ndarray, out_inst: np.ndarray, out_tri: np.ndarray) -> None:
    """Highest upward face at or under ``(x, start, z)`` ``(n,)`` over the included meshes, all turned about +Y only.

    Writes ``out_y`` (-inf on a miss), ``out_inst`` and ``out_tri`` (the
    instance and the packed triangle, -1 on a miss). ``b*``: the instances' plan-view grid
    (:class:`ecs_loco.core.mesh.broad.Broad`): only the meshes whose bounds hold ``(x, z)`` are looked up.
    """
    total = flags.shape[0]
    near = np.empty(total, np.int64)
    for i in range(x.shape[0]):
        # The best face so far is kept in locals and written once: the outputs are never re-read.
        best, best_inst, best_tri = -np.inf, -1, -1
        xi, zi, si = x[i], z[i], start[i]
        m = point_candidates(xi, zi, total, bx0, bz0, bcell, bnx, bnz, bstarts, bitems, bloose, near)
        for ck in range(m):
            k = near[ck]
            if (flags[k] & include) == 0:
                continue
            if not (wlo[k, 0] <= xi <= whi[k, 0] and wlo[k, 2] <= zi <= whi[k, 2]) or wlo[k, 1] > si:
                continue
            dx, dz = xi - trans[k, 0], zi - trans[k, 2]
            px = dx * rot[k, 0, 0] + dz * rot[k, 2, 0]
            pz = dx * rot[k, 0, 2] + dz * rot[k, 2, 2]
            ty = trans[k, 1]
            py = si - ty
            cj = _cell(px - gx0[k], gcell[k])
            ci = _cell(pz - gz0[k], gcell[k])
            if not (0.0 <= cj <= gnx[k] and 0.0 <= ci <= gnz[k]):
                continue
            jj = min(int(cj), gnx[k] - 1)  # the far sides belong to the last column and row
            ii = min(int(ci), gnz[k] - 1)
            c = gstart0[k] + ii * gnx[k] + jj
            for q in range(gstarts[c], gstarts[c + 1]):
                wx, wz = px - gdata[q, 0], pz - gdata[q, 1]
                u = (wx * gdata[q, 5] - wz * gdata[q, 4]) * gdata[q, 9]
                v = (gdata[q, 2] * wz - gdata[q, 3] * wx) * gdata[q, 9]
                if u < 0.0 or v < 0.0 or u + v > 1.0:
                    continue
                y = gdata[q, 6] + u * gdata[q, 7] + v * gdata[q, 8]
                if y <= py and y + ty > best:
                    best, best_inst, best_tri = y + ty, k, tri0[k] + gitems[q]
        out_y[i] = best
        out_inst[i] = best_inst
        out_tri[i] = best_tri


@_kernel
def grid_range(xa: np.ndarray, xb: np.ndarray, za: np.ndarray, zb: np.ndarray, x0: float, z0: float, cell: float,
               nx: int, nz: int, tx: float, ty: float, tz: float, cell_low: np.ndarray, cell_high: np.ndarray,
               out_low: np.ndarray, out_high: np.ndarray) -> None:
    """Lowest and highest face corner ``(n,)`` over the cells a plan-view rectangle meets, in one mesh's grid
    (mesh translated by ``(tx, ty, tz)``, not turned); ``+inf``/``-inf`` where it meets none."""
    for i in range(xa.shape[0]):
        lo, hi = np.inf, -np.inf
        j0 = max(int((xa[i] - tx - x0) // cell), 0)
        j1 = min(int((xb[i] - tx - x0) // cell), nx - 1)
        i0 = max(int((za[i] - tz - z0) // cell), 0)
        i1 = min(int((zb[i] - tz - z0) // cell), nz - 1)
        for r in range(i0, i1 + 1):
            for c in range(j0, j1 + 1):
                if cell_low[r * nx + c] < lo:
                    lo = cell_low[r * nx + c]
                if cell_high[r * nx + c] > hi:
                    hi = cell_high[r * nx + c]
        out_low[i] = lo + ty
        out_high[i] = hi + ty
