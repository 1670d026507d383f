"""How good a place is for a foot: a score in [0, 1] (1 = ideal), numpy only.

A candidate foothold ``(x, z)`` for a leg whose hip is at ``hip`` scores the
product of three terms, each in [0, 1]:

- **slope**: 1 on ground up to :data:`SLOPE_GOOD_DEG` steep, falling linearly
  in the normal's up component to 0 at ``footing.MAX_FOOTHOLD_SLOPE_DEG``
  (walkable box tops and rock caps count as level);
- **edge**: the walkable ground on a ring of :data:`EDGE_SAMPLES` points
  :data:`EDGE_RADIUS` of the leg's reach around the point is compared with
  the point's own height; the largest difference (a riser, the lip of a drop
  or a hole, a rock's rim) scores 1 below :data:`EDGE_JUMP_LOW` of the reach
  and 0 from :data:`EDGE_JUMP_HIGH`; a ring point off the terrain counts as a
  bottomless hole. The term is multiplied by the same ramp applied to how far
  the point lies below the mean ground of a wider ring (:data:`HOLE_RADIUS`),
  which tells the bottom of a hole narrower than a foot's step;
- **reach**: 1 while the point is within :data:`REACH_GOOD` of the leg's reach
  from the hip, falling linearly to 0 at the full reach; and falling to 0 as
  the point comes nearer the hip than :data:`REACH_CLOSE` of the reach (from
  :data:`REACH_CLOSE_GOOD`): a foot pulled in under the hip folds its leg.

A point with no foothold at all (off the terrain, a face too steep to stand
on) scores 0. Batch contract: ``x``, ``z``, ``reach`` ``(...)``, ``hips``
``(..., 3)``; results ``(...)``. The terrain is queried once for the points
(with normals) and once for their rings (heights only).
"""

from __future__ import annotations

import numpy as np

from ecs_loco.core import jit
from ecs_loco.core.footing import _MIN_NORMAL_Y, foothold_with_normal
from ecs_loco.core.vec import clamp, norm

#: Ground up to this steep (degrees) is as good as level.
SLOPE_GOOD_DEG = 20.0
#: Points on the ring that looks for edges and holes around a candidate.
EDGE_SAMPLES = 6
#: Radius of that ring, as a fraction of the leg's reach.
EDGE_RADIUS = 0.12
#: Radius of the ring that tells a hole (the point well below the ground around it), fraction of reach.
HOLE_RADIUS = 0.25
#: A height difference on the ring below this fraction of the reach is no edge.
EDGE_JUMP_LOW = 0.08
#: A height difference from this fraction of the reach is a full edge (score 0).
EDGE_JUMP_HIGH = 0.35
#: Footholds within this fraction of the leg's reach from the hip are easy to reach.
REACH_GOOD = 0.75
#: Footholds nearer the hip than this fraction of the reach fold the leg (score 0)...
REACH_CLOSE = 0.3
#: ...and from this fraction they are fine again.
REACH_CLOSE_GOOD = 0.45

_GOOD_NORMAL_Y = float(np.cos(np.radians(SLOPE_GOOD_DEG)))
_RING = 2.0 * np.pi * np.arange(EDGE_SAMPLES) / EDGE_SAMPLES
_RING_X, _RING_Z = np.cos(_RING), np.sin(_RING)
_RADII = np.array([EDGE_RADIUS, HOLE_RADIUS])


def slope_term(normal_y) -> np.ndarray:
    """Slope term ``(...)`` from the ground normal's up component ``normal_y`` ``(...)``."""
    t = (np.asarray(normal_y, np.float64) - _MIN_NORMAL_Y) / (_GOOD_NORMAL_Y - _MIN_NORMAL_Y)
    return clamp(t, 0.0, 1.0)


def reach_term(points, hips, reach) -> np.ndarray:
    """Reach term ``(...)`` of footholds ``points`` ``(..., 3)`` for hips ``(..., 3)`` of legs reaching ``reach``."""
    d = np.asarray(points, np.float64) - hips
    r = norm(d) / np.asarray(reach, np.float64)
    far = clamp((1.0 - r) / (1.0 - REACH_GOOD), 0.0, 1.0)
    return far * clamp((r - REACH_CLOSE) / (REACH_CLOSE_GOOD - REACH_CLOSE), 0.0, 1.0)


def edge_term(terrain, x, z, y, reach) -> np.ndarray:
    """Edge-and-hole term ``(...)`` of points ``(x, y, z)`` (``y`` their ground height) for legs of ``reach``."""
    args = [np.asarray(v, np.float64) for v in (x, z, y, reach)]
    shape = np.broadcast_shapes(*(a.shape for a in args))
    # (broadcast_to, not broadcast_arrays: those views warn when handed to compiled code)
    x, z, y, reach = (a if a.shape == shape else np.broadcast_to(a, shape) for a in args)
    return _edge_on_rings(terrain, x, z, y, reach)


@jit.twinned
def _edge_on_rings(terrain, x, z, y, reach) -> np.ndarray:
    """:func:`edge_term` of float64 arrays of one shape."""
    r = np.stack([EDGE_RADIUS * reach, HOLE_RADIUS * reach], -1)[..., None]
    g, hit = terrain.ground_at(x[..., None, None] + r * _RING_X, z[..., None, None] + r * _RING_Z)
    # A ring point off the terrain is a bottomless hole beside the foot.
    rim = np.where(hit[..., 0, :], np.abs(g[..., 0, :] - y[..., None]), np.inf).max(axis=-1) / reach
    pit = (np.where(hit[..., 1, :], g[..., 1, :], np.inf).mean(axis=-1) - y) / reach
    span = EDGE_JUMP_HIGH - EDGE_JUMP_LOW
    return clamp((EDGE_JUMP_HIGH - rim) / span, 0.0, 1.0) * clamp((EDGE_JUMP_HIGH - pit) / span, 0.0, 1.0)


@jit.twinned
def foothold_product(normal_y, points, hips, reach, edge) -> np.ndarray:
    """``slope_term(normal_y) * reach_term(points, hips, reach) * edge``, all ``(n,)`` (points and hips ``(n, 3)``)."""
    return slope_term(normal_y) * reach_term(points, hips, reach) * edge


def score_footholds(terrain, x, z, hips, reach) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(score, height, ok)`` of candidate footholds at ``(x, z)`` for legs with hips ``hips`` and ``reach``.

    ``height`` and ``ok`` are :func:`footing.foothold`'s; ``score`` is the
    product of the slope, edge and reach terms, 0 where ``ok`` is False.
    """
    x, z = np.broadcast_arrays(np.asarray(x, np.float64), np.asarray(z, np.float64))
    y, ok, ny = foothold_with_normal(terrain, x, z)
    p = np.stack([x, y, z], axis=-1)
    score = slope_term(ny) * reach_term(p, hips, reach) * edge_term(terrain, x, z, y, reach)
    return np.where(ok, score, 0.0), y, ok
