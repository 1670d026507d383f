"""The leg clearance's measure of foreseen steps in one compiled pass: arc, pose and overlap per entry.

:meth:`ecs_loco.systems.stepping.clearance.LegClearance.clear` measures each
candidate step by three calls over every (entry, moment): the tip on its arc
(:func:`ecs_loco.core.arc.arc_point`), the stepping leg posed by the two-bone
solver and its joints placed (:meth:`~ecs_loco.systems.stepping.clearance.LegClearance.pose`),
then its worst overlap with the other legs
(:func:`ecs_loco.core.clearance.excess_overlap`). :func:`foreseen_excess`
does the three for one entry after another, moment by moment, with the same
operations in the same order as those twins (:func:`ecs_loco.core.compiled.arc._arc_point`,
:func:`ecs_loco.core.compiled.ik._solve_row`, whose target-free part,
:func:`~ecs_loco.core.compiled.ik._bend_frame`, is worked out once per row and moment for all its entries,
:func:`ecs_loco.core.compiled.chain._place_joints_into`,
:func:`ecs_loco.core.compiled.clearance._excess_overlap`), so its bits are
theirs; an entry that needs only whether it is clear stops at its first
moment found too close, and its later moments are never posed. The numpy
path in ``LegClearance.clear`` is the reference
(``tests/test_stepping_lift.py`` compares the two tick by tick).
"""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.chain import LENGTH_FLOOR, STRAIGHT
from ecs_loco.core.clearance import BOUND_SLACK
from ecs_loco.core.compiled._numba import batched, kernel, maximum, prange
from ecs_loco.core.compiled.chain import _place_inner
from ecs_loco.core.compiled.clearance import _moment_excess
from ecs_loco.core.compiled.ik import _bend_frame, _solve_in_frame

__all__ = ["foreseen_excess"]


@kernel
def _pose_at(frame, bend, r, s, lift_off, cand, h, up, progress, mid_row, inner_at, inner_count, by, inner_joint,
             inner_segment, inner_local, A, B, C, T, H, hw, pw, mid, tip, out):
    """Pose row ``r``'s stepping leg at moment ``s`` (progress ``progress`` along its arc) into ``out[0]``
    ``(J, 3)``, as ``arc_point``, the two-bone solve and ``place_joints`` do (``bend`` :func:`_bend_frames`)."""
    for k in range(3):
        A[0, k] = frame[0, r, s, k]
        B[0, k] = frame[1, r, s, k]
        C[0, k] = frame[2, r, s, k]
        H[0, k] = frame[3, r, s, k]
    if progress >= 1.0:
        for k in range(3):
            T[0, k] = cand[k]
    else:
        sc = progress if progress > 0.0 else 0.0
        sc = sc if sc < 1.0 else 1.0
        lift = ((4.0 * h) * sc) * (1.0 - sc)
        for k in range(3):
            T[0, k] = (lift_off[r, k] + (cand[k] - lift_off[r, k]) * sc) + up[k] * lift
    fr = bend[r, s]
    _solve_in_frame(A, B, C, T, H, hw, pw, False, True, (fr[0] != 0.0, fr[1], fr[2], fr[3], fr[4], fr[5], fr[6],
                                                         fr[7], fr[8], fr[9], fr[10]), mid, tip, 0)
    J = out.shape[1]
    for j in range(J):
        for c in range(3):
            out[0, j, c] = tip[0, c]
    for c in range(3):
        out[0, 0, c] = A[0, c]
    for c in range(3):
        out[0, mid_row[r], c] = mid[0, c]
    for e in range(inner_count[r]):
        q = by[inner_at[r] + e]
        a0, a1, a2 = mid[0, 0] - A[0, 0], mid[0, 1] - A[0, 1], mid[0, 2] - A[0, 2]
        b0, b1, b2 = tip[0, 0] - mid[0, 0], tip[0, 1] - mid[0, 1], tip[0, 2] - mid[0, 2]
        n0 = a1 * b2 - a2 * b1
        n1 = a2 * b0 - a0 * b2
        n2 = a0 * b1 - a1 * b0
        n_len = math.sqrt((n0 * n0 + n1 * n1) + n2 * n2)
        if n_len <= STRAIGHT:
            # A straight leg bends its inner joints about its rest pose's bend normal, as place_joints' fallback.
            n0, n1, n2 = frame[4, r, s, 0], frame[4, r, s, 1], frame[4, r, s, 2]
        else:
            d = n_len if n_len > LENGTH_FLOOR else LENGTH_FLOOR
            n0, n1, n2 = n0 / d, n1 / d, n2 / d
        _place_inner(out, 0, inner_joint[q], inner_segment[q], inner_local[q, 0], inner_local[q, 1],
                     inner_local[q, 2], A, mid, tip, n0, n1, n2)


