"""Compiled twins of :mod:`ecs_loco.core.reach`'s move fractions, one leg at a time (same bits).

Each row runs the shortcut test, then if needed the two quadratics, with the
operations of ``max_fraction_in_annulus``/``_annulus_full`` in their order;
:func:`within_fraction` is ``max_fraction_within``/``_within_full`` for one
hip, for the led targets' twin (:mod:`ecs_loco.core.compiled.footing`).
"""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.compiled._numba import dot3 as _dot
from ecs_loco.core.compiled._numba import batched, kernel, prange
from ecs_loco.core.compiled._numba import maximum as _max
from ecs_loco.core.compiled._numba import minimum as _min
from ecs_loco.core.compiled.vec import F64, rows3
from ecs_loco.core.reach import SHORTCUT_MARGIN, SHORTCUT_SLACK, STILL2


def _radius_fits(r, n) -> bool:
    """A float64 ``(n,)`` array of radii, or one radius for every row."""
    if type(r) is np.ndarray:
        return r.dtype == F64 and (r.shape == (n,) or r.shape == ())
    return isinstance(r, (float, int, np.floating, np.integer)) and not isinstance(r, bool)


def _radii(r, n):
    return r if type(r) is np.ndarray and r.shape == (n,) else np.full(n, float(r))


def max_fraction_in_annulus(h0, h1, p, r_min, r_max):
    """``reach.max_fraction_in_annulus`` of ``(n, 3)`` rows."""
    n = h0.shape[0]
    out = np.empty(n)
    annulus_into(h0, h1, p, _radii(r_min, n), _radii(r_max, n), out)
    return out


def max_fraction_in_annulus_applies(h0, h1, p, r_min, r_max) -> bool:
    return rows3(h0, h1, p) and _radius_fits(r_min, h0.shape[0]) and _radius_fits(r_max, h0.shape[0])


@batched(rows=5)
def annulus_into(h0, h1, p, r_min, r_max, out):
    """``max_fraction_in_annulus`` of ``(n, 3)`` rows and ``(n,)`` radii into ``out`` ``(n,)``."""
    for i in prange(out.shape[0]):
        out[i] = annulus_row(h0[i, 0] - p[i, 0], h0[i, 1] - p[i, 1], h0[i, 2] - p[i, 2],
                             h1[i, 0] - h0[i, 0], h1[i, 1] - h0[i, 1], h1[i, 2] - h0[i, 2], r_min[i], r_max[i])


@kernel
def annulus_row(e0, e1, e2, f0, f1, f2, rmin, rmax):
    """``max_fraction_in_annulus`` of one hip ``e`` from its anchor moving by ``f`` (the shortcut, then the quadratics)."""
    a = _dot(f0, f1, f2, f0, f1, f2)
    ee = _dot(e0, e1, e2, e0, e1, e2)
    g0, g1, g2 = e0 + f0, e1 + f1, e2 + f2
    gg = _dot(g0, g1, g2, g0, g1, g2)
    r2 = rmax * rmax
    if ee <= r2 and gg <= r2 and math.sqrt(ee) - math.sqrt(a) > rmin * (1.0 + SHORTCUT_SLACK) + SHORTCUT_MARGIN:
        return 1.0
    b = 2.0 * _dot(e0, e1, e2, f0, f1, f2)
    moves = a > STILL2
    c = ee - r2
    disc = _max(b * b - (4.0 * a) * c, 0.0)
    t_exit = (-b + math.sqrt(disc)) / (2.0 * a)
    t_in = _min(_max(t_exit, 0.0), 1.0) if moves else 1.0
    if gg - r2 <= 0.0:
        t_in = 1.0
    if c <= 0.0:
        within = t_in
    else:
        within = 1.0 if b < 0.0 else 0.0
    c = ee - rmin * rmin
    disc = b * b - (4.0 * a) * c
    t_enter = (-b - math.sqrt(_max(disc, 0.0))) / (2.0 * a)
    if c >= 0.0:
        enters = moves and disc > 0.0 and t_enter >= 0.0 and t_enter <= 1.0
        outside = t_enter if enters else 1.0
    else:
        outside = 1.0 if b > 0.0 else 0.0
    return _min(within, outside)


