"""How far a body may move before a planted leg is over-stretched (or folded too tight).

A planted tip ``p`` must stay within ``radius`` of its hip while the hip moves
from ``h0`` to ``h1``. :func:`max_fraction_within` returns the largest ``t``
in [0, 1] such that ``|h0 + t·(h1 − h0) − p| <= radius`` (hip motion taken as
linear over one tick). A hip already outside the radius may move only inward:
``t = 1`` if the move brings it closer, else 0.
Batch contract: points ``(..., 3)``, ``radius`` ``(...)``; result ``(...)``.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ecs_loco.core import jit
from ecs_loco.core.vec import clamp, distance, dot

#: A move whose squared length is at most this is no move (the quadratics would divide by it).
STILL2 = 1e-18
#: Relative and absolute slack that keeps the annulus shortcut off where rounding could decide.
SHORTCUT_SLACK = 1e-9
SHORTCUT_MARGIN = 1e-12


def max_fraction_within(h0: npt.ArrayLike, h1: npt.ArrayLike, p: npt.ArrayLike, radius: npt.ArrayLike) -> np.ndarray:
    """Largest ``t`` in [0, 1] keeping the hip within ``radius`` of ``p`` (see the module doc)."""
    e = np.asarray(h0, np.float64) - p
    f = np.asarray(h1, np.float64) - h0
    r2 = np.asarray(radius, np.float64) ** 2
    # Both ends inside (the common case) is 1 without the quadratic (a ball is convex).
    g = e + f
    easy = (dot(e, e) - r2 <= 0.0) & (dot(g, g) - r2 <= 0.0)
    if easy.all():
        return np.ones(easy.shape)
    if easy.mean() > 0.5 and e.ndim == 2:
        out = np.ones(easy.shape)
        hard = np.flatnonzero(~easy)
        out[hard] = _within_full(e[hard], f[hard], np.broadcast_to(radius, easy.shape)[hard])
        return out
    return _within_full(e, f, radius)


def _within_full(e, f, radius) -> np.ndarray:
    a = dot(f, f)
    b = 2.0 * dot(e, f)
    c = dot(e, e) - np.asarray(radius, np.float64) ** 2
    disc = np.maximum(b * b - 4.0 * a * c, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_exit = (-b + np.sqrt(disc)) / (2.0 * a)
    t_inside = np.where(a > STILL2, clamp(t_exit, 0.0, 1.0), 1.0)
    # End position already inside: the whole move is fine when the segment
    # never leaves the ball (convexity: both ends inside is enough).
    end_inside = (dot(e + f, e + f) - np.asarray(radius, np.float64) ** 2) <= 0.0
    t_inside = np.where(end_inside, 1.0, t_inside)
    t_outside = np.where(b < 0.0, 1.0, 0.0)
    return np.where(c <= 0.0, t_inside, t_outside)


def max_fraction_outside(h0: npt.ArrayLike, h1: npt.ArrayLike, p: npt.ArrayLike, radius: npt.ArrayLike) -> np.ndarray:
    """Largest ``t`` in [0, 1] such that the hip stays at least ``radius`` from ``p`` on the way.

    A hip already closer may move only outward: ``t = 1`` if the move takes it
    farther away, else 0. Same batch contract as :func:`max_fraction_within`.
    """
    e = np.asarray(h0, np.float64) - p
    f = np.asarray(h1, np.float64) - h0
    r2 = np.asarray(radius, np.float64) ** 2
    a = dot(f, f)
    b = 2.0 * dot(e, f)
    c = dot(e, e) - r2
    disc = b * b - 4.0 * a * c
    with np.errstate(divide="ignore", invalid="ignore"):
        t_enter = (-b - np.sqrt(np.maximum(disc, 0.0))) / (2.0 * a)
    enters = (a > STILL2) & (disc > 0.0) & (t_enter >= 0.0) & (t_enter <= 1.0)
    t_outside = np.where(enters, t_enter, 1.0)
    t_inside = np.where(b > 0.0, 1.0, 0.0)
    return np.where(c >= 0.0, t_outside, t_inside)


@jit.twinned
def max_fraction_in_annulus(h0: npt.ArrayLike, h1: npt.ArrayLike, p: npt.ArrayLike, r_min: npt.ArrayLike,
                            r_max: npt.ArrayLike) -> np.ndarray:
    """Largest ``t`` keeping ``r_min <= |hip − p| <= r_max`` along the move (see both kernels above).

    Equal, bit for bit, to ``minimum(max_fraction_within(h0, h1, p, r_max),
    max_fraction_outside(h0, h1, p, r_min))``; written for speed (Movement and
    Gait call it on every limb each tick): the two tests share the move's
    vectors and dot products instead of computing them twice.
    """
    h0 = np.asarray(h0, np.float64)
    e = h0 - p
    f = np.asarray(h1, np.float64) - h0
    a = dot(f, f)
    ee = dot(e, e)
    g = e + f
    r_max2 = np.asarray(r_max, np.float64) ** 2
    r_min = np.asarray(r_min, np.float64)
    # Most legs end well inside the band: both ends within r_max (a ball is convex) and
    # the start farther than r_min by more than the move's length. Those get 1 without
    # the quadratics, which run on the rest only. The slack keeps the shortcut off
    # where rounding could make the quadratic disagree.
    easy = (ee <= r_max2) & (dot(g, g) <= r_max2)
    easy &= np.sqrt(ee) - np.sqrt(a) > r_min * (1.0 + SHORTCUT_SLACK) + SHORTCUT_MARGIN
    if easy.all():
        return np.ones(easy.shape)
    if easy.mean() > 0.5 and e.ndim == 2:
        out = np.ones(easy.shape)
        hard = np.flatnonzero(~easy)
        out[hard] = _annulus_full(e[hard], f[hard], a[hard], ee[hard], g[hard],
                                  np.broadcast_to(r_max2, easy.shape)[hard], np.broadcast_to(r_min, easy.shape)[hard])
        return out
    return _annulus_full(e, f, a, ee, g, r_max2, r_min)


def _annulus_full(e, f, a, ee, g, r2, r_min) -> np.ndarray:
    """:func:`max_fraction_in_annulus` from the move's vectors and dot products (``r2 = r_max**2``)."""
    b = 2.0 * dot(e, f)
    moves = a > STILL2
    with np.errstate(divide="ignore", invalid="ignore"):
        # Within r_max.
        c = ee - r2
        disc = np.maximum(b * b - 4.0 * a * c, 0.0)
        t_exit = (-b + np.sqrt(disc)) / (2.0 * a)
        t_in = np.where(moves, clamp(t_exit, 0.0, 1.0), 1.0)
        t_in = np.where(dot(g, g) - r2 <= 0.0, 1.0, t_in)
        within = np.where(c <= 0.0, t_in, np.where(b < 0.0, 1.0, 0.0))
        # Outside r_min.
        c = ee - r_min**2
        disc = b * b - 4.0 * a * c
        t_enter = (-b - np.sqrt(np.maximum(disc, 0.0))) / (2.0 * a)
    enters = moves & (disc > 0.0) & (t_enter >= 0.0) & (t_enter <= 1.0)
    outside = np.where(c >= 0.0, np.where(enters, t_enter, 1.0), np.where(b > 0.0, 1.0, 0.0))
    return np.minimum(within, outside)


