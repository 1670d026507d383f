"""Compiled twins of the heightfield lookups of :class:`ecs_loco.core.heightfield.Heightfield` (same bits).

One query at a time: clamp into the grid, find the cell, blend its four
corners, exactly as ``Heightfield.cells``, ``Heightfield.height`` and
``Heightfield.height_normal`` (not smooth) do with whole arrays.

:func:`height` and :func:`height_normal` (with :func:`height_normal_applies`)
are the twins of those two methods, with their signatures (the heightfield
first), for :func:`ecs_loco.core.jit.wire`.
"""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.compiled._numba import batched, kernel, prange
from ecs_loco.core.compiled._numba import maximum as _max
from ecs_loco.core.compiled._numba import minimum as _min
from ecs_loco.core.compiled.vec import F64, frozen_c


def height(field, x, z):
    """``Heightfield.height``: bilinear heights ``(n,)`` of the queries ``x, z`` ``(n,)``."""
    out = np.empty(x.shape)
    height_into(field.table, field.nx, field.nz, field.x0, field.z0, field.x1, field.z1, field.cell, frozen_c(x),
                frozen_c(z), out)
    return out


def height_normal(field, x, z, smooth):
    """``Heightfield.height_normal`` with the patch's own normals: heights ``(n,)`` and unit normals ``(n, 3)``."""
    h = np.empty(x.shape)
    n = np.empty(x.shape + (3,))
    height_normal_into(field.table, field.nx, field.nz, field.x0, field.z0, field.x1, field.z1, field.cell,
                       frozen_c(x), frozen_c(z), h, n)
    return h, n


def tile_range(field, xa, xb, za, zb, bounds):
    """``Heightfield.tile_range`` of rectangles given as float64 arrays of one shape."""
    lo, hi = field.tiles()
    shape = xa.shape
    ok = np.empty(xa.size, dtype=np.bool_)
    top = np.empty(xa.size)
    bottom = np.empty(xa.size)
    bx0, bx1, bz0, bz1 = bounds
    tile_range_into(lo, hi, field.tile_cells(), field.nx, field.nz, field.x0, field.z0, field.x1, field.z1, field.cell,
                    max(bx0, field.x0), min(bx1, field.x1), max(bz0, field.z0), min(bz1, field.z1),
                    xa.reshape(-1), xb.reshape(-1), za.reshape(-1), zb.reshape(-1), ok, top, bottom)
    return ok.reshape(shape), top.reshape(shape), bottom.reshape(shape)


def tile_range_applies(field, xa, xb, za, zb, bounds) -> bool:
    """float64 arrays of one shape (the reference broadcasts others)."""
    return all(type(v) is np.ndarray and v.dtype == np.float64 and v.shape == xa.shape for v in (xa, xb, za, zb))


@kernel
def _tile(v, x0, x1, cell, n, T):
    """The range tile along one axis of the cell ``v`` lies in (``Heightfield.tile_range``'s clamped cells)."""
    j, _ = _cell(v, x0, x1, cell, n)
    return j // T


@kernel
def tile_range_into(lo, hi, T, nx, nz, x0, z0, x1, z1, cell, ax0, ax1, az0, az1, xa, xb, za, zb, ok, top, bottom):
    """Per rectangle ``(n,)``: inside the grid and bounds within two tiles each way, and its tiles' extremes."""
    nt_z, nt_x = hi.shape
    for i in range(xa.shape[0]):
        inside = (xa[i] >= ax0) and (xb[i] <= ax1) and (za[i] >= az0) and (zb[i] <= az1)
        tj0 = _tile(xa[i], x0, x1, cell, nx, T)
        tj1 = _tile(xb[i], x0, x1, cell, nx, T)
        tk0 = _tile(za[i], z0, z1, cell, nz, T)
        tk1 = _tile(zb[i], z0, z1, cell, nz, T)
        ok[i] = inside and (tj1 - tj0 <= 1) and (tk1 - tk0 <= 1)
        tj1 = tj0 + 1 if tj0 + 1 < nt_x - 1 else nt_x - 1
        tk1 = tk0 + 1 if tk0 + 1 < nt_z - 1 else nt_z - 1
        top[i] = _max(_max(hi[tk0, tj0], hi[tk0, tj1]), _max(hi[tk1, tj0], hi[tk1, tj1]))
        bottom[i] = _min(_min(lo[tk0, tj0], lo[tk0, tj1]), _min(lo[tk1, tj0], lo[tk1, tj1]))


def circles_to_probe_applies(field, position, radius, margin, limit, bounds) -> bool:
    """float64 ``(B, 3)`` positions with float64 ``(B,)`` radii and limits and a float margin."""
    if type(position) is not np.ndarray or position.ndim != 2 or position.shape[1] != 3 or position.dtype != F64:
        return False
    shape = position.shape[:1]
    return (type(margin) is float and all(type(a) is np.ndarray and a.dtype == F64 and a.shape == shape
                                          for a in (radius, limit)))


def circles_to_probe(field, position, radius, margin, limit, bounds):
    """``Heightfield.circles_to_probe`` in one loop over the bodies (each square's tiles as :func:`tile_range`)."""
    lo, hi = field.tiles()
    needs = np.empty(position.shape[0], dtype=np.bool_)
    bx0, bx1, bz0, bz1 = bounds
    count = circles_to_probe_into(lo, hi, field.tile_cells(), field.nx, field.nz, field.x0, field.z0, field.x1,
                                  field.z1, field.cell, max(bx0, field.x0), min(bx1, field.x1), max(bz0, field.z0),
                                  min(bz1, field.z1), position, radius, margin, limit, needs)
    return needs, count