@kernel
def within_fraction(e0, e1, e2, f0, f1, f2, r2):
    """``max_fraction_within`` of one hip ``e`` from its foot moving by ``f``, squared radius ``r2``."""
    g0, g1, g2 = e0 + f0, e1 + f1, e2 + f2
    ee = _dot(e0, e1, e2, e0, e1, e2)
    gg = _dot(g0, g1, g2, g0, g1, g2)
    if ee - r2 <= 0.0 and gg - r2 <= 0.0:
        return 1.0
    a = _dot(f0, f1, f2, f0, f1, f2)
    b = 2.0 * _dot(e0, e1, e2, f0, f1, f2)
    c = ee - r2
    disc = _max(b * b - (4.0 * a) * c, 0.0)
    t_exit = (-b + math.sqrt(disc)) / (2.0 * a)
    t_inside = _min(_max(t_exit, 0.0), 1.0) if a > STILL2 else 1.0
    if gg - r2 <= 0.0:
        t_inside = 1.0
    if c <= 0.0:
        return t_inside
    return 1.0 if b < 0.0 else 0.0


def leaves_reach(h0, h1, p, r_max, r_min):
    """``reach.leaves_reach`` of ``(n, 3)`` rows: both distances and the test in one pass."""
    n = h0.shape[0]
    return leaves_reach_rows(h0, h1, p, _radii(r_max, n), _radii(r_min, n))


def leaves_reach_applies(h0, h1, p, r_max, r_min) -> bool:
    return rows3(h0, h1, p) and _radius_fits(r_max, h0.shape[0]) and _radius_fits(r_min, h0.shape[0])


@kernel
def leaves_reach_rows(h0, h1, p, r_max, r_min):
    """Per row, the distances summed ``(x² + y²) + z²`` as ``vec.distance`` sums them, then the band test."""
    n = h0.shape[0]
    out = np.empty(n, np.bool_)
    for i in range(n):
        a0, a1, a2 = h0[i, 0] - p[i, 0], h0[i, 1] - p[i, 1], h0[i, 2] - p[i, 2]
        b0, b1, b2 = h1[i, 0] - p[i, 0], h1[i, 1] - p[i, 1], h1[i, 2] - p[i, 2]
        d0 = math.sqrt((a0 * a0 + a1 * a1) + a2 * a2)
        d1 = math.sqrt((b0 * b0 + b1 * b1) + b2 * b2)
        out[i] = (d1 > r_max[i] and d1 > d0) or (d1 < r_min[i] and d1 < d0)
    return out


def chain_fraction_in_annulus(h0, h1, p, r_min, r_max, limb_body, chain_root):
    """``reach.chain_fraction_in_annulus``: the legs' fractions, then the least per body and per chain, one call."""
    n = h0.shape[0]
    return chain_fraction_rows(h0, h1, p, _radii(r_min, n), _radii(r_max, n), limb_body, chain_root)


def chain_fraction_in_annulus_applies(h0, h1, p, r_min, r_max, limb_body, chain_root) -> bool:
    """``(L, 3)`` float64 rows and radii as :func:`max_fraction_in_annulus_applies`, int ``(L,)`` and ``(B,)`` indices."""
    n = h0.shape[0] if type(h0) is np.ndarray else -1
    return (
        max_fraction_in_annulus_applies(h0, h1, p, r_min, r_max)
        and type(limb_body) is np.ndarray and limb_body.dtype.kind == "i" and limb_body.shape == (n,)
        and type(chain_root) is np.ndarray and chain_root.dtype.kind == "i" and chain_root.ndim == 1
    )


#: The serial build, for kernels that call it (numba resolves a global dispatcher, not an attribute).
_annulus_serial = annulus_into.serial


@kernel
def _least_into(out, index, value):
    """``np.minimum.at(out, index, value)`` in index order (a NaN, once met, stays)."""
    B = out.shape[0]
    for i in range(value.shape[0]):
        b = index[i]
        if b < 0 or b >= B:
            raise IndexError("chain_fraction_in_annulus: a body index is out of range")
        s, t = out[b], value[i]
        if s == s:
            out[b] = t if t != t else _min(s, t)


@kernel
def chain_fraction_rows(h0, h1, p, r_min, r_max, limb_body, chain_root):
    """Each leg's fraction (``annulus_into``'s serial loop), its body's least, its chain's least, per body."""
    t = np.empty(h0.shape[0])
    _annulus_serial(h0, h1, p, r_min, r_max, t)
    B = chain_root.shape[0]
    scale = np.ones(B)
    _least_into(scale, limb_body, t)
    chain = np.ones(B)
    _least_into(chain, chain_root, scale)
    out = np.empty(B)
    for b in range(B):
        out[b] = chain[chain_root[b]]
    return out
