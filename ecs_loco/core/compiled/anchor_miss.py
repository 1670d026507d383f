"""Compiled twin of :func:`ecs_loco.core.anchor.settle_missed` on a bare heightfield (same operations, same bits).

The tick where some target found no foothold, in one loop over the limbs: each
missing target tries its points in toward the hip (``nearer_footholds``, the
points' fractions from numpy's ``linspace``), the targets are written and
scored as :func:`ecs_loco.core.compiled.anchor.score_rows` scores them, and each
target that missed its cast is scored afresh where it stands (``score_footholds``:
its normal and height read again there, its edge term from
:func:`ecs_loco.core.compiled.anchor.ring_edge`). The cast's per-row rule is
:func:`ecs_loco.core.compiled.anchor.place_into`'s.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.core import jit
from ecs_loco.core.anchor import check_settle_args
from ecs_loco.core.compiled._numba import kernel
from ecs_loco.core.compiled.anchor import bare_field, field_args, ring_edge, score_knobs, score_rows
from ecs_loco.core.compiled.foothold import score_of
from ecs_loco.core.compiled.terrain import height_normal_at
from ecs_loco.core.footing import min_normal_y

# One entry per sample count: the fractions of the way out (from the hip) each missing target tries.
_STEPS: dict[int, np.ndarray] = {}


def _steps(samples: int) -> np.ndarray:
    """``(samples,)`` numpy's ``linspace(1, 0, samples + 1)[1:]``, as ``nearer_footholds`` takes it (remembered)."""
    t = _STEPS.get(samples)
    if t is None:
        t = _STEPS[samples] = np.linspace(1.0, 0.0, samples + 1)[1:]
        t.setflags(write=False)
    return t


def settle_missed_applies(terrain, hips, reach, new, hit, normal_y, targets, grounded, edge, score, start, every,
                          samples, max_slope_deg, terms) -> bool:
    """A ground that is a bare heightfield, whole-number ``start``, ``every`` and ``samples``, and fewer targets
    than :data:`ecs_loco.core.jit.PARALLEL_ROWS` (as ``place_targets_applies``)."""
    return (len(targets) < jit.PARALLEL_ROWS and type(start) is int and type(every) is int and type(samples) is int
            and samples >= 1 and bare_field(terrain) is not None)


def settle_missed(terrain, hips, reach, new, hit, normal_y, targets, grounded, edge, score, start, every, samples,
                  max_slope_deg, terms):
    """``anchor.settle_missed`` on a bare heightfield in one compiled loop."""
    ok = settle_into(*field_args(terrain), hips, reach, new, hit, normal_y, _steps(samples),
                     min_normal_y(max_slope_deg), min_normal_y(terms.max_slope_deg), targets, grounded, start, every,
                     *score_knobs(terms), edge, score)
    if not ok:
        check_settle_args(hips, reach, new, hit, normal_y, targets, grounded, edge, score, start, every, samples)
        raise AssertionError("settle_missed: the compiled loop refused arguments the reference accepts")
    return new, hit, targets, grounded, edge, score


@kernel
def _cast(table, nx, nz, x0, z0, x1, z1, cell, bx0, bx1, bz0, bz1, x, z, min_ny):
    """``(h, ok, ny)`` of one point: footing.foothold_with_normal on the bare field (place_into's cast)."""
    h, _, ny, _ = height_normal_at(table, nx, nz, x0, z0, x1, z1, cell, x, z)
    inside = x >= bx0 and x <= bx1 and z >= bz0 and z <= bz1
    on_field = abs(h - h) < 1e-9
    return h, inside and not (on_field and ny < min_ny), (ny if on_field else 1.0)


@kernel
def settle_into(table, nx, nz, x0, z0, x1, z1, cell, bx0, bx1, bz0, bz1, hips, reach, new, hit, normal_y, steps,
                min_ny, score_ny, targets, grounded, start, every, radii, ring_x, ring_z, high, span, min_ny_terms,
                normal_span, reach_good_span, close, close_span, edge, score):
    """The missing targets moved in, every target written and scored, the moved ones scored afresh; False (nothing
    written) for an array of the wrong length, ``every`` < 1 or ``start`` < 0. ``score_ny``: the up component
    of the normal of the steepest foothold the fresh score's query accepts."""
    L = targets.shape[0]
    for n in (hips.shape[0], reach.shape[0], new.shape[0], hit.shape[0], normal_y.shape[0], grounded.shape[0],
              edge.shape[0], score.shape[0]):
        if n != L:
            return False
    if every < 1 or start < 0 or targets.shape[1] != 3 or hips.shape[1] != 3 or new.shape[1] != 3:
        return False
    missed = np.zeros(L, np.bool_)
    for i in range(L):
        if hit[i]:
            continue
        missed[i] = True
        # anchor.nearer_footholds: the first foothold on the way in, within reach of the hip's height
        hx, hy, hz = hips[i, 0], hips[i, 1], hips[i, 2]
        x, z = new[i, 0], new[i, 2]
        for k in range(steps.shape[0]):
            t = steps[k]
            cx = hx + (x - hx) * t
            cz = hz + (z - hz) * t
            h, ok, _ = _cast(table, nx, nz, x0, z0, x1, z1, cell, bx0, bx1, bz0, bz1, cx, cz, min_ny)
            if ok and abs(hy - h) < reach[i]:
                new[i, 0], new[i, 1], new[i, 2] = cx, h, cz
                hit[i] = True
                break
    for i in range(L):
        grounded[i] = hit[i]
        if hit[i]:
            targets[i, 0], targets[i, 1], targets[i, 2] = new[i, 0], new[i, 1], new[i, 2]
    score_rows(table, nx, nz, x0, z0, x1, z1, cell, bx0, bx1, bz0, bz1, targets, hips, reach, normal_y, grounded,
               start, every, radii, ring_x, ring_z, high, span, min_ny_terms, normal_span, reach_good_span, close,
               close_span, edge, score)
    for i in range(L):
        if not missed[i]:
            continue
        if not grounded[i]:
            score[i] = 0.0
            continue
        # foothold_score.score_footholds where the target stands: its height and normal read again
        x, z = targets[i, 0], targets[i, 2]
        y, ok, ny = _cast(table, nx, nz, x0, z0, x1, z1, cell, bx0, bx1, bz0, bz1, x, z, score_ny)
        if not ok:
            score[i] = 0.0
            continue
        e = ring_edge(table, nx, nz, x0, z0, x1, z1, cell, bx0, bx1, bz0, bz1, x, y, z, reach[i], radii, ring_x,
                      ring_z, high, span)
        score[i] = score_of(ny, x - hips[i, 0], y - hips[i, 1], z - hips[i, 2], reach[i], e, min_ny_terms,
                            normal_span, reach_good_span, close, close_span)
    return True