@kernel
def _bend_frames(frame, row):
    """``(n, S, 11)``: :func:`~ecs_loco.core.compiled.ik._bend_frame` of each row named in ``row`` ``(m,)`` at
    each moment of ``frame`` ``(5, n, S, 3)`` (``collinear`` as 1.0 or 0.0; the rows not named unwritten).
    Every entry of a row is posed from the same rest pose at each moment, so its bend frame is the same."""
    n, S = frame.shape[1], frame.shape[2]
    out = np.empty((n, S, 11))
    used = np.zeros(n, np.bool_)
    for i in range(row.shape[0]):
        used[row[i]] = True
    for r in range(n):
        if not used[r]:
            continue
        for s in range(S):
            collinear, l1s, l1, reach, diff, e0, e1, e2, k0, k1, k2 = _bend_frame(frame[0, r], frame[1, r],
                                                                                  frame[2, r], s)
            f = out[r, s]
            f[0] = 1.0 if collinear else 0.0
            f[1], f[2], f[3], f[4], f[5], f[6], f[7], f[8], f[9], f[10] = l1s, l1, reach, diff, e0, e1, e2, k0, k1, k2
    return out


@batched(rows=0, weight=64)  # an entry posed and measured against the other legs at up to tens of moments
def _foreseen_excess(row, cand, h, up, lift_off, progress, frame, mid_row, inner_at, inner_count, by, inner_joint,
                     inner_segment, inner_local, ra, b, rb, allowed, exact, moments, slack, kept):
    m, S = row.shape[0], progress.shape[0]
    Ja = b.shape[3]
    out = np.empty(m)
    keep = kept.shape[0] > 0
    bend = _bend_frames(frame, row)
    for i in prange(m):
        A, B, C, T, H = np.empty((1, 3)), np.empty((1, 3)), np.empty((1, 3)), np.empty((1, 3)), np.empty((1, 3))
        mid, tip = np.empty((1, 3)), np.empty((1, 3))
        hw, pw = np.ones(1), np.ones(1)
        pose = np.empty((1, Ja, 3))
        r = row[i]
        # An entry not measured exactly stops at its first pair of bones found too close.
        stop = not exact[i]
        hit = False
        ra_max = -np.inf
        for x in range(Ja - 1):
            ra_max = maximum(ra_max, ra[r, x])
        worst = -np.inf
        for s in range(S):
            _pose_at(frame, bend, r, s, lift_off, cand[i], h[i], up[i], progress[s], mid_row, inner_at, inner_count, by,
                     inner_joint, inner_segment, inner_local, A, B, C, T, H, hw, pw, mid, tip, pose)
            ai = pose[0]
            if keep:
                for x in range(Ja):
                    for c in range(3):
                        kept[i, s, x, c] = ai[x, c]
            worst, hit = _moment_excess(ai, ra, ra_max, r, b, rb, allowed, moments[s], worst, slack, stop)
            if hit:
                break
        if hit:
            out[i] = np.inf
        else:
            out[i] = worst if worst > 0.0 else 0.0
    return out


def foreseen_excess(row: np.ndarray, cand: np.ndarray, h: np.ndarray, up: np.ndarray, lift_off: np.ndarray,
                    progress: np.ndarray, frame: np.ndarray, mid_row: np.ndarray, inner_at: np.ndarray,
                    inner_count: np.ndarray, by: np.ndarray, inner_joint: np.ndarray, inner_segment: np.ndarray,
                    inner_local: np.ndarray, ra: np.ndarray, b: np.ndarray, rb: np.ndarray, allowed: np.ndarray,
                    exact: np.ndarray, moments: np.ndarray, kept: np.ndarray | None = None) -> np.ndarray:
    """``(m,)`` m: ``excess_overlap`` of ``m`` entries' stepping legs posed on their arcs at ``S`` moments.

    Entry ``i`` is row ``row[i]`` ``(m,)`` int (of ``n`` stepping legs) stepping to ``cand[i]`` ``(m, 3)``
    with lift ``h[i]`` ``(m,)`` m along ``up[i]`` ``(m, 3)`` (``UP`` plus its lean), from ``lift_off``
    ``(n, 3)``, at progress ``progress`` ``(S,)`` along the arc; ``frame`` ``(5, n, S, 3)`` world frame:
    each row's rest root, mid, tip, knee hint and bend normal carried by its body at each moment
    (``LegClearance.frame``); ``mid_row`` ``(n,)`` each row's mid joint slot; its inner joints are
    ``by[inner_at[r]:inner_at[r] + inner_count[r]]`` into ``inner_joint``, ``inner_segment`` ``(E,)`` and
    ``inner_local`` ``(E, 3)``. ``ra``, ``b``, ``rb``, ``allowed``, ``exact`` and ``moments`` as in
    :func:`ecs_loco.core.clearance.excess_overlap` (``b`` ``(n, K, S_b, J, 3)``, the stepping legs' ``J``
    joint slots). ``kept`` ``(m, S, J, 3)`` world frame, when given: filled with each entry's posed leg at
    each moment it was measured at (an entry refused at its first moment too close, ``inf``, leaves the later
    ones unwritten), the bits of ``LegClearance.pose``.
    """
    if kept is None:
        kept = np.empty((0, progress.shape[0], b.shape[3], 3))
    return _foreseen_excess(row, cand, h, up, lift_off, progress, frame, mid_row, inner_at, inner_count, by,
                            inner_joint, inner_segment, inner_local, ra, b, rb, allowed, exact, moments, BOUND_SLACK,
                            kept)
