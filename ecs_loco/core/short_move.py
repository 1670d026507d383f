"""Movement's shortened move in two kernels: the hips after it, and the turn retry's reach test.

A move Movement shortens (:mod:`ecs_loco.systems.movement`) moves some chains by less than the
estimate; their hips are placed again (:func:`hips_moved`), and slowed single leaders that turn
are retried with their full turn, kept where every leg still reaches (:func:`turn_kept`). Each
reference is the numpy code Movement ran for it; the compiled twins
(:mod:`ecs_loco.core.compiled.short_move`) do it in one loop over the legs. The rotations stay
numpy's (the pose memo's). Batch contract: ``(B,)`` body values, ``(B, 3)`` world vectors,
``(B, 3, 3)`` rotations, ``(L,)`` limb values, ``(L, 3)`` world points; metres.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.core import jit
from ecs_loco.core.frames import transform_rows
from ecs_loco.core.reach import leaves_reach
from ecs_loco.core.vec import any_set

__all__ = ["hips_moved", "turn_kept"]


def _limb_shapes(name: str, L: int, *arrays: np.ndarray) -> None:
    for a in arrays:
        if a.shape[:1] != (L,):
            raise ValueError(f"{name}: every limb column must have {L} rows, got {a.shape}")


@jit.twinned
def hips_moved(R: np.ndarray, pos: np.ndarray, limb_body: np.ndarray, rest_root: np.ndarray, moved: np.ndarray,
               hips: np.ndarray, out: np.ndarray) -> np.ndarray:
    """``hips`` ``(L, 3)`` with the legs of the ``moved`` ``(B,)`` bodies placed again, into ``out`` ``(L, 3)``.

    A moved body's leg's hip is its ``rest_root`` ``(L, 3)`` (body frame) carried into the world by its
    body's rotation ``R`` ``(B, 3, 3)`` and position ``pos`` ``(B, 3)``
    (:func:`ecs_loco.core.frames.transform_rows`); ``limb_body`` ``(L,)`` each leg's body. Returns ``out``.

    Raises:
        ValueError: a limb column or ``out`` does not have ``L = len(limb_body)`` rows.
        IndexError: a leg's body is out of range.
    """
    _limb_shapes("hips_moved", len(limb_body), rest_root, hips, out)
    rows = np.flatnonzero(moved[limb_body])
    out[:] = hips
    if len(rows):
        out[rows] = transform_rows(R, pos, limb_body[rows], rest_root[rows])
    return out


@jit.twinned
def turn_kept(R: np.ndarray, pos: np.ndarray, limb_body: np.ndarray, rest_root: np.ndarray, retry: np.ndarray,
              hips0: np.ndarray, anchors: np.ndarray, reach: np.ndarray, min_reach: np.ndarray, fold_margin: float,
              stretch_limit: np.ndarray, hips1: np.ndarray, hips_out: np.ndarray, kept_out: np.ndarray) -> bool:
    """Which ``retry`` ``(B,)`` bodies keep their tried pose: every leg's hip stays in its band.

    The tried pose is rotation ``R`` ``(B, 3, 3)`` at ``pos`` ``(B, 3)``; a leg's hip moves from
    ``hips0`` ``(L, 3)`` to its ``rest_root`` in that pose, about its anchor ``anchors`` ``(L, 3)``. Its
    band (``LocomotionWorld.reach_band``) runs from ``min_reach`` plus ``fold_margin`` of its span to
    ``stretch_limit`` ``(B,)`` (of its body, at most 1) of its ``reach`` ``(L,)``; a leg leaves it as
    :func:`ecs_loco.core.reach.leaves_reach` says. Fills ``kept_out`` ``(B,)`` (retried and no leg out)
    and ``hips_out`` ``(L, 3)``: the tried pose's hips for the kept bodies' legs, ``hips1`` for the rest.
    Returns whether any body is kept.

    Raises:
        ValueError: a limb column or ``hips_out`` does not have ``L = len(limb_body)`` rows.
        IndexError: a leg's body is out of range.
    """
    B = len(retry)
    _limb_shapes("turn_kept", len(limb_body), rest_root, hips0, anchors, reach, min_reach, hips1, hips_out)
    rows = np.flatnonzero(retry[limb_body])
    h = transform_rows(R, pos, limb_body[rows], rest_root[rows])
    span = reach - min_reach
    r_min, r_max = min_reach + fold_margin * span, np.minimum(stretch_limit[limb_body], 1.0) * reach
    bad = leaves_reach(hips0[rows], h, anchors[rows], r_max[rows], r_min[rows])
    fail = np.zeros(B, bool)
    fail[limb_body[rows[bad]]] = True
    kept = retry & ~fail
    kept_out[:] = kept
    hips_out[:] = hips1
    sel = kept[limb_body[rows]]
    hips_out[rows[sel]] = h[sel]
    return bool(any_set(kept))
