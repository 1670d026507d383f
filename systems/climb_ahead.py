"""What lies ahead of a climber off the climb path: a climbable face to go up, or a climbable edge to go down.

A climber (``Body.climb``) takes the climb path (:mod:`ecs_loco.systems.climbing`)
when :func:`way_ahead` says so, and leaves it only once it no longer does:

- :func:`wall_ahead`: a climbable face steeper than ``steep_deg`` lies within
  ``probe_ahead`` ride heights ahead (a ray along the way);
- :func:`edge_ahead`: the body stands on a level climbable face that ends
  ahead in a drop it cannot step down, over a climbable face. Ray casts a
  body: down from the body, which must find a climbable face within
  ``level_deg`` of level (a climber on a surface not climbable, or on a slope,
  is left alone); then, along the way ahead and along it turned
  ``edge_turn_deg`` to either side (an edge met at a slant lies nearer across
  it than along the way, and a climber that walks as a non-climber is held off
  the edge before the way's own probe would pass it), down from
  ``edge_ahead`` ride heights out, which must find nothing within
  ``edge_drop`` ride heights below the face it stands on, and from under the
  edge's lip back toward the body, which must find a climbable face steeper
  than ``steep_deg`` (the face it goes down). On the climb path its target
  casts then wrap round the edge as they do over the top of a wall.

Ahead is along the body's velocity, or its forward when it stands. On a ground
that answers no ray casts (a heightfield) nothing lies ahead.
Numbers: ``w.tuning.climb`` (:class:`ecs_loco.systems.tuning.ClimbTuning`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body, Motion, Transform
from ecs_loco.systems.walls import casts_rays

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["edge_ahead", "wall_ahead", "way_ahead"]

_DOWN = np.array([0.0, -1.0, 0.0])


def _way(w: LocomotionWorld, rows: np.ndarray) -> np.ndarray:
    """``(n, 3)`` the way ahead of bodies ``rows`` (any length): their velocity, or their forward when they stand."""
    T, M = w.body[Transform], w.body[Motion]
    v = M.velocity[rows]
    return np.where((np.linalg.norm(v, axis=1) > 1e-3)[:, None], v, T.rotation[rows][:, :, 2])


def wall_ahead(w: LocomotionWorld, rows: np.ndarray, climb_ids: np.ndarray) -> np.ndarray:
    """``(n,)`` bool: a climbable face steeper than ``steep_deg`` lies ahead of bodies ``rows`` (``probe_ahead``).

    ``climb_ids`` ``(meshes,)`` bool says which mesh ids are climbable.
    """
    P = w.tuning.climb
    if not casts_rays(w.terrain):
        return np.zeros(len(rows), bool)
    d = _way(w, rows)
    d = d / np.maximum(np.linalg.norm(d, axis=1), 1e-12)[:, None]
    hits = w.terrain.raycast(w.body[Transform].position[rows], d, P.probe_ahead * w.body[Body].ride_height[rows])
    steep = hits.normal[:, 1] < np.cos(np.radians(P.steep_deg))
    return hits.hit & climb_ids[hits.mesh] & steep


def edge_ahead(w: LocomotionWorld, rows: np.ndarray, climb_ids: np.ndarray) -> np.ndarray:
    """``(n,)`` bool: bodies ``rows`` stand on a level climbable face whose climbable edge ahead drops away.

    The way ahead is taken level (a body whose way is vertical has no edge
    ahead). ``climb_ids`` ``(meshes,)`` bool says which mesh ids are climbable.
    """
    P = w.tuning.climb
    rows = np.asarray(rows, np.int64)
    out = np.zeros(rows.size, bool)
    if rows.size == 0 or not casts_rays(w.terrain):
        return out
    rh = w.body[Body].ride_height[rows]
    pos = w.body[Transform].position[rows]
    d = _way(w, rows) * np.array([1.0, 0.0, 1.0])
    n = np.linalg.norm(d, axis=1)
    ok = n > 1e-6
    d = np.where(ok[:, None], d / np.maximum(n, 1e-12)[:, None], 0.0)
    down = np.broadcast_to(_DOWN, pos.shape)
    under = w.terrain.raycast(pos, down, P.cast_depth * rh)
    ok &= under.hit & climb_ids[under.mesh] & (under.normal[:, 1] >= np.cos(np.radians(P.level_deg)))
    if not ok.any():
        return out
    reach = P.edge_ahead * rh
    drop_depth = pos[:, 1] - under.point[:, 1] + P.edge_drop * rh
    turn = np.radians(P.edge_turn_deg)
    for angle in (0.0, turn, -turn):
        look = ok & ~out
        if not look.any():
            break
        way = _turn_level(d, angle)
        ahead = pos + way * reach[:, None]
        drop = w.terrain.raycast(ahead, down, np.where(look, drop_depth, 0.0))
        look &= ~drop.hit
        if not look.any():
            continue
        lip = ahead.copy()
        lip[:, 1] = under.point[:, 1] - 0.5 * rh
        face = w.terrain.raycast(lip, -np.where(look[:, None], way, _DOWN), np.where(look, reach, 0.0))
        steep = face.normal[:, 1] < np.cos(np.radians(P.steep_deg))
        out |= look & face.hit & climb_ids[face.mesh] & steep
    return out


def _turn_level(d: np.ndarray, angle: float) -> np.ndarray:
    """``(n, 3)`` level directions ``d`` ``(n, 3)`` turned ``angle`` rad about +Y (positive from +Z toward +X)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * d[:, 0] + s * d[:, 2], np.zeros(len(d)), c * d[:, 2] - s * d[:, 0]], axis=1)


def way_ahead(w: LocomotionWorld, rows: np.ndarray, climb_ids: np.ndarray) -> np.ndarray:
    """``(n,)`` bool: a climbable face to go up (:func:`wall_ahead`) or an edge to go down (:func:`edge_ahead`)."""
    rows = np.asarray(rows, np.int64)
    return wall_ahead(w, rows, climb_ids) | edge_ahead(w, rows, climb_ids)
