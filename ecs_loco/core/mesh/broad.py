"""A plan-view grid over the meshes' world bounds: the instances a query may meet, without testing every one.

Every cast, containment test and down cast of a mesh ground loops over the
placed meshes (instances) and tests each one's world bounds before walking its
tree. A level of many small meshes (the demo's rocks, trees, bumps: over a
hundred) then pays a hundred bounds tests for each foot, bone and ring sample,
most of them far from any mesh but the ground's. This grid lists, per cell of
a uniform plan-view (x, z) grid, the instances whose world bounds meet the cell;
a query takes the cells its own plan-view box meets and tests only the
instances listed there, in ascending instance order, with exactly the tests
the full loop makes. An instance the grid leaves out is one whose bounds the
full loop would have found apart from the query, so the answers are the same
bits (each query box is grown by :data:`MARGIN`, far beyond the rounding of
those tests).

Moving meshes are not binned: they are *loose*, tested by every query, so
moving one never rebuilds the grid (a mesh first moved after packing is made
loose once, :func:`loosened`). A grid with no cells (:func:`unbinned`) lists
every instance as loose: the full loop, the reference the tests compare with.

Layout: cell ``(i, j)`` (row ``i`` along z) covers ``x0 + j·cell .. x0 +
(j+1)·cell`` and likewise in z, by ``floor((x - x0) / cell)`` clamped into the
grid; ``starts`` ``(nz·nx + 1,)`` and ``items`` list each cell's binned
instances, ascending; ``loose`` ``(L,)`` ascending.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ecs_loco.core.mesh._compile import kernel as _kernel

__all__ = ["Broad", "CELL_EXTENT", "MARGIN", "MAX_CELLS", "SCAN_CELLS", "build_broad", "candidates", "cell_lists",
           "loosened", "point_candidates", "unbinned"]

#: The cell side is this many times the median plan-view extent (the larger of width and depth) of the binned
#: instances: most small meshes then meet one to four cells, and a query box of a bone's size about as many.
CELL_EXTENT = 1.0

#: Most cells of the grid (a coarser cell beyond it).
MAX_CELLS = 1 << 16

#: A query's plan-view box is grown by this many metres per metre of its largest coordinate, plus this many
#: metres, so no rounding in the exact per-instance tests can meet an instance the grid left out.
MARGIN = 1e-6

#: A query box meeting more cells than this tests every instance instead (as many tests as collecting them).
SCAN_CELLS = 64


@dataclass(frozen=True, eq=False)
class Broad:
    """The grid (see the module docstring): origin, cell side, counts, the CSR lists and the loose instances."""

    x0: float
    z0: float
    cell: float
    nx: int
    nz: int
    starts: np.ndarray
    items: np.ndarray
    loose: np.ndarray

    def arrays(self) -> tuple:
        """The grid as the kernels read it: ``(x0, z0, cell, nx, nz, starts, items, loose)``."""
        return self.x0, self.z0, self.cell, self.nx, self.nz, self.starts, self.items, self.loose


def unbinned(count: int) -> Broad:
    """A grid with no cells: every one of ``count`` instances loose (each query tests them all)."""
    return Broad(0.0, 0.0, 1.0, 0, 0, np.zeros(1, np.int64), np.zeros(0, np.int64), np.arange(count, dtype=np.int64))


def build_broad(wlo: np.ndarray, whi: np.ndarray, loose: np.ndarray) -> Broad:
    """The grid of instances with world bounds ``wlo``, ``whi`` ``(I, 3)``; ``loose`` ``(I,)`` bool: never binned."""
    count = wlo.shape[0]
    binned = np.flatnonzero(~loose & np.isfinite(wlo).all(axis=1) & np.isfinite(whi).all(axis=1))
    rest = np.setdiff1d(np.arange(count, dtype=np.int64), binned)
    if not binned.size:
        return unbinned(count)
    lx, hx, lz, hz = wlo[binned, 0], whi[binned, 0], wlo[binned, 2], whi[binned, 2]
    x0, z0 = float(lx.min()), float(lz.min())
    wide, deep = max(float(hx.max()) - x0, 1e-9), max(float(hz.max()) - z0, 1e-9)
    extent = float(np.median(np.maximum(hx - lx, hz - lz)))
    cell = max(CELL_EXTENT * extent, math.sqrt(wide * deep / MAX_CELLS), 1e-9)
    nx, nz = max(1, int(math.ceil(wide / cell))), max(1, int(math.ceil(deep / cell)))
    while nx * nz > MAX_CELLS:  # the square root's rounding may leave a cell too many
        cell *= 1.0 + 1e-6
        nx, nz = max(1, int(math.ceil(wide / cell))), max(1, int(math.ceil(deep / cell)))
    # The same index formula as :func:`candidates` (floor of the same quotient, clamped), so the cells of bounds
    # and of a query box meeting them overlap.
    cx0 = np.clip(np.floor((lx - x0) / cell), 0, nx - 1).astype(np.int64)
    cx1 = np.clip(np.floor((hx - x0) / cell), 0, nx - 1).astype(np.int64)
    cz0 = np.clip(np.floor((lz - z0) / cell), 0, nz - 1).astype(np.int64)
    cz1 = np.clip(np.floor((hz - z0) / cell), 0, nz - 1).astype(np.int64)
    starts, items = cell_lists(binned, cx0, cx1, cz0, cz1, nx, nz)
    return Broad(x0, z0, float(cell), nx, nz, starts, items, np.ascontiguousarray(rest, np.int64))


def cell_lists(ids: np.ndarray, cx0: np.ndarray, cx1: np.ndarray, cz0: np.ndarray, cz1: np.ndarray, nx: int,
               nz: int) -> tuple[np.ndarray, np.ndarray]:
    """The CSR lists of a plan-view grid of ``nx`` by ``nz`` cells (row ``i`` along z, cell ``i·nx + j``): each
    of ``ids`` ``(k,)`` int64 listed in every cell of its columns ``cx0 .. cx1`` and rows ``cz0 .. cz1`` ``(k,)``
    int64 (inclusive, within the grid). Returns ``(starts (nz·nx + 1,), items)`` int64, each cell's ids
    ascending; this grid's and :func:`ecs_loco.core.mesh.plan_grid.build_plan_grid`'s lists alike."""
    w, d = cx1 - cx0 + 1, cz1 - cz0 + 1
    per = w * d
    local = np.arange(per.sum()) - np.repeat(np.cumsum(per) - per, per)
    cells = (np.repeat(cz0, per) + local // np.repeat(w, per)) * nx + np.repeat(cx0, per) + local % np.repeat(w, per)
    listed = np.repeat(ids, per)
    order = np.lexsort((listed, cells))
    starts = np.concatenate([[0], np.cumsum(np.bincount(cells, minlength=nx * nz))]).astype(np.int64)
    return starts, np.ascontiguousarray(listed[order], np.int64)


def loosened(broad: Broad, k: int, wlo: np.ndarray, whi: np.ndarray) -> Broad:
    """``broad`` with instance ``k`` loose (as it, unchanged, when ``k`` is loose already); ``wlo``, ``whi`` ``(I, 3)``
    the instances' world bounds now."""
    if broad.nx == 0 or np.any(broad.loose == k):
        return broad
    loose = np.zeros(wlo.shape[0], bool)
    loose[broad.loose] = True
    loose[k] = True
    return build_broad(wlo, whi, loose)


