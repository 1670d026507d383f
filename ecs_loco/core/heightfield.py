"""A bilinear heightfield: a regular grid of height samples and its lookups.

``heights[i, j]`` is the height at ``x = x0 + j * cell``, ``z = z0 + i * cell``
(right-handed, +Y up, metres). Between samples the surface is the bilinear
interpolant of the four surrounding samples, so planes are reproduced exactly.
Every lookup clamps its query into the grid first: outside it the border
heights continue as a plateau, level in the outward direction.

Lookups take flat ``(n,)`` coordinate arrays (the caller broadcasts and
reshapes); NaN coordinates give NaN results and are not rejected.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ecs_loco.core import jit
from ecs_loco.core.vec import clamp

__all__ = ["Heightfield", "RANGE_TILE_M", "heights_array", "normal_from_gradient"]

#: Smallest side (m) of the tiles of the coarse min/max grid behind
#: :meth:`Heightfield.tile_range` (a whole number of cells): rectangles up to
#: this wide get a finite bound.
RANGE_TILE_M = 4.0


def heights_array(heights: Any) -> np.ndarray:
    """A private, read-only, C-ordered float64 copy of a finite 2-D grid of at least 2x2 samples.

    Raises ValueError naming ``heights`` and what is wrong (not numeric, not
    2-D, empty, too small, or the first non-finite sample and its index).
    """
    try:
        if isinstance(heights, (str, bytes)):
            raise TypeError
        arr = np.asarray(heights)
        if arr.dtype.kind not in "iuf":
            raise TypeError
    except (TypeError, ValueError):
        raise ValueError(f"heights must be a 2-D array of finite numbers, got {heights!r}") from None
    if arr.ndim != 2:
        raise ValueError(f"heights must be 2-D, got an array of shape {arr.shape}")
    if arr.size == 0:
        raise ValueError(f"heights must not be empty, got shape {arr.shape}")
    if arr.shape[0] < 2 or arr.shape[1] < 2:
        raise ValueError(f"heights needs at least 2x2 samples, got shape {arr.shape}")
    arr = np.array(arr, dtype=np.float64, order="C")
    bad = ~np.isfinite(arr)
    if bad.any():
        i, j = (int(k) for k in np.argwhere(bad)[0])
        raise ValueError(f"heights must be finite, got {arr[i, j]!r} at heights[{i}, {j}]")
    arr.flags.writeable = False
    return arr


def normal_from_gradient(gx: np.ndarray, gz: np.ndarray) -> np.ndarray:
    """Unit normals ``(-gx, 1, -gz) / |.|`` as an ``(n, 3)`` array (consumes its inputs)."""
    inv = gx * gx
    inv += gz * gz
    inv += 1.0
    np.sqrt(inv, out=inv)
    np.divide(1.0, inv, out=inv)
    n = np.empty(gx.shape + (3,))
    np.negative(gx, out=gx)
    np.multiply(gx, inv, out=n[:, 0])
    n[:, 1] = inv
    np.negative(gz, out=gz)
    np.multiply(gz, inv, out=n[:, 2])
    return n


class Heightfield:
    """The sampled grid and its bilinear lookups.

    ``heights`` must come from :func:`heights_array` (finite, read-only,
    ``(nz, nx)`` with both at least 2); ``cell`` > 0 is the sample spacing in
    metres and ``(x0, z0)`` the position of ``heights[0, 0]``. The grid spans
    ``[x0, x1] x [z0, z1]``.
    """

    __slots__ = ("heights", "table", "nz", "nx", "cell", "x0", "z0", "x1", "z1", "_vertex_gradient", "_tile_range")

    def __init__(self, heights: np.ndarray, cell: float, x0: float, z0: float) -> None:
        self.heights = heights
        self.table = heights.reshape(-1)
        self.nz, self.nx = heights.shape
        self.cell = cell
        self.x0, self.z0 = x0, z0
        self.x1 = x0 + (self.nx - 1) * cell
        self.z1 = z0 + (self.nz - 1) * cell
        self._vertex_gradient: tuple[np.ndarray, np.ndarray] | None = None
        self._tile_range: tuple[np.ndarray, np.ndarray] | None = None

    def cells(self, x: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Flat sample index of each query's cell corner (i, j) and the
        in-cell fractions ``(k, tx, tz)``, for 1-D coordinate arrays.

        Coordinates are clamped to the grid first, so anything outside reads
        the border cells with a fraction of 0 or 1.
        """
        u = clamp(x, self.x0, self.x1)
        u -= self.x0
        u /= self.cell
        v = clamp(z, self.z0, self.z1)
        v -= self.z0
        v /= self.cell
        with np.errstate(invalid="ignore"):  # NaN -> arbitrary int, clamped below; results stay NaN
            j = u.astype(np.intp)
            k = v.astype(np.intp)
        clamp(j, 0, self.nx - 2, out=j)
        clamp(k, 0, self.nz - 2, out=k)
        u -= j
        v -= k
        k *= self.nx
        k += j
        return k, u, v

    def gather(self, table: np.ndarray, k: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The four corner values (i,j), (i,j+1), (i+1,j), (i+1,j+1) of cells ``k``."""
        nx = self.nx
        return (
            np.take(table, k),
            np.take(table[1:], k),
            np.take(table[nx:], k),
            np.take(table[nx + 1 :], k),
        )

    def height(self, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Bilinear heights ``(n,)`` at the clamped queries."""
        return _height(self, x, z)

    def height_normal(self, x: np.ndarray, z: np.ndarray, smooth: bool) -> tuple[np.ndarray, np.ndarray]:
        """Heights ``(n,)`` and unit upward normals ``(n, 3)`` at the queries.

        Not ``smooth``: the exact normal of the bilinear patch, with the
        outward slope component zeroed across a clamped edge. ``smooth``:
        central-difference vertex normals blended bilinearly (continuous
        everywhere, still exact on planes).
        """
        return _height_normal(self, x, z, smooth)

    def height_reference(self, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        """:meth:`height` in numpy (the reference of its compiled twin)."""
        k, tx, tz = self.cells(x, z)
        h00, h01, h10, h11 = self.gather(self.table, k)
        h01 -= h00
        h01 *= tx
        h01 += h00  # height along the cell's low-z edge
        h11 -= h10
        h11 *= tx
        h11 += h10  # and along its high-z edge
        h11 -= h01
        h11 *= tz
        h11 += h01
        return h11

    def height_normal_reference(self, x: np.ndarray, z: np.ndarray, smooth: bool) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`height_normal` in numpy (the reference of its compiled twin)."""
        k, tx, tz = self.cells(x, z)
        h00, h01, h10, h11 = self.gather(self.table, k)
        d0 = h01 - h00  # x differences along both z edges
        d1 = h11 - h10
        lo = d0 * tx
        lo += h00
        hi = d1 * tx
        hi += h10
        hi -= lo  # z difference at this x
        h = hi * tz
        h += lo
        if smooth:
            gx_table, gz_table = self._vertex_gradients()
            gx = self._blend(gx_table, k, tx, tz)
            gz = self._blend(gz_table, k, tx, tz)
        else:
            # Exact gradient of the bilinear patch. Across a clamped edge the
            # height is constant, so that component is zero there.
            d1 -= d0
            d1 *= tz
            d1 += d0
            gx = d1
            gx /= self.cell
            gz = hi
            gz /= self.cell
            np.copyto(gx, 0.0, where=(x < self.x0) | (x > self.x1))
            np.copyto(gz, 0.0, where=(z < self.z0) | (z > self.z1))
        return h, normal_from_gradient(gx, gz)

    def _blend(self, table: np.ndarray, k: np.ndarray, tx: np.ndarray, tz: np.ndarray) -> np.ndarray:
        v00, v01, v10, v11 = self.gather(table, k)
        v01 -= v00
        v01 *= tx
        v01 += v00
        v11 -= v10
        v11 *= tx
        v11 += v10
        v11 -= v01
        v11 *= tz
        v11 += v01
        return v11

    def _vertex_gradients(self) -> tuple[np.ndarray, np.ndarray]:
        if self._vertex_gradient is None:
            gz, gx = np.gradient(self.heights, self.cell)
            self._vertex_gradient = (gx.reshape(-1), gz.reshape(-1))
        return self._vertex_gradient

    # ------------------------------------------------------------ range tiles

    def tile_cells(self) -> int:
        """Cells per side of a range tile: the fewest whose side is at least :data:`RANGE_TILE_M`."""
        return max(1, math.ceil(RANGE_TILE_M / self.cell))

    def tiles(self) -> tuple[np.ndarray, np.ndarray]:
        """Lowest and highest sample of each tile of T x T cells (``T = tile_cells()``), ``(tz, tx)``.

        Tile ``t`` along an axis covers samples ``t·T`` to ``t·T + T`` inclusive,
        so a cell ``j`` (samples ``j``, ``j + 1``) lies in tile ``j // T``.
        Computed once, on first use.
        """
        if self._tile_range is None:
            T = self.tile_cells()

            def reduce(a, axis, fn):
                n = a.shape[axis]
                t = -(-(n - 1) // T)
                widths = [(0, t * T + 1 - n) if ax == axis else (0, 0) for ax in range(2)]
                a = np.pad(a, widths, mode="edge")  # repeating the last sample changes no extreme
                body = np.take(a, np.arange(t * T), axis=axis)
                shape = list(body.shape)
                shape[axis : axis + 1] = [t, T]
                return fn(fn.reduce(body.reshape(shape), axis=axis + 1), np.take(a, np.arange(1, t + 1) * T, axis=axis))

            h = self.heights
            self._tile_range = (reduce(reduce(h, 1, np.minimum), 0, np.minimum),
                                reduce(reduce(h, 1, np.maximum), 0, np.maximum))
        return self._tile_range

    def tile_range(
        self, xa: np.ndarray, xb: np.ndarray, za: np.ndarray, zb: np.ndarray, bounds: tuple[float, float, float, float]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(ok, top, bottom)`` of the plan-view rectangles ``[xa, xb] x [za, zb]`` (arrays of one shape).

        ``ok``: the rectangle lies inside both the grid and ``bounds``
        ``(xmin, xmax, zmin, zmax)`` and spans at most two range tiles along
        each axis. ``top`` and ``bottom``: the highest and lowest sample of
        the (up to) two-by-two tiles from the rectangle's low corner, which
        bound every bilinear height inside it where ``ok``.
        """
        return _tile_range(self, xa, xb, za, zb, bounds)

    def circles_to_probe(
        self, position: np.ndarray, radius: np.ndarray, margin: float, limit: np.ndarray,
        bounds: tuple[float, float, float, float],
    ) -> tuple[np.ndarray, int]:
        """Which circles may see the ground vary by more than their ``limit``: ``(needs (B,) bool, count)``.

        Per body, the plan-view square of half side ``radius + margin`` (m)
        about ``position`` ``(B, 3)`` (world frame, only x and z read) is
        screened by :meth:`tile_range`: where it is ``ok``, ``top - bottom``
        bounds the variation of every height inside it; elsewhere the bound is
        ``inf``. ``needs`` is where that bound is not at most ``limit`` ``(B,)``
        (m; NaN needs), ``count`` how many do. ``bounds`` as in :meth:`tile_range`.
        """
        return _circles_to_probe(self, position, radius, margin, limit, bounds)

    def tile_range_reference(
        self, xa: np.ndarray, xb: np.ndarray, za: np.ndarray, zb: np.ndarray, bounds: tuple[float, float, float, float]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The numpy kernel of :meth:`tile_range` (its compiled twin takes the same arguments)."""
        lo, hi = self.tiles()
        T = self.tile_cells()
        bx0, bx1, bz0, bz1 = bounds
        inside = (xa >= max(bx0, self.x0)) & (xb <= min(bx1, self.x1)) & (za >= max(bz0, self.z0)) & (zb <= min(bz1, self.z1))
        with np.errstate(invalid="ignore"):
            # Cells as `cells` finds them (same monotone arithmetic), then their tiles.
            tj0, tj1 = (clamp(((clamp(v, self.x0, self.x1) - self.x0) / self.cell).astype(np.intp), 0, self.nx - 2) // T
                        for v in (xa, xb))
            tk0, tk1 = (clamp(((clamp(v, self.z0, self.z1) - self.z0) / self.cell).astype(np.intp), 0, self.nz - 2) // T
                        for v in (za, zb))
        ok = inside & (tj1 - tj0 <= 1) & (tk1 - tk0 <= 1)
        nt_z, nt_x = hi.shape
        tj1 = np.minimum(tj0 + 1, nt_x - 1)  # two tiles each way (one more only widens the bound)
        tk1 = np.minimum(tk0 + 1, nt_z - 1)
        top = np.maximum(np.maximum(hi[tk0, tj0], hi[tk0, tj1]), np.maximum(hi[tk1, tj0], hi[tk1, tj1]))
        bottom = np.minimum(np.minimum(lo[tk0, tj0], lo[tk0, tj1]), np.minimum(lo[tk1, tj0], lo[tk1, tj1]))
        return ok, top, bottom


@jit.twinned
def _height(field: Heightfield, x: np.ndarray, z: np.ndarray) -> np.ndarray:
    """:meth:`Heightfield.height` (the registry's entry point for its twin)."""
    return field.height_reference(x, z)


@jit.twinned
def _height_normal(field: Heightfield, x: np.ndarray, z: np.ndarray, smooth: bool) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`Heightfield.height_normal` (the registry's entry point for its twin)."""
    return field.height_normal_reference(x, z, smooth)


@jit.twinned
def _tile_range(
    field: Heightfield, xa: np.ndarray, xb: np.ndarray, za: np.ndarray, zb: np.ndarray,
    bounds: tuple[float, float, float, float],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:meth:`Heightfield.tile_range` (the registry's entry point for its twin)."""
    return field.tile_range_reference(xa, xb, za, zb, bounds)


@jit.twinned
def _circles_to_probe(
    field: Heightfield, position: np.ndarray, radius: np.ndarray, margin: float, limit: np.ndarray,
    bounds: tuple[float, float, float, float],
) -> tuple[np.ndarray, int]:
    """:meth:`Heightfield.circles_to_probe`: its squares' sides, :meth:`Heightfield.tile_range` and the test."""
    pad = radius + margin
    x, z = position[:, 0], position[:, 2]
    ok, top, bottom = field.tile_range(x - pad, x + pad, z - pad, z + pad, bounds)
    needs = ~(np.where(ok, top - bottom, np.inf) <= limit)
    return needs, int(np.count_nonzero(needs))
