"""Walls of walkable meshes: solid blocks too tall to step onto, seen by casting along the way.

On a ground of meshes the ground casts start a chain's length over the
asking body (so a bridge overhead is never ground). A walkable block whose
top stands higher than that start is then invisible to them: the cast starts
inside it and finds the floor under it. :func:`wall_hits` finds such blocks
by casting along the way instead (the ground's batched ``raycast``): a hit
on a walkable face steeper than the caller's ``wall_slope_deg`` knob (by
default as steep as a foothold may be, ``FootingTuning.max_slope_deg``) is a
wall when the solid behind it rises above the ground casts' start height
there. A lower block is a step: the ground casts see its top and the usual
rules judge it. Where the ground can tell which ways pass near no steep face
at all (``near_steep``, :meth:`ecs_loco.MeshGround.near_steep`), those are not
cast: they could only hit faces that are no wall.

Only grounds that answer ``raycast`` (:class:`ecs_loco.MeshGround`) have
such walls; on any other ground (:class:`ecs_loco.Terrain`, whose ground is
seen from the sky) :func:`casts_rays` is False and nothing here is asked.
Untraversable meshes are not walls of this kind: ``Ground.segment_blocked``
already blocks them.

A creature that climbs (the body's ``climb``) is not stopped by a face of a
climbable mesh: it walks onto it. Every other face stops everyone.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["casts_rays", "climbers", "wall_hits", "INSIDE_PUSH"]

#: How far (m) past a wall hit the ground there is looked up, so the cast finds the solid's top and not its face.
INSIDE_PUSH = 1e-3


def casts_rays(ground: Any) -> bool:
    """Whether ``ground`` answers batched ray casts (``raycast``), and so may have walls of walkable meshes."""
    return callable(getattr(ground, "raycast", None))


def climbers(body: Any, rows: np.ndarray) -> np.ndarray:
    """``(len(rows),)`` bool: which bodies ``rows`` of the :class:`Body` store ``body`` climb.

    The one place that asks: a store without a ``climb`` column has no climbers.
    """
    climb = getattr(body, "climb", None)
    if climb is None:
        return np.zeros(len(rows), bool)
    return np.asarray(climb, bool)[rows]


def _climbable(ground: Any, mesh: np.ndarray) -> np.ndarray:
    """``mesh.shape`` bool: whether each hit mesh id (-1: none) is climbable; a ground that cannot say has none."""
    ask = getattr(ground, "climbable", None)
    out = np.zeros(mesh.shape, bool)
    if not callable(ask):
        return out
    for k in np.unique(mesh[mesh >= 0]):
        out[mesh == k] = bool(ask(int(k)))
    return out


def wall_hits(ground: Any, a: np.ndarray, b: np.ndarray, over: np.ndarray, climb: np.ndarray,
              max_slope_deg: float) -> np.ndarray:
    """Whether the straight way ``a -> b`` (``(n, 3)`` world points, metres) runs into a wall of a walkable mesh.

    A wall: the nearest walkable face the ray from ``a`` toward ``b`` meets
    within their distance faces the ray, is steeper than ``max_slope_deg``
    (degrees from level), and the ground cast down from ``over`` ``(n,)``
    (m, the height the asking body's ground casts start from) just past the
    hit finds no surface at or above the hit (the solid rises above ``over``).
    Faces of climbable meshes do not count for rows where ``climb`` ``(n,)``
    is True. Returns ``(n,)`` bool; a zero-length way or a non-finite row is
    never blocked. ``ground`` must answer ``raycast`` (:func:`casts_rays`).
    """
    a = np.asarray(a, np.float64).reshape(-1, 3)
    b = np.asarray(b, np.float64).reshape(-1, 3)
    n = len(a)
    out = np.zeros(n, bool)
    if n == 0:
        return out
    d = b - a
    length = np.sqrt(np.einsum("ij,ij->i", d, d))
    ok = np.isfinite(length) & (length > 0.0) & np.isfinite(a).all(axis=1) & np.isfinite(over)
    near = getattr(ground, "near_steep", None)
    if callable(near) and ok.any():
        # A way that passes no steep face can only hit faces that are no wall: it is not cast.
        ok &= near(a, b, max_slope_deg)
    rows = np.flatnonzero(ok)
    if not rows.size:
        return out
    hits = ground.raycast(a[rows], d[rows], length[rows], walls=False)
    steep = hits.hit & (np.abs(hits.normal[:, 1]) < np.cos(np.radians(max_slope_deg)))
    steep &= ~(np.asarray(climb, bool)[rows] & _climbable(ground, hits.mesh))
    cand = np.flatnonzero(steep)
    if not cand.size:
        return out
    unit = d[rows[cand]] / length[rows[cand], None]
    q = hits.point[cand] + INSIDE_PUSH * unit
    top = hits.point[cand, 1]
    y, hit = ground.ground_at(q[:, 0], q[:, 2], below=over[rows[cand]])
    out[rows[cand]] = ~(hit & (y >= top - INSIDE_PUSH))
    return out
