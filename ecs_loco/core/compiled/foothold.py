"""Compiled twins of :mod:`ecs_loco.core.foothold_score`'s terms (same operations and order, same bits)."""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.foothold_score import DEFAULT_TERMS, ScoreTerms
from ecs_loco.core.compiled._numba import kernel


def edge_on_rings(terrain, x, z, y, reach, terms: ScoreTerms):
    """``foothold_score._edge_on_rings`` of ``(n,)`` points: the rings compiled, the ground from the terrain."""
    rx, rz = rings(np.ascontiguousarray(x), np.ascontiguousarray(z), reach, terms.radii, terms.ring_x,
                   terms.ring_z)
    g, hit = terrain.ground_at(rx, rz, below=(y + reach)[:, None, None])
    return edge_from_rings(g, hit, y, reach, terms.jump_high, terms.jump_high - terms.jump_low)


def edge_on_rings_applies(terrain, x, z, y, reach, terms: ScoreTerms) -> bool:
    return x.ndim == 1


def foothold_product(normal_y, points, hips, reach, edge, *, terms: ScoreTerms = DEFAULT_TERMS):
    """``foothold_score.foothold_product`` row by row."""
    lo = terms.min_normal_y
    return score(
        np.asarray(normal_y, np.float64), np.asarray(points, np.float64), np.asarray(hips, np.float64),
        np.asarray(reach, np.float64), np.asarray(edge, np.float64), lo, terms.good_normal_y - lo,
        1.0 - terms.reach_good, terms.reach_close, terms.reach_close_good - terms.reach_close,
    )


@kernel
def _clamp01(t):
    t = t if t > 0.0 else 0.0
    return t if t < 1.0 else 1.0


@kernel
def rings(x, z, reach, radii, ring_x, ring_z):
    """``(n, R, S)`` ring points ``x + (radius·reach)·ring``, radii ``(R,)`` as fractions of ``reach``."""
    n, R, S = x.shape[0], radii.shape[0], ring_x.shape[0]
    px = np.empty((n, R, S))
    pz = np.empty((n, R, S))
    for i in range(n):
        for q in range(R):
            r = radii[q] * reach[i]
            for k in range(S):
                px[i, q, k] = x[i] + r * ring_x[k]
                pz[i, q, k] = z[i] + r * ring_z[k]
    return px, pz


@kernel
def edge_from_rings(g, hit, y, reach, high, span):
    """``edge_term`` from the ground ``g`` and ``hit`` ``(n, 2, S)`` on the edge ring (0) and the hole ring (1)."""
    n, S = g.shape[0], g.shape[2]
    out = np.empty(n)
    for i in range(n):
        rim = -np.inf
        total = 0.0
        for k in range(S):
            v = abs(g[i, 0, k] - y[i]) if hit[i, 0, k] else np.inf
            rim = v if v > rim else rim
            h = g[i, 1, k] if hit[i, 1, k] else np.inf
            total = total + h if k else h
        out[i] = edge_of(rim, total, S, y[i], reach[i], high, span)
    return out


@kernel
def edge_of(rim, total, S, y, reach, high, span):
    """The edge term of one point at ground height ``y`` from its edge ring's largest height difference ``rim``
    (inf for a point off the terrain) and the sum ``total`` of its hole ring's ``S`` heights (m)."""
    rim = rim / reach
    pit = (total / S - y) / reach
    return _clamp01((high - rim) / span) * _clamp01((high - pit) / span)


@kernel
def score(normal_y, points, hips, reach, edge, min_normal_y, normal_span, reach_good_span, close, close_span):
    """``slope_term(normal_y) * reach_term(points, hips, reach) * edge`` row by row."""
    n = normal_y.shape[0]
    out = np.empty(n)
    for i in range(n):
        out[i] = score_of(normal_y[i], points[i, 0] - hips[i, 0], points[i, 1] - hips[i, 1],
                          points[i, 2] - hips[i, 2], reach[i], edge[i], min_normal_y, normal_span, reach_good_span,
                          close, close_span)
    return out


@kernel
def score_of(normal_y, d0, d1, d2, reach, edge, min_normal_y, normal_span, reach_good_span, close, close_span):
    """``slope_term * reach_term * edge`` of one foothold ``d`` from its hip (m) for a leg of ``reach``."""
    slope = _clamp01((normal_y - min_normal_y) / normal_span)
    r = math.sqrt((d0 * d0 + d1 * d1) + d2 * d2) / reach
    far = _clamp01((1.0 - r) / reach_good_span)
    return (slope * (far * _clamp01((r - close) / close_span))) * edge
