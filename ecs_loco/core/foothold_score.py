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

import functools
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import numpy.typing as npt

from ecs_loco.core import jit
from ecs_loco.core.footing import MAX_FOOTHOLD_SLOPE_DEG, foothold_with_normal, min_normal_y
from ecs_loco.core.vec import clamp, norm

if TYPE_CHECKING:
    from ecs_loco.core.ground import Ground

#: The default terms (each a ``FootholdScoreTuning`` field in ``ecs_loco.systems.tuning``).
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


class ScoreTerms(NamedTuple):
    """The score's parameters in the form the kernels use (:func:`score_terms` makes them).

    ``max_slope_deg``: the steepest foothold (:mod:`ecs_loco.core.footing`);
    ``min_normal_y``/``good_normal_y``: normal up components of the steepest
    foothold and of the steepest ground as good as level; ``ring_x``/``ring_z``
    ``(k,)`` the unit ring; ``radii`` ``(2,)`` the edge and hole rings' radii
    (fractions of reach); ``jump_low``/``jump_high``, ``reach_good``,
    ``reach_close``/``reach_close_good`` as the module constants.
    """

    max_slope_deg: float
    min_normal_y: float
    good_normal_y: float
    ring_x: np.ndarray
    ring_z: np.ndarray
    radii: np.ndarray
    jump_low: float
    jump_high: float
    reach_good: float
    reach_close: float
    reach_close_good: float


@functools.lru_cache(maxsize=8)
def score_terms(slope_good_deg: float = SLOPE_GOOD_DEG, edge_samples: int = EDGE_SAMPLES,
                edge_radius: float = EDGE_RADIUS, hole_radius: float = HOLE_RADIUS,
                edge_jump_low: float = EDGE_JUMP_LOW, edge_jump_high: float = EDGE_JUMP_HIGH,
                reach_good: float = REACH_GOOD, reach_close: float = REACH_CLOSE,
                reach_close_good: float = REACH_CLOSE_GOOD,
                max_slope_deg: float = MAX_FOOTHOLD_SLOPE_DEG) -> ScoreTerms:
    """The :class:`ScoreTerms` of these values (remembered: the systems ask every tick)."""
    ring = 2.0 * np.pi * np.arange(edge_samples) / edge_samples
    ring_x, ring_z, radii = np.cos(ring), np.sin(ring), np.array([edge_radius, hole_radius])
    for a in (ring_x, ring_z, radii):
        a.setflags(write=False)
    good = float(np.cos(np.radians(slope_good_deg)))
    return ScoreTerms(max_slope_deg, min_normal_y(max_slope_deg), good, ring_x, ring_z, radii, edge_jump_low,
                      edge_jump_high, reach_good, reach_close, reach_close_good)


#: The terms of the module constants (the kernels' default).
DEFAULT_TERMS = score_terms()


def slope_term(normal_y: npt.ArrayLike, *, terms: ScoreTerms = DEFAULT_TERMS) -> np.ndarray:
    """Slope term ``(...)`` from the ground normal's up component ``normal_y`` ``(...)``."""
    lo = terms.min_normal_y
    t = (np.asarray(normal_y, np.float64) - lo) / (terms.good_normal_y - lo)
    return clamp(t, 0.0, 1.0)


def reach_term(points: npt.ArrayLike, hips: npt.ArrayLike, reach: npt.ArrayLike, *, terms: ScoreTerms = DEFAULT_TERMS) -> np.ndarray:
    """Reach term ``(...)`` of footholds ``points`` ``(..., 3)`` for hips ``(..., 3)`` of legs reaching ``reach``."""
    d = np.asarray(points, np.float64) - hips
    r = norm(d) / np.asarray(reach, np.float64)
    far = clamp((1.0 - r) / (1.0 - terms.reach_good), 0.0, 1.0)
    return far * clamp((r - terms.reach_close) / (terms.reach_close_good - terms.reach_close), 0.0, 1.0)


def edge_term(terrain: Ground, x: npt.ArrayLike, z: npt.ArrayLike, y: npt.ArrayLike, reach: npt.ArrayLike, *, terms: ScoreTerms = DEFAULT_TERMS) -> np.ndarray:
    """Edge-and-hole term ``(...)`` of points ``(x, y, z)`` (``y`` their ground height) for legs of ``reach``."""
    args = [np.asarray(v, np.float64) for v in (x, z, y, reach)]
    shape = np.broadcast_shapes(*(a.shape for a in args))
    # (broadcast_to, not broadcast_arrays: those views warn when handed to compiled code)
    x, z, y, reach = (a if a.shape == shape else np.broadcast_to(a, shape) for a in args)
    return _edge_on_rings(terrain, x, z, y, reach, terms)


@jit.twinned
def _edge_on_rings(terrain, x, z, y, reach, terms: ScoreTerms) -> np.ndarray:
    """:func:`edge_term` of float64 arrays of one shape."""
    high, span = terms.jump_high, terms.jump_high - terms.jump_low
    r = np.stack([terms.radii[0] * reach, terms.radii[1] * reach], -1)[..., None]
    g, hit = terrain.ground_at(x[..., None, None] + r * terms.ring_x, z[..., None, None] + r * terms.ring_z,
                               below=(y + reach)[..., None, None])
    # A ring point off the terrain is a bottomless hole beside the foot.
    rim = np.where(hit[..., 0, :], np.abs(g[..., 0, :] - y[..., None]), np.inf).max(axis=-1) / reach
    pit = (np.where(hit[..., 1, :], g[..., 1, :], np.inf).mean(axis=-1) - y) / reach
    return clamp((high - rim) / span, 0.0, 1.0) * clamp((high - pit) / span, 0.0, 1.0)


@jit.twinned
def foothold_product(normal_y: np.ndarray, points: np.ndarray, hips: np.ndarray, reach: np.ndarray, edge: np.ndarray,
                     *, terms: ScoreTerms = DEFAULT_TERMS) -> np.ndarray:
    """``slope_term(normal_y) * reach_term(points, hips, reach) * edge``, all ``(n,)`` (points and hips ``(n, 3)``)."""
    return slope_term(normal_y, terms=terms) * reach_term(points, hips, reach, terms=terms) * edge


def score_footholds(terrain: Ground, x: npt.ArrayLike, z: npt.ArrayLike, hips: npt.ArrayLike, reach: npt.ArrayLike, *,
                    terms: ScoreTerms = DEFAULT_TERMS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(score, height, ok)`` of candidate footholds at ``(x, z)`` for legs with hips ``hips`` and ``reach``.

    ``height`` and ``ok`` are :func:`footing.foothold`'s; ``score`` is the
    product of the slope, edge and reach terms, 0 where ``ok`` is False.
    """
    x, z = np.broadcast_arrays(np.asarray(x, np.float64), np.asarray(z, np.float64))
    hips = np.asarray(hips, np.float64)
    y, ok, ny = foothold_with_normal(terrain, x, z, max_slope_deg=terms.max_slope_deg, below=hips[..., 1] + reach)
    p = np.stack([x, y, z], axis=-1)
    score = slope_term(ny, terms=terms) * reach_term(p, hips, reach, terms=terms) * edge_term(terrain, x, z, y, reach,
                                                                                            terms=terms)
    return np.where(ok, score, 0.0), y, ok