@jit.twinned
def leaves_reach(h0: np.ndarray, h1: np.ndarray, p: np.ndarray, r_max: npt.ArrayLike,
                 r_min: npt.ArrayLike) -> np.ndarray:
    """``(n,)`` bool: the hip's move from ``h0`` to ``h1`` ``(n, 3)`` takes it out of its band about ``p`` ``(n, 3)``.

    Out: the hip ends farther from ``p`` than ``r_max`` and farther than it started, or nearer than ``r_min``
    and nearer than it started (a hip already outside may move back toward the band). Radii ``(n,)`` or
    one for every row, in metres.
    """
    d0 = distance(h0, p)
    d1 = distance(h1, p)
    return ((d1 > r_max) & (d1 > d0)) | ((d1 < r_min) & (d1 < d0))


@jit.twinned
def chain_fraction_in_annulus(h0: np.ndarray, h1: np.ndarray, p: np.ndarray, r_min: npt.ArrayLike,
                              r_max: npt.ArrayLike, limb_body: np.ndarray, chain_root: np.ndarray) -> np.ndarray:
    """``(B,)`` for each body the least :func:`max_fraction_in_annulus` over every leg of its chain.

    ``h0``, ``h1``, ``p`` ``(L, 3)`` world hips before and after and anchors, radii ``(L,)`` or one for
    every leg (metres); ``limb_body`` ``(L,)`` each leg's body, ``chain_root`` ``(B,)`` each body's chain
    root (itself for a single body). A body with no legs takes 1, and every body of a chain takes its
    chain's least, so a chain moves as one. NaN fractions win, as ``np.minimum`` lets them.
    Raises ``IndexError`` for a body or root index out of range.
    """
    t = max_fraction_in_annulus(h0, h1, p, r_min, r_max)
    scale = np.ones(len(chain_root))
    np.minimum.at(scale, limb_body, t)
    chain = np.ones(len(chain_root))
    np.minimum.at(chain, chain_root, scale)
    return chain[chain_root]