@kernel
def circles_to_probe_into(lo, hi, T, nx, nz, x0, z0, x1, z1, cell, ax0, ax1, az0, az1, position, radius, margin,
                          limit, needs):
    """Into ``needs`` ``(B,)``: a square's tiles do not bound its variation within ``limit``; returns how many."""
    nt_z, nt_x = hi.shape
    count = 0
    for b in range(position.shape[0]):
        pad = radius[b] + margin
        xa, xb = position[b, 0] - pad, position[b, 0] + pad
        za, zb = position[b, 2] - pad, position[b, 2] + pad
        inside = (xa >= ax0) and (xb <= ax1) and (za >= az0) and (zb <= az1)
        tj0 = _tile(xa, x0, x1, cell, nx, T)
        tj1 = _tile(xb, x0, x1, cell, nx, T)
        tk0 = _tile(za, z0, z1, cell, nz, T)
        tk1 = _tile(zb, z0, z1, cell, nz, T)
        bound = np.inf
        if inside and (tj1 - tj0 <= 1) and (tk1 - tk0 <= 1):
            tj1 = tj0 + 1 if tj0 + 1 < nt_x - 1 else nt_x - 1
            tk1 = tk0 + 1 if tk0 + 1 < nt_z - 1 else nt_z - 1
            top = _max(_max(hi[tk0, tj0], hi[tk0, tj1]), _max(hi[tk1, tj0], hi[tk1, tj1]))
            bottom = _min(_min(lo[tk0, tj0], lo[tk0, tj1]), _min(lo[tk1, tj0], lo[tk1, tj1]))
            bound = top - bottom
        needs[b] = not (bound <= limit[b])
        if needs[b]:
            count += 1
    return count


def height_normal_applies(field, x, z, smooth) -> bool:
    """The patch's exact normals (smoothed ones blend vertex gradients: numpy only)."""
    return not smooth


@kernel
def _cell(x, x0, x1, cell, n):
    """Cell index along one axis and the fraction in it (``Terrain._cells``)."""
    if x != x:
        u = x  # numpy's clamp keeps NaN
    else:
        u = x if x > x0 else x0
        u = u if u < x1 else x1
    u = (u - x0) / cell
    j = int(u) if u == u else 0  # NaN stays NaN through the fraction
    j = j if j > 0 else 0
    j = j if j < n - 2 else n - 2
    return j, u - j


@kernel
def _corners(table, nx, nz, x0, z0, x1, z1, cell, x, z):
    """``(tx, tz, h00, h01, h10, h11)``: the fractions of one query ``(x, z)`` in its cell and the cell's
    corner heights (``h01`` one step along x from ``h00``, ``h10`` one along z)."""
    j, tx = _cell(x, x0, x1, cell, nx)
    k, tz = _cell(z, z0, z1, cell, nz)
    c = k * nx + j
    return tx, tz, table[c], table[c + 1], table[c + nx], table[c + nx + 1]


@kernel
def height_at(table, nx, nz, x0, z0, x1, z1, cell, x, z):
    """The bilinear height of one query ``(x, z)`` (the grid as :func:`height_into` takes it)."""
    tx, tz, h00, h01, h10, h11 = _corners(table, nx, nz, x0, z0, x1, z1, cell, x, z)
    lo = (h01 - h00) * tx + h00
    hi = (h11 - h10) * tx + h10
    return (hi - lo) * tz + lo


@kernel
def height_normal_at(table, nx, nz, x0, z0, x1, z1, cell, x, z):
    """``(h, n0, n1, n2)``: the bilinear height of one query and the patch's exact unit normal there."""
    tx, tz, h00, h01, h10, h11 = _corners(table, nx, nz, x0, z0, x1, z1, cell, x, z)
    d0 = h01 - h00
    d1 = h11 - h10
    lo = d0 * tx + h00
    hi = d1 * tx + h10
    hi = hi - lo
    h = hi * tz + lo
    gx = ((d1 - d0) * tz + d0) / cell
    gz = hi / cell
    if x < x0 or x > x1:
        gx = 0.0
    if z < z0 or z > z1:
        gz = 0.0
    inv = 1.0 / math.sqrt((gx * gx + gz * gz) + 1.0)
    return h, -gx * inv, inv, -gz * inv


@batched(rows=8)
def height_into(table, nx, nz, x0, z0, x1, z1, cell, x, z, out):
    """Bilinear heights of the queries ``x, z`` ``(n,)`` into ``out`` ``(n,)``."""
    for i in prange(x.shape[0]):
        out[i] = height_at(table, nx, nz, x0, z0, x1, z1, cell, x[i], z[i])


@batched(rows=8)
def height_normal_into(table, nx, nz, x0, z0, x1, z1, cell, x, z, out_h, out_n):
    """Bilinear heights ``(n,)`` and the patch's exact unit normals ``(n, 3)``."""
    for i in prange(x.shape[0]):
        out_h[i], out_n[i, 0], out_n[i, 1], out_n[i, 2] = height_normal_at(table, nx, nz, x0, z0, x1, z1, cell,
                                                                           x[i], z[i])
