"""Compiled twin of :func:`ecs_loco.core.ik_pass.two_bone_pass`: the same kernels' loops in three calls."""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.compiled._numba import dot3 as _dot
from ecs_loco.core.compiled._numba import batched, checked_row, kernel, prange
from ecs_loco.core.compiled._numba import maximum as _max
from ecs_loco.core.compiled._numba import minimum as _min
from ecs_loco.core.compiled.ik import solve_two_bone_into
from ecs_loco.core.compiled.vec import rows3
from ecs_loco.core.limits import _TINY


def two_bone_pass_applies(rotation, position, limb_body, rest_mid, rest_tip, rest_hint, root, goal, reach,
                          min_reach, band_min, band_max, cone_dot_min) -> bool:
    """float64 ``(L, 3)`` rows, ``(L,)`` bands, ``(B, 3, 3)``/``(B, 3)`` bodies and an int index."""
    L = len(limb_body)
    return (
        rows3(rest_mid, rest_tip, rest_hint) and rows3(root, goal) and len(root) == L and len(rest_mid) == L
        and type(rotation) is np.ndarray and rotation.dtype == np.float64 and rotation.ndim == 3
        and rotation.shape[1:] == (3, 3)
        and type(position) is np.ndarray and position.dtype == np.float64 and position.shape == (len(rotation), 3)
        and type(limb_body) is np.ndarray and limb_body.dtype.kind == "i" and limb_body.ndim == 1
        and type(reach) is np.ndarray and reach.dtype == np.float64 and reach.shape == (L,)
        and all(type(v) is np.ndarray and v.dtype == np.float64 and v.shape == (L,)
                for v in (min_reach, band_min, band_max, cone_dot_min))
    )


def two_bone_pass(rotation, position, limb_body, rest_mid, rest_tip, rest_hint, root, goal, reach, min_reach,
                  band_min, band_max, cone_dot_min):
    """``ik_pass.two_bone_pass``: three compiled calls, the solve between them.

    The solve is the two-bone kernel's own compiled loop called as its twin calls it (the same
    specialisation), so this pass compiles only its two small loops on a cold start.
    """
    # A writable root, as the other callers pass theirs: one specialisation of the solve fewer to compile.
    root = root if root.flags.writeable else root.copy()
    # The outputs are made here and filled by the loops: an array a compiled call returns costs more to hand
    # back than one it is given, and a tick of a few creatures pays that per array.
    L = len(limb_body)
    rows = np.empty((6, L, 3))
    mid0, tip0, hint, aim, mid, tip = rows
    d = np.empty(L)
    carry_and_aim(rotation, position, limb_body, rest_mid, rest_tip, rest_hint, root, goal, band_min, band_max,
                  mid0, tip0, hint, aim, d)
    ones = np.ones(L)
    solve_two_bone_into(root, mid0, tip0, aim, hint, ones, ones, False, True, mid, tip)
    flags = np.empty((2, L), dtype=np.bool_)
    reachable, out_of_cone = flags
    pin_and_test(root, goal, mid0, mid, tip, d, reach, min_reach, cone_dot_min, reachable, out_of_cone)
    return mid0, hint, mid, tip, reachable, out_of_cone


@batched(rows=2)
def carry_and_aim(rotation, position, limb_body, rest_mid, rest_tip, rest_hint, root, goal, band_min, band_max,
                  mid0, tip0, hint, aim, d):
    """Into ``mid0``, ``tip0``, ``hint``, ``aim`` ``(L, 3)`` and ``d`` ``(L,)``: the rest mid joint, tip and hint
    carried into the world, the aim (the goal, moved into its hinge band along its ray from the root where it
    lies outside) and each goal's distance from its root."""
    L = limb_body.shape[0]
    nb = position.shape[0]
    for i in range(L):
        if checked_row(limb_body[i], nb, False) < 0:
            raise IndexError("index out of range for the bodies")
    for i in prange(L):
        b = limb_body[i]
        for k in range(3):
            # Summed as transform_rows sums them: ((p + c0 v0) + c1 v1) + c2 v2.
            mid0[i, k] = ((position[b, k] + rotation[b, k, 0] * rest_mid[i, 0]) + rotation[b, k, 1] * rest_mid[i, 1]
                          ) + rotation[b, k, 2] * rest_mid[i, 2]
            tip0[i, k] = ((position[b, k] + rotation[b, k, 0] * rest_tip[i, 0]) + rotation[b, k, 1] * rest_tip[i, 1]
                          ) + rotation[b, k, 2] * rest_tip[i, 2]
            hint[i, k] = ((position[b, k] + rotation[b, k, 0] * rest_hint[i, 0])
                          + rotation[b, k, 1] * rest_hint[i, 1]) + rotation[b, k, 2] * rest_hint[i, 2]
        d0 = goal[i, 0] - root[i, 0]
        d1 = goal[i, 1] - root[i, 1]
        d2 = goal[i, 2] - root[i, 2]
        d[i] = math.sqrt((d0 * d0 + d1 * d1) + d2 * d2)
        aim[i, 0], aim[i, 1], aim[i, 2] = goal[i, 0], goal[i, 1], goal[i, 2]
        if d[i] < band_min[i] or d[i] > band_max[i]:
            # limits.clamp_distance: along the ray from the root into the band.
            dc = math.sqrt((d0 * d0 + d1 * d1) + d2 * d2)
            r = _min(_max(dc, band_min[i]), band_max[i])
            scale = r / dc if dc > _TINY else 1.0
            aim[i, 0] = root[i, 0] + d0 * scale
            aim[i, 1] = root[i, 1] + d1 * scale
            aim[i, 2] = root[i, 2] + d2 * scale


@batched(rows=0)
def pin_and_test(root, goal, mid0, mid, tip, d, reach, min_reach, cone_dot_min, reachable, out_of_cone):
    """Pin the reachable tips on their goals (in place) and test the solved first segments against their cones,
    into ``reachable`` and ``out_of_cone`` ``(L,)``."""
    L = d.shape[0]
    for i in prange(L):
        reachable[i] = (d[i] <= reach[i]) and (d[i] >= min_reach[i])
        if reachable[i]:
            tip[i, 0], tip[i, 1], tip[i, 2] = goal[i, 0], goal[i, 1], goal[i, 2]
        # limits.outside_cone, summed as vec.dot sums.
        c = _dot(mid[i, 0] - root[i, 0], mid[i, 1] - root[i, 1], mid[i, 2] - root[i, 2],
                 mid0[i, 0] - root[i, 0], mid0[i, 1] - root[i, 1], mid0[i, 2] - root[i, 2])
        out_of_cone[i] = c < cone_dot_min[i]
