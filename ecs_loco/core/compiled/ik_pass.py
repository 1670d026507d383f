"""Compiled twin of :func:`ecs_loco.core.ik_pass.two_bone_pass`: the same kernels' loops in one call."""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.compiled._numba import kernel
from ecs_loco.core.compiled.ik import solve_two_bone_into
from ecs_loco.core.compiled.vec import rows3


def two_bone_pass_applies(rotation, position, limb_body, rest_mid, rest_tip, rest_hint, root, goal, reach,
                          min_reach) -> bool:
    """float64 ``(L, 3)`` rows, ``(L,)`` bands, ``(B, 3, 3)``/``(B, 3)`` bodies and an int index."""
    L = len(limb_body)
    return (
        rows3(rest_mid, rest_tip, rest_hint) and rows3(root, goal) and len(root) == L and len(rest_mid) == L
        and type(rotation) is np.ndarray and rotation.dtype == np.float64 and rotation.ndim == 3
        and rotation.shape[1:] == (3, 3)
        and type(position) is np.ndarray and position.dtype == np.float64 and position.shape == (len(rotation), 3)
        and type(limb_body) is np.ndarray and limb_body.dtype.kind == "i" and limb_body.ndim == 1
        and type(reach) is np.ndarray and reach.dtype == np.float64 and reach.shape == (L,)
        and type(min_reach) is np.ndarray and min_reach.dtype == np.float64 and min_reach.shape == (L,)
    )


@kernel
def two_bone_pass(rotation, position, limb_body, rest_mid, rest_tip, rest_hint, root, goal, reach, min_reach):
    """``ik_pass.two_bone_pass``: the rest pose carried row by row, one solve, the tips pinned."""
    L = limb_body.shape[0]
    nb = position.shape[0]
    mid0 = np.empty((L, 3))
    tip0 = np.empty((L, 3))
    hint = np.empty((L, 3))
    d = np.empty(L)
    for i in range(L):
        b = limb_body[i]
        if b < 0 or b >= nb:
            raise IndexError("index out of range for the bodies")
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
    ones = np.ones(L)
    mid = np.empty((L, 3))
    tip = np.empty((L, 3))
    solve_two_bone_into(root, mid0, tip0, goal, hint, ones, ones, False, True, mid, tip)
    reachable = np.empty(L, dtype=np.bool_)
    for i in range(L):
        reachable[i] = (d[i] <= reach[i]) and (d[i] >= min_reach[i])
        if reachable[i]:
            tip[i, 0], tip[i, 1], tip[i, 2] = goal[i, 0], goal[i, 1], goal[i, 2]
    return mid0, hint, mid, tip, reachable
