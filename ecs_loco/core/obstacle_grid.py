"""A uniform plan-view grid over obstacle bounding boxes: candidate pairs without an all-pairs mask.

Terrain queries test every ``(obstacle, point)`` pair's bounding boxes before
the exact test. With a hundred obstacles (a demo level with trees, rocks and
walls) and a thousand feet, that all-pairs mask is most of a tick's terrain
cost. The grid buckets each obstacle's plan-view (x, z) bounding box into
square cells once, when obstacles change; a query then looks only at the
obstacles of the cells its point or segment box touches, and applies exactly
the same bounding-box comparisons. Results are therefore identical to the
all-pairs mask, pair for pair and in the same order (obstacle-major, as
:func:`numpy.flatnonzero` of an ``(M, n)`` mask gives them): the tests compare
the two bit for bit.

Shapes: obstacle boxes ``lo``/``hi`` are ``(3, M, 1)`` world bounds (the
layout of the terrain's packed obstacles); query points are ``x``, ``z`` of
shape ``(n,)``; query segment boxes are ``lo``/``hi`` of shape ``(3, n)``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from collections.abc import Callable

#: Obstacle packs smaller than this use the all-pairs mask (cheaper than bucketing).
GRID_MIN_OBSTACLES = 24
#: Side of a grid cell in metres, at least; more cells than GRID_MAX_CELLS per axis coarsen it.
GRID_CELL_M = 8.0
GRID_MAX_CELLS = 128


class ObstacleGrid:
    """Obstacles ``k`` bucketed by the plan-view cells their bounding box overlaps (CSR layout)."""

    __slots__ = ("lo", "hi", "x0", "z0", "cell", "nx", "nz", "starts", "items")

    def __init__(self, lo: np.ndarray, hi: np.ndarray) -> None:
        self.lo, self.hi = lo, hi
        lx, hx = lo[0, :, 0], hi[0, :, 0]
        lz, hz = lo[2, :, 0], hi[2, :, 0]
        self.x0, self.z0 = float(lx.min()), float(lz.min())
        extent = max(float(hx.max()) - self.x0, float(hz.max()) - self.z0, 1e-9)
        self.cell = max(GRID_CELL_M, extent / GRID_MAX_CELLS)
        self.nx = int((float(hx.max()) - self.x0) // self.cell) + 1
        self.nz = int((float(hz.max()) - self.z0) // self.cell) + 1
        cx0, cx1 = self._cx(lx), self._cx(hx)
        cz0, cz1 = self._cz(lz), self._cz(hz)
        wide, deep = cx1 - cx0 + 1, cz1 - cz0 + 1
        per = wide * deep
        k = np.repeat(np.arange(len(lx)), per)
        # Offset of each (obstacle, covered cell) entry inside its obstacle's block.
        local = np.arange(per.sum()) - np.repeat(np.cumsum(per) - per, per)
        cells = (np.repeat(cz0, per) + local // np.repeat(wide, per)) * self.nx + np.repeat(cx0, per) + local % np.repeat(
            wide, per
        )
        order = np.lexsort((k, cells))  # by cell, obstacles ascending within a cell
        self.items = k[order]
        counts = np.bincount(cells, minlength=self.nx * self.nz)
        self.starts = np.concatenate([[0], np.cumsum(counts)])

    def _cx(self, x: np.ndarray) -> np.ndarray:
        with np.errstate(invalid="ignore"):  # NaN and inf cast to a cell far off the grid
            return np.floor((x - self.x0) / self.cell).astype(np.int64)

    def _cz(self, z: np.ndarray) -> np.ndarray:
        with np.errstate(invalid="ignore"):
            return np.floor((z - self.z0) / self.cell).astype(np.int64)

    def _expand(self, q: np.ndarray, cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """All (obstacle, query) candidates of query rows ``q`` in grid ``cells`` (same length)."""
        first, count = self.starts[cells], self.starts[cells + 1] - self.starts[cells]
        total = int(count.sum())
        if total == 0:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        local = np.arange(total) - np.repeat(np.cumsum(count) - count, count)
        return self.items[np.repeat(first, count) + local], np.repeat(q, count)

    @staticmethod
    def _obstacle_major(k: np.ndarray, q: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
        key = np.unique(k * n + q)  # sorted and free of the duplicates of overlapping cells
        k = key // n
        return k, key - k * n

    def point_pairs(self, x: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(obstacle, point)`` pairs whose obstacle's plan-view box covers the point ``(x[i], z[i])``."""
        n = x.shape[0]
        cx, cz = self._cx(x), self._cz(z)
        q = np.flatnonzero((cx >= 0) & (cx < self.nx) & (cz >= 0) & (cz < self.nz))  # NaN maps out of range
        k, q = self._expand(q, cz[q] * self.nx + cx[q])
        lo, hi = self.lo, self.hi
        xq, zq = x[q], z[q]
        ok = (xq >= lo[0, k, 0]) & (xq <= hi[0, k, 0]) & (zq >= lo[2, k, 0]) & (zq <= hi[2, k, 0])
        return self._obstacle_major(k[ok], q[ok], n)

    def segment_pairs(self, slo: np.ndarray, shi: np.ndarray,
                      brute: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
        """``(obstacle, segment)`` pairs whose 3-D boxes meet; ``slo``/``shi`` are ``(3, n)``.

        Segment boxes spanning more than two cells along an axis (rare: longer
        than a cell) go to ``brute(rows)``, the all-pairs mask over those rows,
        which returns ``(obstacle, row-position)`` pairs.
        """
        n = slo.shape[1]
        cx0, cx1 = np.maximum(self._cx(slo[0]), 0), np.minimum(self._cx(shi[0]), self.nx - 1)
        cz0, cz1 = np.maximum(self._cz(slo[2]), 0), np.minimum(self._cz(shi[2]), self.nz - 1)
        meets = (cx0 <= cx1) & (cz0 <= cz1)  # False for NaN and for boxes off the grid
        small = meets & (cx1 - cx0 <= 1) & (cz1 - cz0 <= 1)
        q = np.flatnonzero(small)
        # The (at most) four corner cells cover a box at most two cells wide and deep.
        corners = [cz * self.nx + cx for cz in (cz0[q], cz1[q]) for cx in (cx0[q], cx1[q])]
        k, qq = self._expand(np.tile(q, 4), np.concatenate(corners))
        lo, hi = self.lo, self.hi
        ok = np.ones(k.shape, bool)
        for a in (0, 2, 1):
            ok &= (slo[a, qq] <= hi[a, k, 0]) & (shi[a, qq] >= lo[a, k, 0])
        k, qq = k[ok], qq[ok]
        # Infinite ends cast to no cell, yet their boxes meet obstacles: the mask decides those too.
        unbounded = ~(np.isfinite(slo[0]) & np.isfinite(shi[0]) & np.isfinite(slo[2]) & np.isfinite(shi[2]))
        big = np.flatnonzero(~small & (meets | unbounded))
        if big.size:
            bk, bq = brute(big)
            k, qq = np.concatenate([k, bk]), np.concatenate([qq, big[bq]])
        return self._obstacle_major(k, qq, n)