@_kernel
def _index(a: float, origin: float, cell: float, n: int) -> int:
    """The grid column (row) of coordinate ``a``: ``floor((a - origin) / cell)`` clamped into ``0 .. n - 1``."""
    q = np.floor((a - origin) / cell)
    if q < 0.0:
        return 0
    if q > n - 1:
        return n - 1
    return int(q)


@_kernel
def candidates(xa: float, xb: float, za: float, zb: float, total: int, x0: float, z0: float, cell: float, nx: int,
               nz: int, starts: np.ndarray, items: np.ndarray, loose: np.ndarray, mark: np.ndarray, stamp: int,
               out: np.ndarray) -> int:
    """The instances whose bounds may meet the plan-view box ``[xa, xb] × [za, zb]`` (grown by :data:`MARGIN`),
    written ascending into ``out`` ``(total,)``; returns how many.

    Every one of ``total`` instances where the box has a NaN side or meets
    more than :data:`SCAN_CELLS` cells. ``mark`` ``(total,)`` int: scratch
    that no entry of equals ``stamp`` on entry (a fresh stamp per query).
    """
    if not (xa == xa and xb == xb and za == za and zb == zb):
        for k in range(total):
            out[k] = k
        return total
    m = 0
    if nx > 0:
        ga = MARGIN * (1.0 + max(abs(xa), abs(xb), abs(za), abs(zb)))
        j0 = _index(xa - ga, x0, cell, nx)
        j1 = _index(xb + ga, x0, cell, nx)
        i0 = _index(za - ga, z0, cell, nz)
        i1 = _index(zb + ga, z0, cell, nz)
        if (j1 - j0 + 1) * (i1 - i0 + 1) > SCAN_CELLS:
            for k in range(total):
                out[k] = k
            return total
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                c = i * nx + j
                for q in range(starts[c], starts[c + 1]):
                    k = items[q]
                    if mark[k] != stamp:
                        mark[k] = stamp
                        out[m] = k
                        m += 1
    for q in range(loose.shape[0]):
        k = loose[q]
        if mark[k] != stamp:
            mark[k] = stamp
            out[m] = k
            m += 1
    for a in range(1, m):  # insertion sort: short runs, each already ascending
        v = out[a]
        b = a - 1
        while b >= 0 and out[b] > v:
            out[b + 1] = out[b]
            b -= 1
        out[b + 1] = v
    return m


@_kernel
def point_candidates(x: float, z: float, total: int, x0: float, z0: float, cell: float, nx: int, nz: int,
                     starts: np.ndarray, items: np.ndarray, loose: np.ndarray, out: np.ndarray) -> int:
    """The instances whose bounds may hold the plan-view point ``(x, z)``, written ascending into ``out``
    ``(total,)``; returns how many (every one of ``total`` where ``x`` or ``z`` is NaN).

    The point's own cell's list merged with the loose instances: the cell
    index is monotone in the coordinate (the same formula as the bounds'),
    so the cell of a point inside an instance's bounds lies within the cells
    the instance is listed in. A subset of :func:`candidates`' answer for the
    point's box, holding every instance that box's exact bounds tests pass.
    """
    if not (x == x and z == z):
        for k in range(total):
            out[k] = k
        return total
    a, b, m = 0, 0, 0
    if nx > 0:
        c = _index(z, z0, cell, nz) * nx + _index(x, x0, cell, nx)
        a, a1 = starts[c], starts[c + 1]
    else:
        a1 = 0
    b1 = loose.shape[0]
    while a < a1 or b < b1:
        if b >= b1 or (a < a1 and items[a] < loose[b]):
            out[m] = items[a]
            a += 1
        else:
            out[m] = loose[b]
            b += 1
        m += 1
    return m
